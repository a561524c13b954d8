#include "Kernels/MethodChoice.h"

namespace rqv
{

std::string whyInexact(Scene& scene, Method method)
{
  const bool faces = method == Method::RepFaces || method == Method::SharedFaces || method == Method::SharedBilinearFaces;
  if (!faces)
    return "";
  try
  {
    const SceneStatistics& s = scene.faceStatistics();
    if (s.unresolvedInterfaceFaces > 0)
      return std::to_string(s.unresolvedInterfaceFaces) + " faces of a non-conforming interface do not tile each other";
    if (s.thinnestCell < kFaceMethodsThinnestCell)
      return "a cell is thinner than float resolves along a ray (|volume| / longest edge^3 = " +
        std::to_string(s.thinnestCell) + ")";
    if (s.nonPlanarQuads > 0 && method != Method::SharedBilinearFaces)
      return std::to_string(s.nonPlanarQuads) + " non-planar quads are two triangles to this method (the paper's "
        "approximation; shared-bilinear-faces is exact there)";
  }
  catch (const InvalidMesh& e)
  {
    return e.what(); // a face shared by more than two cells: the shared-face methods refuse the mesh
  }
  return "";
}

} // namespace rqv

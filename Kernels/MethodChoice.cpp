#include "Kernels/MethodChoice.h"

namespace rqv
{

// The rule (README, "The five methods"): bvh, on every device, mesh and use. It is the one method that
// runs without acceleration structures, and the fastest measured everywhere else:
// - on a CPU device (lavapipe; BENCHMARKS.md, "Host locator"): 1.2 to 2.4x rt-bvh on uniform queries and up
//   to 2.1x on random ones on six 1 M-cell meshes, level on the twisted hexes; coherent frames 1.1 to 3.4x;
// - on an H100: point queries at 2.07x rt-bvh uniform and 1.65x random on the 12.3 M tets (BENCHMARKS.md,
//   "A sixth run"), and 1.86 to 2.27x uniform, 1.53 to 1.74x random on the twisted hexes,
//   the mixed mesh and the wedge layers of about 10 M cells ("A ninth run"); frames of the 12.3 M tets at 2.2x
//   shared-bilinear-faces and 5.5x rt-bvh ("GPU").
// It is exact on every mesh and needs no face sharing. The face methods, the paper's subject, are never
// chosen: on this implementation they were slower, and on some scenes they cannot be exact (whyInexact).
Method chooseMethod(const Scene& scene, MethodUse use)
{
  (void)scene; // the rule depends on neither, as measured so far; both stay in the signature for the next one
  (void)use;
  return Method::Bvh;
}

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

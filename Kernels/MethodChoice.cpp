#include "Kernels/MethodChoice.h"

namespace rqv
{

// The rule (README, "The five methods"):
// - no acceleration structures on the device: bvh, the only method that runs there;
// - a CPU device (lavapipe): bvh, the fastest method measured there since its traversal reads the tree
//   as pairs of children (BENCHMARKS.md, "Host locator": 1.2 to 2.4x rt-bvh on uniform queries on six
//   1 M-cell meshes and up to 2.1x on random ones, level on the twisted hexes; coherent frames 1.1x on tets
//   and the mixed mesh, 3.4x on twisted hexes), in half rt-bvh's memory; lavapipe's ray queries cost more
//   than the software traversal;
// - a GPU: bvh for frames and for queries on a mesh of tets only, rt-bvh for other queries, the fastest
//   measured on an H100 (BENCHMARKS.md, "GPU": bvh rendered the 12 M tets at 2.2x shared-bilinear-faces
//   and 5.5x rt-bvh, the 10 M twisted hexes at 1.1x rt-bvh; with its while-while traversal ("A sixth run")
//   bvh located points in the 12.3 M tets at 2.07x rt-bvh uniform and 1.65x random in the same session;
//   on the hexes, wedges and mixed meshes of about 10 M cells rt-bvh's random queries were the fastest,
//   1.2 to 3.9x the face methods, measured before that traversal). Both are exact on every mesh, and need
//   no face sharing.
// The face methods, the paper's subject, are never chosen: on this implementation they were slower, and
// on some scenes they cannot be exact (whyInexact).
Method chooseMethod(bool rayTracing, bool cpu, MethodUse use, bool tetsOnly)
{
  if (!rayTracing || cpu)
    return Method::Bvh;
  return use == MethodUse::Frames || tetsOnly ? Method::Bvh : Method::RtBvh;
}

Method chooseMethod(Scene& scene, MethodUse use)
{
  const Device& device = scene.device();
  const SceneStatistics& s = scene.statistics();
  const bool tetsOnly = s.cells > 0 && s.cellsByType[0] == s.cells;
  return chooseMethod(device.rayPath() != RayPath::None, device.info().isCpu, use, tetsOnly);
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

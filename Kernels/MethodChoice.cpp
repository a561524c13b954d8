#include "Kernels/MethodChoice.h"

namespace rqv
{

bool faceMethodsAreExact(const SceneStatistics& s)
{
  return s.unresolvedInterfaceFaces == 0 && s.thinnestCell >= kFaceMethodsThinnestCell;
}

// The rule (README, "The five methods"):
// - no acceleration structures on the device: bvh, the only method that runs there;
// - a CPU device (lavapipe): rt-bvh, the fastest exact method measured there (BENCHMARKS.md: its
//   random queries beat the software BVH and the face methods, whose ray queries cost most on a CPU);
// - a GPU: shared-bilinear-faces, the paper's fastest method made exact for non-planar quads (on planar
//   meshes it carries no patch test and is shared-faces), unless the scene is one where the face methods
//   cannot be exact (STABILITY.md): a face bounding more than two cells, a non-conforming interface whose
//   faces do not tile each other, or cells thinner than float resolves along a ray. rt-bvh then.
// rep-faces and shared-faces are never chosen: both err near non-planar quads.
Method chooseMethod(Scene& scene, bool rayTracing, bool cpu)
{
  if (!rayTracing)
    return Method::Bvh;
  if (cpu)
    return Method::RtBvh;
  try
  {
    if (!faceMethodsAreExact(scene.faceStatistics()))
      return Method::RtBvh;
  }
  catch (const InvalidMesh&)
  {
    return Method::RtBvh; // a face shared by more than two cells: the face methods refuse the mesh
  }
  return Method::SharedBilinearFaces;
}

Method chooseMethod(Scene& scene)
{
  const Device& device = scene.device();
  return chooseMethod(scene, device.rayPath() != RayPath::None, device.info().isCpu);
}

} // namespace rqv

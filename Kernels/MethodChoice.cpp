#include "Kernels/MethodChoice.h"

namespace rqv
{

// The rule (README, "The five methods"):
// - no acceleration structures on the device: bvh, the only method that runs there;
// - a CPU device (lavapipe): rt-bvh, the fastest exact method measured there (BENCHMARKS.md: its
//   random queries beat the software BVH and the face methods, whose ray queries cost most on a CPU);
// - a GPU: shared-bilinear-faces, the paper's fastest method made exact for non-planar quads (on planar
//   meshes it carries no patch test and is shared-faces).
// rep-faces and shared-faces are never chosen: both err near non-planar quads.
Method chooseMethod(Scene& scene)
{
  const Device& device = scene.device();
  if (device.rayPath() == RayPath::None)
    return Method::Bvh;
  if (device.info().isCpu)
    return Method::RtBvh;
  return Method::SharedBilinearFaces;
}

} // namespace rqv

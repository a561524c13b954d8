#include "Kernels/MethodChoice.h"

namespace rqv
{

Method chooseMethod(Scene& scene)
{
  // Without acceleration structures only the software BVH runs.
  if (scene.device().rayPath() == RayPath::None)
    return Method::Bvh;
  return Method::RtBvh;
}

} // namespace rqv

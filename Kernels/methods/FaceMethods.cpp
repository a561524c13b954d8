// rep-faces, shared-faces, shared-bilinear-faces: part 2 (issue 3) builds them here.
#include "Kernels/methods/Method.h"

#include <stdexcept>

namespace rqv
{

bool methodIsImplemented(Method method)
{
  return method == Method::Bvh || method == Method::RtBvh;
}

std::unique_ptr<MethodImpl> createFaceMethod(Method method, MethodContext&)
{
  throw Unsupported(std::string("method ") + methodName(method) + " is not built yet");
}

} // namespace rqv

// rt-bvh: an acceleration structure over the cell boxes (groups of 2^20 under one TLAS); the traversal
// unit finds candidate boxes, the shared point-in-cell test (methods/rt_bvh.glsl) confirms them.
#include "Kernels/AccelerationStructure.h"
#include "Kernels/methods/Method.h"

namespace rqv
{
namespace
{

class RtBvhMethod final : public MethodImpl
{
public:
  using MethodImpl::MethodImpl;
  Method method() const override { return Method::RtBvh; }

  BufferNeeds needs(Output output) const override { return candidateTestNeeds(output); } // each candidate's test
  void specialise(Specialisation& s) const override { s.tetCorners = usesTetCorners(); }

  void build() override
  {
    if (context_.progress)
      context_.progress(0.0, "rt-bvh: building acceleration structure");
    structure_ = AccelerationStructure::fromBoxes(
      context_.device, &memory_, context_.data.queryBoxes(), context_.build.presplit);
    if (context_.progress)
      context_.progress(1.0, "rt-bvh: built");
  }

  void fill(gpu::QueryParams&) const override {}
  VkAccelerationStructureKHR accelerationStructure() const override { return structure_.tlas(); }
  KernelShaders shaders(RayPath path) const override { return rayTracedShaders("rt_bvh", path, true); }

private:
  AccelerationStructure structure_;
};

} // namespace

std::unique_ptr<MethodImpl> createRtBvhMethod(MethodContext& context)
{
  return std::make_unique<RtBvhMethod>(context);
}

} // namespace rqv

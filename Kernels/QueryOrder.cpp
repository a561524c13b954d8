#include "Kernels/QueryOrder.h"

#include "Kernels/shaders/shared.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace rqv
{
namespace
{

void computeBarrier(VkCommandBuffer cmd, VkPipelineStageFlags from, VkPipelineStageFlags to, VkAccessFlags written)
{
  VkMemoryBarrier barrier{ VK_STRUCTURE_TYPE_MEMORY_BARRIER };
  barrier.srcAccessMask = written;
  barrier.dstAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT;
  vkCmdPipelineBarrier(cmd, from, to, 0, 1, &barrier, 0, nullptr, 0, nullptr);
}

} // namespace

QueryOrder::QueryOrder(Device& device, const float lo[3], const float hi[3])
  : device_(device)
{
  for (int a = 0; a < 3; ++a)
  {
    lo_[a] = lo[a];
    extent_[a] = std::max(hi[a] - lo[a], 1e-30f);
  }
  SpecialisationValues values{};
  values[RQV_SC_LOCAL_SIZE] = RQV_ORDER_GROUP;
  for (int pass = 0; pass < 5; ++pass)
  {
    KernelShaders shaders;
    shaders.main = "query_order_" + std::to_string(pass + 1);
    shaders.pushConstantBytes = sizeof(gpu::QueryOrderParams);
    passes_[pass] = std::make_unique<Kernel>(device, shaders, values);
  }
}

std::uint32_t QueryOrder::binBits(std::uint32_t count)
{
  std::uint32_t bits = 1;
  while (bits < RQV_ORDER_MAX_BITS && (std::uint64_t(8) << (3 * bits)) * 2 <= count)
    ++bits;
  return bits;
}

void QueryOrder::binsPerUnit(std::uint32_t count, float scale[3]) const
{
  for (int a = 0; a < 3; ++a)
    scale[a] = float(1u << binBits(count)) / extent_[a];
}

double QueryOrder::spacingsPerUnit(std::uint32_t count) const
{
  const double largest = std::max({ extent_[0], extent_[1], extent_[2] });
  double volume = 1;
  for (int a = 0; a < 3; ++a)
    volume *= std::max(double(extent_[a]), 1e-6 * largest); // a flat box still has points apart
  return std::cbrt(double(count) / volume);
}

void QueryOrder::record(VkCommandBuffer cmd, VkDeviceAddress points, VkDeviceAddress ordered, std::uint32_t count)
{
  const std::uint32_t bits = binBits(count);
  const std::uint32_t bins = 1u << (3 * bits);
  if (count > slotCapacity_)
  {
    slots_ = Buffer(device_, "query order ranks", std::uint64_t(count) * 4, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, MemoryUse::Device);
    slotCapacity_ = count;
  }
  if (bins > binCapacity_)
  {
    counts_ = Buffer(device_, "query order bins", std::uint64_t(bins) * 4, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, MemoryUse::Device);
    blockSums_ = Buffer(device_, "query order block sums", std::uint64_t(RQV_ORDER_BLOCK) * 4,
      VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, MemoryUse::Device);
    binCapacity_ = bins;
  }
  gpu::QueryOrderParams params{};
  params.points = points;
  params.ordered = ordered;
  params.slots = slots_.address();
  params.counts = counts_.address();
  params.blockSums = blockSums_.address();
  params.pointCount = count;
  params.bits = bits;
  params.blockCount = (bins + RQV_ORDER_BLOCK - 1) / RQV_ORDER_BLOCK;
  binsPerUnit(count, params.scale);
  for (int a = 0; a < 3; ++a)
    params.lo[a] = lo_[a];
  vkCmdFillBuffer(cmd, counts_.handle(), 0, std::uint64_t(bins) * 4, 0);
  computeBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT);
  device_.mark(cmd, "order fill");
  static const char* const passNames[5] = { "order count", "order reduce", "order sums", "order scan", "order scatter" };
  const std::uint32_t invocations[5] = { count, params.blockCount * RQV_ORDER_GROUP, RQV_ORDER_GROUP,
    params.blockCount * RQV_ORDER_GROUP, count };
  for (int pass = 0; pass < 5; ++pass)
  {
    passes_[pass]->dispatch(cmd, &params, invocations[pass]);
    VkPipelineStageFlags next = VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT;
    if (pass == 4 && device_.rayPath() == RayPath::Pipeline)
      next |= VK_PIPELINE_STAGE_RAY_TRACING_SHADER_BIT_KHR;
    computeBarrier(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, next, VK_ACCESS_SHADER_WRITE_BIT);
    device_.mark(cmd, passNames[pass]);
  }
}

std::uint64_t QueryOrder::memoryBytes() const
{
  return slots_.allocated() + counts_.allocated() + blockSums_.allocated();
}

} // namespace rqv

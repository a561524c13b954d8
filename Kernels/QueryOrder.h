// The query order: before a batch of point queries runs, a counting sort on the device puts the points in
// bins along a Morton curve over the mesh's box (shaders/query_order.comp), so that neighbouring
// invocations locate neighbouring points. Random queries otherwise send every invocation of a subgroup
// down its own path through the tree; in order they share their reads. The results still go to each
// query's own index, and each query is computed exactly as without the order.
#pragma once

#include "Kernels/Device.h"
#include "Kernels/Kernel.h"

#include <cstdint>
#include <memory>

namespace rqv
{

class QueryOrder
{
public:
  // lo, hi: the box the bins cover (the mesh's, recentred); points outside fall into its border bins.
  QueryOrder(Device& device, const float lo[3], const float hi[3]);

  // Batches smaller than this run unordered: the passes would cost more than the order saves.
  static constexpr std::uint32_t minimumBatch = 1024;
  // A batch whose consecutive points lie fewer point spacings apart than this on average (along their
  // longest axis) already runs through space and is left as given. The spacing of `count` points is the
  // side of the box's share of each, cbrt(volume / count): one cell's size for cell centres.
  static constexpr double coherentSpacings = 3.0;
  // Bits per axis of the bins for a batch of `count` points: 2 to 16 points a bin, at most 8 bits (a few
  // points a bin measured fastest: fewer leave the bins' order coarse, more sort nothing).
  static std::uint32_t binBits(std::uint32_t count);
  // 1 / the point spacing of `count` points in the box.
  double spacingsPerUnit(std::uint32_t count) const;

  // Records the passes: the indices of `count` points (vec3, float) at `points` in spatial order (4 bytes
  // each) at `ordered`, then a barrier before the query kernel's stages (compute or ray tracing).
  void record(VkCommandBuffer cmd, VkDeviceAddress points, VkDeviceAddress ordered, std::uint32_t count);

  // Device memory of its working buffers (ranks, bin counts, block sums).
  std::uint64_t memoryBytes() const;

private:
  void binsPerUnit(std::uint32_t count, float scale[3]) const; // the bins' size, per axis

  Device& device_;
  float lo_[3], extent_[3];
  std::unique_ptr<Kernel> passes_[5];
  Buffer slots_, counts_, blockSums_;
  std::uint32_t slotCapacity_ = 0, binCapacity_ = 0;
};

} // namespace rqv

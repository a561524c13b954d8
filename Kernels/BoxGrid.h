// A uniform grid over the union of cell boxes: the frame of the kernels' lookup tables (bvh's start
// grid, the face methods' ray-length bins). Its kernel-side reader takes lo, scale and the resolution
// packed 10 bits an axis.
#pragma once

#include "Kernels/Bvh.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <type_traits>
#include <vector>

namespace rqv
{

struct BoxGrid
{
  float lo[3] = { 0, 0, 0 };
  std::uint32_t resolution[3] = { 0, 0, 0 };
  double scale[3] = { 0, 0, 0 }; // voxels per unit length

  std::size_t voxelCount() const { return std::size_t(resolution[0]) * resolution[1] * resolution[2]; }
  std::uint32_t packedResolution() const { return resolution[0] | (resolution[1] << 10) | (resolution[2] << 20); }

  // Calls visit(voxel index), or visit(voxel index, its i, j, k), for every voxel a box touches, with a
  // hundredth of a voxel of slack on each side: the kernel's float index of a point on a voxel's side may
  // round across it. A flat axis (scale 0) has one layer of voxels. Only the layers zFirst to zLast (k):
  // a thread's slab of the grid.
  template <typename Visit>
  void forEachVoxelTouching(const Box& b, Visit&& visit, std::uint32_t zFirst = 0, std::uint32_t zLast = ~0u) const
  {
    std::uint32_t from[3], to[3];
    for (int a = 0; a < 3; ++a)
    {
      if (!(scale[a] > 0))
      {
        from[a] = to[a] = 0;
        continue;
      }
      const double slack = 0.01 / scale[a];
      auto index = [&](double x) {
        return std::uint32_t(std::clamp(std::floor((x - lo[a]) * scale[a]), 0.0, double(resolution[a] - 1)));
      };
      from[a] = index(b.lo[a] - slack);
      to[a] = index(b.hi[a] + slack);
    }
    from[2] = std::max(from[2], zFirst);
    to[2] = std::min(to[2], zLast);
    std::uint32_t at[3];
    for (at[2] = from[2]; at[2] <= to[2]; ++at[2])
      for (at[1] = from[1]; at[1] <= to[1]; ++at[1])
        for (at[0] = from[0]; at[0] <= to[0]; ++at[0])
        {
          const std::size_t v = at[0] + std::size_t(resolution[0]) * (at[1] + std::size_t(resolution[1]) * at[2]);
          if constexpr (std::is_invocable_v<Visit&, std::size_t, const std::uint32_t*>)
            visit(v, static_cast<const std::uint32_t*>(at));
          else
            visit(v);
        }
  }
};

// Near-cubic voxels, about voxelsWanted of them (at least minPerAxis and at most 1023 along each axis, at
// most maxVoxels in all), over the boxes' union grown a little, so that a point on the mesh's boundary,
// mapped in float and within the cell tests' tolerance, lands inside. Empty boxes: a grid of no voxels.
BoxGrid fitBoxGrid(const std::vector<Box>& boxes, double voxelsWanted, std::uint32_t minPerAxis, double maxVoxels);

// Per voxel of `grid`, the lowest and the highest index of the boxes touching it (first > last where none
// does). With the cells in a BVH's order these are the ranges Bvh.h's startsPerVoxel looks up.
struct VoxelBoxRanges
{
  std::vector<std::uint32_t> first, last;
};
VoxelBoxRanges boxRangesPerVoxel(const BoxGrid& grid, const std::vector<Box>& boxes);

// Runs body(zFirst, zLast) for slabs of the grid's layers (k), one a thread (threadsFor(items)): each
// voxel belongs to one slab, so the slabs' visits of the boxes in order make what one thread makes.
void forEachGridSlab(const BoxGrid& grid, std::size_t items,
  const std::function<void(std::uint32_t zFirst, std::uint32_t zLast)>& body);

} // namespace rqv

// A uniform grid over the union of cell boxes: the frame of the kernels' lookup tables (bvh's start
// grid, the face methods' ray-length bins). Its kernel-side reader takes lo, scale and the resolution
// packed 10 bits an axis.
#pragma once

#include "Kernels/Bvh.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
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

  // Calls visit(voxel index) for every voxel a box touches, with a hundredth of a voxel of slack on each
  // side: the kernel's float index of a point on a voxel's side may round across it.
  template <typename Visit>
  void forEachVoxelTouching(const Box& b, Visit&& visit) const
  {
    std::uint32_t from[3], to[3];
    for (int a = 0; a < 3; ++a)
    {
      const double slack = 0.01 / scale[a];
      auto index = [&](double x) {
        return std::uint32_t(std::clamp(std::floor((x - lo[a]) * scale[a]), 0.0, double(resolution[a] - 1)));
      };
      from[a] = index(b.lo[a] - slack);
      to[a] = index(b.hi[a] + slack);
    }
    for (std::uint32_t k = from[2]; k <= to[2]; ++k)
      for (std::uint32_t j = from[1]; j <= to[1]; ++j)
        for (std::uint32_t i = from[0]; i <= to[0]; ++i)
          visit(i + std::size_t(resolution[0]) * (j + std::size_t(resolution[1]) * k));
  }
};

// Near-cubic voxels, about voxelsWanted of them (at least minPerAxis and at most 1023 along each axis, at
// most maxVoxels in all), over the boxes' union grown a little, so that a point on the mesh's boundary,
// mapped in float and within the cell tests' tolerance, lands inside. Empty boxes: a grid of no voxels.
BoxGrid fitBoxGrid(const std::vector<Box>& boxes, double voxelsWanted, std::uint32_t minPerAxis, double maxVoxels);

} // namespace rqv

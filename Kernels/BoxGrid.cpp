#include "Kernels/BoxGrid.h"

#include "Kernels/ParallelRanges.h"

#include <limits>

namespace rqv
{

BoxGrid fitBoxGrid(const std::vector<Box>& boxes, double voxelsWanted, std::uint32_t minPerAxis, double maxVoxels)
{
  BoxGrid grid;
  if (boxes.empty())
    return grid;
  const float inf = std::numeric_limits<float>::infinity();
  Box box{ { inf, inf, inf }, { -inf, -inf, -inf } };
  for (const Box& b : boxes)
    for (int a = 0; a < 3; ++a)
    {
      box.lo[a] = std::min(box.lo[a], b.lo[a]);
      box.hi[a] = std::max(box.hi[a], b.hi[a]);
    }
  double largest = 0, extent[3];
  for (int a = 0; a < 3; ++a)
    largest = std::max(largest, double(box.hi[a]) - double(box.lo[a]));
  for (int a = 0; a < 3; ++a)
  {
    const double grow = 1e-4 * largest + 4 * std::numeric_limits<float>::epsilon() * std::max(std::abs(box.lo[a]), std::abs(box.hi[a]));
    grid.lo[a] = float(box.lo[a] - grow);
    const float hi = float(box.hi[a] + grow);
    extent[a] = std::max(double(hi) - double(grid.lo[a]), 1e-6 * std::max(largest, 1e-30));
  }
  const double target = std::clamp(voxelsWanted, 1.0, maxVoxels);
  const double edge = std::cbrt(extent[0] * extent[1] * extent[2] / target);
  for (int a = 0; a < 3; ++a)
    grid.resolution[a] = std::uint32_t(std::clamp(std::ceil(extent[a] / edge), double(std::max(minPerAxis, 1u)), 1023.0));
  while (double(grid.voxelCount()) > maxVoxels)
  {
    const int widest = int(std::max_element(grid.resolution, grid.resolution + 3) - grid.resolution);
    grid.resolution[widest] = std::max(1u, grid.resolution[widest] * 3 / 4);
  }
  for (int a = 0; a < 3; ++a)
    grid.scale[a] = grid.resolution[a] / extent[a];
  return grid;
}

void forEachGridSlab(const BoxGrid& grid, std::size_t items,
  const std::function<void(std::uint32_t zFirst, std::uint32_t zLast)>& body)
{
  const std::uint32_t layers = std::max(grid.resolution[2], 1u);
  parallelRanges(layers, threadsFor(items), [&](unsigned, std::size_t begin, std::size_t end) {
    if (begin < end)
      body(std::uint32_t(begin), std::uint32_t(end - 1));
  });
}

VoxelBoxRanges boxRangesPerVoxel(const BoxGrid& grid, const std::vector<Box>& boxes)
{
  VoxelBoxRanges r;
  r.first.assign(grid.voxelCount(), std::numeric_limits<std::uint32_t>::max());
  r.last.assign(grid.voxelCount(), 0);
  forEachGridSlab(grid, boxes.size(), [&](std::uint32_t zFirst, std::uint32_t zLast) {
    for (std::size_t c = 0; c < boxes.size(); ++c)
      grid.forEachVoxelTouching(
        boxes[c],
        [&](std::size_t v) {
          r.first[v] = std::min(r.first[v], std::uint32_t(c));
          r.last[v] = std::max(r.last[v], std::uint32_t(c));
        },
        zFirst, zLast);
  });
  return r;
}

} // namespace rqv

#include "Kernels/Bvh.h"
#include "Kernels/BoxGrid.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace rqv
{
namespace
{

struct Range
{
  std::uint32_t node, begin, end, depth;
};

Box emptyBox()
{
  const float inf = std::numeric_limits<float>::infinity();
  return { { inf, inf, inf }, { -inf, -inf, -inf } };
}

void grow(Box& b, const Box& o)
{
  for (int a = 0; a < 3; ++a)
  {
    b.lo[a] = std::min(b.lo[a], o.lo[a]);
    b.hi[a] = std::max(b.hi[a], o.hi[a]);
  }
}

float halfArea(const Box& b)
{
  const float x = b.hi[0] - b.lo[0], y = b.hi[1] - b.lo[1], z = b.hi[2] - b.lo[2];
  return x * y + y * z + z * x;
}

} // namespace

std::vector<BvhNode> buildBvh(const std::vector<Box>& boxes, unsigned maxLeafSize)
{
  const auto n = static_cast<std::uint32_t>(boxes.size());
  std::vector<BvhNode> nodes;
  nodes.reserve(n ? 2 * (n / std::max(1u, maxLeafSize / 2)) + 1 : 1);
  nodes.push_back({});
  std::vector<Range> todo{ { 0, 0, n, 0 } };
  std::vector<float> suffixArea(n + 1);
  while (!todo.empty())
  {
    const Range r = todo.back();
    todo.pop_back();
    Box bounds = emptyBox();
    for (std::uint32_t i = r.begin; i < r.end; ++i)
      grow(bounds, boxes[i]);
    const std::uint32_t count = r.end - r.begin;
    std::copy(bounds.lo, bounds.lo + 3, nodes[r.node].lo);
    std::copy(bounds.hi, bounds.hi + 3, nodes[r.node].hi);
    if (count <= maxLeafSize)
    {
      nodes[r.node].leftOrFirst = r.begin;
      nodes[r.node].count = count;
      continue;
    }
    // Surface-area heuristic over every split position of the (spatially ordered) range; deep down,
    // median splits, so that the depth never exceeds kBvhMaxDepth (the kernel's stack is fixed).
    std::uint32_t split = r.begin + count / 2;
    if (r.depth < kBvhMaxDepth - 32)
    {
      Box suffix = emptyBox();
      for (std::uint32_t i = r.end; i-- > r.begin + 1;)
      {
        grow(suffix, boxes[i]);
        suffixArea[i - r.begin] = halfArea(suffix) * float(r.end - i);
      }
      Box prefix = emptyBox();
      float best = std::numeric_limits<float>::infinity();
      for (std::uint32_t i = r.begin + 1; i < r.end; ++i)
      {
        grow(prefix, boxes[i - 1]);
        const float cost = halfArea(prefix) * float(i - r.begin) + suffixArea[i - r.begin];
        if (cost < best)
        {
          best = cost;
          split = i;
        }
      }
    }
    const auto left = static_cast<std::uint32_t>(nodes.size());
    nodes[r.node].leftOrFirst = left;
    nodes[r.node].count = 0;
    nodes.push_back({});
    nodes.push_back({});
    todo.push_back({ left + 1, split, r.end, r.depth + 1 });
    todo.push_back({ left, r.begin, split, r.depth + 1 });
  }
  return nodes;
}

std::vector<gpu::BvhPair> pairBvh(const std::vector<BvhNode>& nodes)
{
  // Inner nodes have their children after them (leftOrFirst >= 1); a leaf of no cells is only the root
  // of an empty tree.
  auto isInner = [](const BvhNode& n) { return n.count == 0 && n.leftOrFirst != 0; };
  auto record = [&](const BvhNode& n) {
    const float inf = std::numeric_limits<float>::infinity();
    gpu::BvhChild c{ { inf, inf, inf }, 0, { -inf, -inf, -inf }, 0 }; // holds no point
    if (!isInner(n) && n.count == 0)
      return c;
    std::copy(n.lo, n.lo + 3, c.lo);
    std::copy(n.hi, n.hi + 3, c.hi);
    c.index = isInner(n) ? 0 : n.leftOrFirst; // an inner child's pair index is patched in when written
    c.count = n.count;
    return c;
  };
  const BvhNode none{};
  if (nodes.empty() || !isInner(nodes[0]))
    return { gpu::BvhPair{ { record(nodes.empty() ? none : nodes[0]), record(none) } } };
  struct Pending
  {
    std::uint32_t node, parentPair, side;
  };
  std::vector<gpu::BvhPair> pairs;
  pairs.reserve(nodes.size() / 2 + 1);
  std::vector<Pending> todo{ { 0, 0, 0 } };
  while (!todo.empty())
  {
    const Pending t = todo.back();
    todo.pop_back();
    const BvhNode& node = nodes[t.node];
    const auto here = static_cast<std::uint32_t>(pairs.size());
    if (t.node != 0)
      pairs[t.parentPair].child[t.side].index = here;
    pairs.push_back({ { record(nodes[node.leftOrFirst]), record(nodes[node.leftOrFirst + 1]) } });
    // The second child goes on the stack first, so that the first child's pair directly follows.
    for (std::uint32_t side = 2; side-- > 0;)
      if (isInner(nodes[node.leftOrFirst + side]))
        todo.push_back({ node.leftOrFirst + side, here, side });
  }
  return pairs;
}

} // namespace rqv

namespace rqv
{
std::vector<std::uint32_t> deepestPairsHolding(const std::vector<gpu::BvhPair>& pairs,
  const std::vector<std::uint32_t>& first, const std::vector<std::uint32_t>& last)
{
  // Each pair's range of cells. Pairs are in depth-first order, children after their parent, so one
  // pass from the back sees every child before its parent.
  const std::uint32_t none = std::numeric_limits<std::uint32_t>::max();
  std::vector<std::uint32_t> lo(pairs.size(), none), hi(pairs.size(), 0);
  auto isInner = [](const gpu::BvhChild& c) { return c.count == 0 && c.index != 0; };
  for (std::size_t p = pairs.size(); p-- > 0;)
    for (const gpu::BvhChild& c : pairs[p].child)
    {
      if (isInner(c))
      {
        lo[p] = std::min(lo[p], lo[c.index]);
        hi[p] = std::max(hi[p], hi[c.index]);
      }
      else if (c.count != 0)
      {
        lo[p] = std::min(lo[p], c.index);
        hi[p] = std::max(hi[p], c.index + c.count - 1);
      }
    }
  std::vector<std::uint32_t> starts(first.size(), 0);
  for (std::size_t i = 0; i < first.size(); ++i)
  {
    if (first[i] > last[i] || pairs.empty())
      continue;
    std::uint32_t p = 0;
    for (bool deeper = true; deeper;)
    {
      deeper = false;
      for (const gpu::BvhChild& c : pairs[p].child)
        if (isInner(c) && lo[c.index] <= first[i] && last[i] <= hi[c.index])
        {
          p = c.index;
          deeper = true;
          break;
        }
    }
    starts[i] = p;
  }
  return starts;
}

std::uint32_t BvhStartGrid::startOf(const float p[3]) const
{
  const std::uint32_t packed = header.resolution;
  if (packed == 0)
    return 0;
  const std::uint32_t resolution[3] = { packed & 1023u, (packed >> 10) & 1023u, packed >> 20 };
  std::uint32_t voxel[3];
  for (int a = 0; a < 3; ++a)
  {
    const float at = (p[a] - header.lo[a]) * header.scale[a];
    if (!(at >= 0.0f && at < float(resolution[a])))
      return RQV_BVH_NO_CELL;
    voxel[a] = std::min(std::uint32_t(at), resolution[a] - 1);
  }
  return starts[voxel[0] + resolution[0] * (voxel[1] + resolution[1] * voxel[2])];
}

std::vector<std::uint32_t> startsPerVoxel(const std::vector<gpu::BvhPair>& pairs, const BoxGrid& grid, const std::vector<Box>& boxes)
{
  const VoxelBoxRanges ranges = boxRangesPerVoxel(grid, boxes);
  std::vector<std::uint32_t> starts = deepestPairsHolding(pairs, ranges.first, ranges.last);
  for (std::size_t v = 0; v < starts.size(); ++v)
    if (ranges.first[v] > ranges.last[v])
      starts[v] = RQV_BVH_NO_CELL;
  return starts;
}

BvhStartGrid buildBvhStartGrid(const std::vector<gpu::BvhPair>& pairs, const std::vector<Box>& boxes, double cellsPerVoxel)
{
  BvhStartGrid grid{};
  if (boxes.empty() || pairs.empty())
    return grid; // resolution 0: every point is outside
  const BoxGrid frame = fitBoxGrid(boxes, double(boxes.size()) / std::max(cellsPerVoxel, 1e-3), 1, double(1 << 24));
  grid.starts = startsPerVoxel(pairs, frame, boxes);
  for (int a = 0; a < 3; ++a)
  {
    grid.header.lo[a] = frame.lo[a];
    grid.header.scale[a] = float(frame.scale[a]);
  }
  grid.header.resolution = frame.packedResolution();
  return grid;
}

} // namespace rqv

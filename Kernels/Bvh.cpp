#include "Kernels/Bvh.h"
#include "Kernels/BoxGrid.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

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
    c.lo = glm::make_vec3(n.lo);
    c.hi = glm::make_vec3(n.hi);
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

namespace
{

// One axis of a wide node's frame: an origin and a step of 2^exponent; bounds decode as origin + q * step.
struct QuantizedAxis
{
  float origin = 0;
  int exponent = 0;
  float decode(std::uint32_t q) const { return origin + float(q) * std::ldexp(1.0f, exponent); }
};

// The steps' exponents: normal floats (a biased exponent of 1 or more), and 255 steps finite.
constexpr int kMinStepExponent = -126, kMaxStepExponent = 119;

// The frame of one axis for children [lo[k], hi[k]] inside [nodeLo, nodeHi], and each child's bytes: the
// largest q whose decoded bound is at or below lo, the smallest at or above hi. The step starts at the
// smallest power of two that spans the node in 255 steps and doubles until every hi fits in a byte.
QuantizedAxis quantizeAxis(float nodeLo, float nodeHi, const float* lo, const float* hi, int n, std::uint8_t* qlo, std::uint8_t* qhi)
{
  QuantizedAxis axis;
  axis.origin = nodeLo;
  const double extent = double(nodeHi) - double(nodeLo);
  int e = kMinStepExponent;
  if (extent > 0)
    e = std::max(e, int(std::ceil(std::log2(extent / 255.0))) - 1);
  for (;; ++e)
  {
    if (e > kMaxStepExponent)
      throw std::length_error("bvh: a node too large to quantize (coordinates beyond 1e36)");
    axis.exponent = e;
    bool fits = true;
    for (int k = 0; k < n && fits; ++k)
    {
      const double step = std::ldexp(1.0, e);
      double q = std::floor((double(lo[k]) - double(nodeLo)) / step);
      q = std::min(255.0, std::max(0.0, q));
      while (q > 0 && axis.decode(std::uint32_t(q)) > lo[k])
        --q;
      double r = std::ceil((double(hi[k]) - double(nodeLo)) / step);
      r = std::min(255.0, std::max(0.0, r));
      while (r < 255 && axis.decode(std::uint32_t(r)) < hi[k])
        ++r;
      fits = axis.decode(std::uint32_t(q)) <= lo[k] && axis.decode(std::uint32_t(r)) >= hi[k];
      qlo[k] = std::uint8_t(q);
      qhi[k] = std::uint8_t(r);
    }
    if (fits)
      return axis;
  }
}

} // namespace

std::vector<gpu::BvhQuad> quadBvh(const std::vector<BvhNode>& nodes)
{
  auto isInner = [](const BvhNode& n) { return n.count == 0 && n.leftOrFirst != 0; };
  auto leafRef = [](const BvhNode& n) {
    if (!quadBvhTakes(n.leftOrFirst + n.count, n.count))
      throw std::length_error("bvh: the wide tree takes leaves of at most 8 cells and fewer than 2^28 cells");
    return RQV_BVH_LEAF | (n.count - 1) << RQV_BVH_LEAF_COUNT_SHIFT | n.leftOrFirst;
  };
  // A node's children in the wide tree: its two, then the largest inner one split while fewer than four.
  auto collapse = [&](const BvhNode& n) {
    std::vector<std::uint32_t> children{ n.leftOrFirst, n.leftOrFirst + 1 };
    while (children.size() < 4)
    {
      int widest = -1;
      float area = -1;
      for (std::size_t k = 0; k < children.size(); ++k)
      {
        const BvhNode& c = nodes[children[k]];
        const float a = isInner(c) ? halfArea(Box{ { c.lo[0], c.lo[1], c.lo[2] }, { c.hi[0], c.hi[1], c.hi[2] } }) : -1;
        if (a > area)
        {
          area = a;
          widest = int(k);
        }
      }
      if (widest < 0)
        break;
      const std::uint32_t split = nodes[children[std::size_t(widest)]].leftOrFirst;
      children[std::size_t(widest)] = split;
      children.insert(children.begin() + widest + 1, split + 1);
    }
    return children;
  };
  // The node for a set of children (every one a leaf of cells or an inner node): per axis a frame over
  // their boxes and each one's quantized bounds; their references (inner ones patched in later).
  auto encode = [&](const std::vector<std::uint32_t>& children) {
    gpu::BvhQuad q{};
    const int n = int(children.size());
    for (int k = 0; k < n; ++k)
    {
      const BvhNode& c = nodes[children[std::size_t(k)]];
      q.words[12 + k] = isInner(c) ? 0u : leafRef(c);
    }
    std::uint32_t exponents = 0;
    for (int a = 0; a < 3; ++a)
    {
      float lo[4], hi[4];
      for (int k = 0; k < n; ++k)
      {
        lo[k] = nodes[children[std::size_t(k)]].lo[a];
        hi[k] = nodes[children[std::size_t(k)]].hi[a];
      }
      std::uint8_t qlo[4] = { 0, 0, 0, 0 }, qhi[4] = { 0, 0, 0, 0 };
      const QuantizedAxis axis = quantizeAxis(*std::min_element(lo, lo + n), *std::max_element(hi, hi + n), lo, hi, n, qlo, qhi);
      std::memcpy(&q.words[a], &axis.origin, 4);
      exponents |= std::uint32_t(axis.exponent + 127) << (8 * a);
      for (int k = 0; k < 4; ++k)
      {
        q.words[4 + a] |= std::uint32_t(qlo[k]) << (8 * k);
        q.words[7 + a] |= std::uint32_t(qhi[k]) << (8 * k);
      }
    }
    q.words[3] = exponents | ((1u << n) - 1u) << 24; // the children that exist: the first n
    return q;
  };

  if (nodes.empty() || !isInner(nodes[0]))
  {
    // A single leaf (or none): one node holding it as its only child.
    if (nodes.empty() || nodes[0].count == 0)
    {
      gpu::BvhQuad empty{};
      empty.words[3] = 127u | 127u << 8 | 127u << 16; // no children
      return { empty };
    }
    return { encode({ 0 }) };
  }
  std::vector<gpu::BvhQuad> quads;
  struct Pending
  {
    std::uint32_t node, parentQuad, slot;
  };
  quads.reserve(nodes.size() / 3 + 1);
  std::vector<Pending> todo{ { 0, 0, 0 } };
  while (!todo.empty())
  {
    const Pending t = todo.back();
    todo.pop_back();
    const auto here = static_cast<std::uint32_t>(quads.size());
    if (t.node != 0)
      quads[t.parentQuad].words[12 + t.slot] = here;
    const std::vector<std::uint32_t> children = collapse(nodes[t.node]);
    quads.push_back(encode(children));
    // Later children go on the stack first, so that the first inner child's node directly follows.
    for (std::size_t k = children.size(); k-- > 0;)
      if (isInner(nodes[children[k]]))
        todo.push_back({ children[k], here, std::uint32_t(k) });
  }
  return quads;
}

QuadChild quadChild(const gpu::BvhQuad& node, int k)
{
  QuadChild c;
  c.exists = (node.words[3] >> (24 + k)) & 1u;
  c.ref = node.words[12 + k];
  for (int a = 0; a < 3; ++a)
  {
    QuantizedAxis axis;
    std::memcpy(&axis.origin, &node.words[a], 4);
    axis.exponent = int((node.words[3] >> (8 * a)) & 255u) - 127;
    c.box.lo[a] = axis.decode((node.words[4 + a] >> (8 * k)) & 255u);
    c.box.hi[a] = axis.decode((node.words[7 + a] >> (8 * k)) & 255u);
  }
  return c;
}

} // namespace rqv

namespace rqv
{
namespace
{

// A tree's children as the start searches see them: up to four a node, each an inner node (by index) or
// a leaf's cells; first > last where there is none.
struct ChildRange
{
  bool inner = false;
  std::uint32_t node = 0, first = 1, last = 0;
};
using ChildLists = std::vector<std::array<ChildRange, 4>>;

ChildLists childLists(const std::vector<gpu::BvhPair>& pairs)
{
  ChildLists lists(pairs.size());
  for (std::size_t p = 0; p < pairs.size(); ++p)
    for (int k = 0; k < 2; ++k)
    {
      const gpu::BvhChild& c = pairs[p].child[k];
      if (c.count == 0 && c.index != 0)
        lists[p][k] = { true, c.index, 1, 0 };
      else if (c.count != 0)
        lists[p][k] = { false, 0, c.index, c.index + c.count - 1 };
    }
  return lists;
}

ChildLists childLists(const std::vector<gpu::BvhQuad>& quads)
{
  ChildLists lists(quads.size());
  for (std::size_t q = 0; q < quads.size(); ++q)
    for (int k = 0; k < 4; ++k)
    {
      const QuadChild c = quadChild(quads[q], k);
      if (!c.exists)
        continue;
      if ((c.ref & RQV_BVH_LEAF) == 0)
        lists[q][k] = { true, c.ref, 1, 0 };
      else
      {
        lists[q][k] = { false, 0, quadLeafFirst(c.ref), quadLeafFirst(c.ref) + quadLeafCount(c.ref) - 1 };
      }
    }
  return lists;
}

std::vector<std::uint32_t> deepestHolding(const ChildLists& tree, const std::vector<std::uint32_t>& first,
  const std::vector<std::uint32_t>& last)
{
  // Each node's range of cells. Nodes are in depth-first order, children after their parent, so one
  // pass from the back sees every child before its parent.
  const std::uint32_t none = std::numeric_limits<std::uint32_t>::max();
  std::vector<std::uint32_t> lo(tree.size(), none), hi(tree.size(), 0);
  for (std::size_t p = tree.size(); p-- > 0;)
    for (const ChildRange& c : tree[p])
    {
      if (c.inner)
      {
        lo[p] = std::min(lo[p], lo[c.node]);
        hi[p] = std::max(hi[p], hi[c.node]);
      }
      else if (c.first <= c.last)
      {
        lo[p] = std::min(lo[p], c.first);
        hi[p] = std::max(hi[p], c.last);
      }
    }
  std::vector<std::uint32_t> starts(first.size(), 0);
  for (std::size_t i = 0; i < first.size(); ++i)
  {
    if (first[i] > last[i] || tree.empty())
      continue;
    std::uint32_t p = 0;
    for (bool deeper = true; deeper;)
    {
      deeper = false;
      for (const ChildRange& c : tree[p])
        if (c.inner && lo[c.node] <= first[i] && last[i] <= hi[c.node])
        {
          p = c.node;
          deeper = true;
          break;
        }
    }
    starts[i] = p;
  }
  return starts;
}

template <class Tree>
std::vector<std::uint32_t> startsPerVoxelOf(const Tree& tree, const BoxGrid& grid, const std::vector<Box>& boxes)
{
  const VoxelBoxRanges ranges = boxRangesPerVoxel(grid, boxes);
  std::vector<std::uint32_t> starts = deepestHolding(childLists(tree), ranges.first, ranges.last);
  for (std::size_t v = 0; v < starts.size(); ++v)
    if (ranges.first[v] > ranges.last[v])
      starts[v] = RQV_BVH_NO_CELL;
  return starts;
}

template <class Tree>
BvhStartGrid buildBvhStartGridOf(const Tree& tree, const std::vector<Box>& boxes, double cellsPerVoxel)
{
  BvhStartGrid grid{};
  if (boxes.empty() || tree.empty())
    return grid; // resolution 0: every point is outside
  const BoxGrid frame = fitBoxGrid(boxes, double(boxes.size()) / std::max(cellsPerVoxel, 1e-3), 1, double(1 << 24));
  grid.starts = startsPerVoxelOf(tree, frame, boxes);
  for (int a = 0; a < 3; ++a)
  {
    grid.header.lo[a] = frame.lo[a];
    grid.header.scale[a] = float(frame.scale[a]);
  }
  grid.header.resolution = frame.packedResolution();
  return grid;
}

} // namespace

std::vector<std::uint32_t> deepestPairsHolding(const std::vector<gpu::BvhPair>& pairs,
  const std::vector<std::uint32_t>& first, const std::vector<std::uint32_t>& last)
{
  return deepestHolding(childLists(pairs), first, last);
}

std::vector<std::uint32_t> deepestQuadsHolding(const std::vector<gpu::BvhQuad>& quads,
  const std::vector<std::uint32_t>& first, const std::vector<std::uint32_t>& last)
{
  return deepestHolding(childLists(quads), first, last);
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
  return startsPerVoxelOf(pairs, grid, boxes);
}

std::vector<std::uint32_t> startsPerVoxel(const std::vector<gpu::BvhQuad>& quads, const BoxGrid& grid, const std::vector<Box>& boxes)
{
  return startsPerVoxelOf(quads, grid, boxes);
}

BvhStartGrid buildBvhStartGrid(const std::vector<gpu::BvhPair>& pairs, const std::vector<Box>& boxes, double cellsPerVoxel)
{
  return buildBvhStartGridOf(pairs, boxes, cellsPerVoxel);
}

BvhStartGrid buildBvhStartGrid(const std::vector<gpu::BvhQuad>& quads, const std::vector<Box>& boxes, double cellsPerVoxel)
{
  return buildBvhStartGridOf(quads, boxes, cellsPerVoxel);
}

} // namespace rqv

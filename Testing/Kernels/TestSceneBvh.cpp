// The scene's bvh method (part of TestScene): the pairs and wide quads reach exactly the leaves that hold a
// point, the start grid and deepest pairs hold what they promise, tets' corners give the same answers.
#include "SceneTestSupport.h"

#include "Kernels/Bvh.h"
#include "Kernels/Kernel.h"
#include "Kernels/Morton.h"
#include "Kernels/QueryOrder.h"
#include <algorithm>
#include <cstring>
#include <cmath>
#include <functional>
#include <cstdlib>
#include <random>

using namespace rqv;
using namespace rqv::testing;

namespace
{

// The bvh kernel reads the tree as pairs of children. Walked on the host the way the kernel walks it, the
// pairs must reach exactly the leaves whose boxes hold a point (brute force over the leaves), each pair's
// first inner child must follow it (depth-first order, for the caches), and a tree of one leaf or none must
// still be one pair whose empty children hold no point.
TEST(Bvh, PairsReachExactlyTheLeavesThatHoldAPoint)
{
  std::mt19937 random(7);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  std::vector<Box> boxes(5000);
  for (std::size_t i = 0; i < boxes.size(); ++i)
  {
    // Spatially ordered, overlapping boxes, as cell boxes in Morton order are.
    const float x = float(i) / float(boxes.size());
    for (int a = 0; a < 3; ++a)
    {
      const float c = a == 0 ? x : unit(random), half = 0.02f * unit(random) + 0.001f;
      boxes[i].lo[a] = c - half;
      boxes[i].hi[a] = c + half;
    }
  }
  const std::vector<BvhNode> nodes = buildBvh(boxes);
  const std::vector<gpu::BvhPair> pairs = pairBvh(nodes);
  ASSERT_GT(pairs.size(), 1u);
  std::size_t leafCells = 0;
  for (std::size_t i = 0; i < pairs.size(); ++i)
    for (const gpu::BvhChild& c : pairs[i].child)
    {
      leafCells += c.count;
      if (c.count == 0 && c.lo[0] <= c.hi[0])
        EXPECT_GT(c.index, i) << "an inner child's pair comes after its parent's";
    }
  EXPECT_EQ(leafCells, boxes.size()) << "every cell in exactly one leaf";
  for (std::size_t i = 0; i < pairs.size(); ++i)
    if (pairs[i].child[0].count == 0)
      EXPECT_EQ(pairs[i].child[0].index, i + 1) << "depth-first: the first child's pair follows";
  for (int q = 0; q < 2000; ++q)
  {
    const float p[3] = { unit(random), unit(random), unit(random) };
    std::vector<std::uint32_t> expected, found;
    for (const BvhNode& n : nodes)
      if (n.count > 0 && boxHolds(n.lo, n.hi, p))
        expected.push_back(n.leftOrFirst);
    std::vector<std::uint32_t> stack{ 0 };
    std::size_t visits = 0; // a wrong index could cycle: each pair is visited at most once per point
    while (!stack.empty() && ++visits <= pairs.size())
    {
      const gpu::BvhPair& pair = pairs[stack.back()];
      stack.pop_back();
      for (const gpu::BvhChild& c : pair.child)
        if (boxHolds(c, p))
        {
          if (c.count > 0)
            found.push_back(c.index);
          else if (c.index < pairs.size())
            stack.push_back(c.index);
          else
            ADD_FAILURE() << "child index " << c.index << " beyond the " << pairs.size() << " pairs";
        }
    }
    ASSERT_TRUE(stack.empty()) << "the traversal cycles";
    std::sort(expected.begin(), expected.end());
    std::sort(found.begin(), found.end());
    ASSERT_EQ(found, expected) << "point " << q;
  }
  const float inside[3] = { 0.5f, 0.5f, 0.5f };
  const std::vector<gpu::BvhPair> one = pairBvh(buildBvh({ Box{ { 0, 0, 0 }, { 1, 1, 1 } } }));
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one[0].child[0].count, 1u);
  EXPECT_TRUE(boxHolds(one[0].child[0], inside));
  EXPECT_FALSE(boxHolds(one[0].child[1], inside));
  const std::vector<gpu::BvhPair> none = pairBvh(buildBvh({}));
  ASSERT_EQ(none.size(), 1u);
  for (const gpu::BvhChild& c : none[0].child)
    EXPECT_FALSE(boxHolds(c, inside));
}

// The wide tree (quadBvh): every decoded child box holds the boxes below it, so a walk over the decoded
// boxes reaches every leaf whose cells' boxes hold a point (and only leaves whose decoded box does); inner
// children come after their parent, the first one directly; every cell is in exactly one leaf. On boxes
// at ordinary, huge and tiny scales, offset far from the origin, and flat.
TEST(Bvh, QuadsHoldTheirSubtreesAndReachEveryLeafThatHoldsAPoint)
{
  auto holds = [](const Box& b, const float p[3]) { return boxHolds(b.lo, b.hi, p); };
  auto contains = [](const Box& outer, const Box& inner) {
    for (int a = 0; a < 3; ++a)
      if (!(outer.lo[a] <= inner.lo[a] && inner.hi[a] <= outer.hi[a]))
        return false;
    return true;
  };
  struct Scale
  {
    double size, offset;
    bool flat;
  };
  for (const Scale sc : { Scale{ 1, 0, false }, Scale{ 1e20, -3e20, false }, Scale{ 1e-20, 0, false },
         Scale{ 1e-3, 1e3, false }, Scale{ 1, 0.5, true } })
  {
    SCOPED_TRACE("scale " + std::to_string(sc.size) + " offset " + std::to_string(sc.offset));
    std::mt19937 random(13);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    std::vector<Box> boxes(3000);
    for (std::size_t i = 0; i < boxes.size(); ++i)
    {
      const double x = double(i) / double(boxes.size());
      for (int a = 0; a < 3; ++a)
      {
        const double c = a == 0 ? x : unit(random), half = sc.flat && a == 2 ? 0.0 : 0.02 * unit(random) + 0.001;
        boxes[i].lo[a] = float(sc.offset + sc.size * (sc.flat && a == 2 ? 0.5 : c - half));
        boxes[i].hi[a] = float(sc.offset + sc.size * (sc.flat && a == 2 ? 0.5 : c + half));
      }
    }
    const std::vector<BvhNode> nodes = buildBvh(boxes, 2);
    const std::vector<gpu::BvhQuad> quads = quadBvh(nodes);
    ASSERT_GT(quads.size(), 1u);
    ASSERT_LT(quads.size(), nodes.size() / 2) << "four children a node, mostly";
    // The true box below each inner child, from the binary tree: the union of its leaves' cells' boxes.
    std::vector<std::uint32_t> leafCells(boxes.size(), 0);
    std::function<Box(std::uint32_t)> boxBelow = [&](std::uint32_t q) {
      Box b{ { INFINITY, INFINITY, INFINITY }, { -INFINITY, -INFINITY, -INFINITY } };
      for (int k = 0; k < 4; ++k)
      {
        const QuadChild c = quadChild(quads[q], k);
        if (!c.exists)
          continue;
        Box child{ { INFINITY, INFINITY, INFINITY }, { -INFINITY, -INFINITY, -INFINITY } };
        if (c.ref & RQV_BVH_LEAF)
        {
          const std::uint32_t first = quadLeafFirst(c.ref), count = quadLeafCount(c.ref);
          EXPECT_LE(count, 2u);
          for (std::uint32_t i = first; i < first + count; ++i)
          {
            ++leafCells[i];
            for (int a = 0; a < 3; ++a)
            {
              child.lo[a] = std::min(child.lo[a], boxes[i].lo[a]);
              child.hi[a] = std::max(child.hi[a], boxes[i].hi[a]);
            }
          }
        }
        else
        {
          EXPECT_GT(c.ref, q) << "an inner child's node comes after its parent's";
          child = boxBelow(c.ref);
        }
        EXPECT_TRUE(contains(c.box, child)) << "node " << q << " child " << k << ": its decoded box misses its subtree";
        for (int a = 0; a < 3; ++a)
        {
          b.lo[a] = std::min(b.lo[a], child.lo[a]);
          b.hi[a] = std::max(b.hi[a], child.hi[a]);
        }
      }
      return b;
    };
    boxBelow(0);
    for (std::uint32_t n : leafCells)
      ASSERT_EQ(n, 1u) << "every cell in exactly one leaf";
    for (std::size_t q = 0; q < quads.size(); ++q)
      for (int k = 0; k < 4; ++k)
      {
        const QuadChild c = quadChild(quads[q], k);
        if (c.exists && !(c.ref & RQV_BVH_LEAF))
        {
          EXPECT_EQ(c.ref, q + 1) << "depth-first: the first inner child's node follows";
          break;
        }
      }
    // Walks over the decoded boxes find every cell whose box holds the point.
    for (int t = 0; t < 1500; ++t)
    {
      float p[3];
      for (int a = 0; a < 3; ++a)
        p[a] = float(sc.offset + sc.size * (sc.flat && a == 2 ? 0.5 : unit(random)));
      if (t % 3 == 0) // a box's corner: on its bounds exactly
      {
        const Box& b = boxes[std::size_t(unit(random) * 2999)];
        for (int a = 0; a < 3; ++a)
          p[a] = a == 1 ? b.hi[a] : b.lo[a];
      }
      std::vector<std::uint32_t> expected, found;
      for (std::uint32_t i = 0; i < boxes.size(); ++i)
        if (holds(boxes[i], p))
          expected.push_back(i);
      std::vector<std::uint32_t> stack{ 0 };
      while (!stack.empty())
      {
        const gpu::BvhQuad& node = quads[stack.back()];
        stack.pop_back();
        for (int k = 0; k < 4; ++k)
        {
          const QuadChild c = quadChild(node, k);
          if (!c.exists || !holds(c.box, p))
            continue;
          if (c.ref & RQV_BVH_LEAF)
          {
            const std::uint32_t first = quadLeafFirst(c.ref), count = quadLeafCount(c.ref);
            for (std::uint32_t i = first; i < first + count; ++i)
              if (holds(boxes[i], p))
                found.push_back(i);
          }
          else
            stack.push_back(c.ref);
        }
      }
      std::sort(found.begin(), found.end());
      ASSERT_EQ(found, expected) << "point " << t;
    }
  }
  // A single leaf and an empty tree.
  const float inside[3] = { 0.5f, 0.5f, 0.5f };
  const std::vector<gpu::BvhQuad> one = quadBvh(buildBvh({ Box{ { 0, 0, 0 }, { 1, 1, 1 } } }));
  ASSERT_EQ(one.size(), 1u);
  EXPECT_TRUE(quadChild(one[0], 0).exists);
  EXPECT_TRUE(holds(quadChild(one[0], 0).box, inside));
  EXPECT_EQ(quadChild(one[0], 0).ref, RQV_BVH_LEAF | 0u);
  for (int k = 1; k < 4; ++k)
    EXPECT_FALSE(quadChild(one[0], k).exists);
  const std::vector<gpu::BvhQuad> none = quadBvh(buildBvh({}));
  ASSERT_EQ(none.size(), 1u);
  for (int k = 0; k < 4; ++k)
    EXPECT_FALSE(quadChild(none[0], k).exists);
  EXPECT_THROW(quadBvh(buildBvh(std::vector<Box>(20, Box{ { 0, 0, 0 }, { 1, 1, 1 } }), 16)), std::length_error)
    << "leaves of more than 8 cells";
}

// The wide tree's starts: the deepest node holding each range, as for pairs, and the start grid over it
// keeps every answer of a walk from the root (Scene-level: the same cells, with and without the grid).
TEST(Bvh, DeepestQuadsHoldTheirRangesAndTheGridKeepsTheAnswers)
{
  std::mt19937 random(17);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  const std::vector<gpu::BvhQuad> quads = quadBvh(buildBvh(boxesAlongX(3000, random), 2));
  auto cellsBelow = [&](std::uint32_t root) { return cellRangeBelow(quads, root); };
  std::vector<std::uint32_t> first, last;
  randomRanges(3000, random, first, last);
  const std::vector<std::uint32_t> starts = deepestQuadsHolding(quads, first, last);
  ASSERT_EQ(starts.size(), first.size());
  std::size_t belowRoot = 0;
  for (std::size_t i = 0; i < first.size(); ++i)
  {
    const auto [lo, hi] = cellsBelow(starts[i]);
    EXPECT_LE(lo, first[i]);
    EXPECT_GE(hi, last[i]);
    belowRoot += starts[i] != 0;
    for (int k = 0; k < 4; ++k)
    {
      const QuadChild c = quadChild(quads[starts[i]], k);
      if (c.exists && !(c.ref & RQV_BVH_LEAF))
      {
        const auto [clo, chi] = cellsBelow(c.ref);
        EXPECT_FALSE(clo <= first[i] && last[i] <= chi) << "a child holds the range too: not the deepest";
      }
    }
  }
  EXPECT_GT(belowRoot, first.size() / 2);

  // Scene level: a mesh with a gap, the wide tree with and without its grid, and the pairs: the same
  // inside/outside everywhere, and the same cells where a point is inside exactly one cell.
  const Mesh m = procedural::tetGrid(10, 0.2, 3);
  std::vector<double> xyz;
  for (int i = 0; i < 4000; ++i)
    for (int a = 0; a < 3; ++a)
      xyz.push_back(-0.1 + 1.2 * double(unit(random)));
  for (std::size_t p = 0; p < m.pointCount(); p += 5)
    xyz.insert(xyz.end(), m.points.begin() + std::ptrdiff_t(3 * p), m.points.begin() + std::ptrdiff_t(3 * p + 3));
  const std::size_t n = xyz.size() / 3;
  BuildOptions build = BuildOptions::forDevice(*testDevice());
  build.bvhWidth = 4;
  build.bvhStartGrid = true;
  Scene wideGrid(testDevice(), m, build);
  build.bvhStartGrid = false;
  Scene wideRoot(testDevice(), m, build);
  build.bvhWidth = 2;
  Scene pairs(testDevice(), m, build);
  std::vector<std::int64_t> a(n), b(n), c(n);
  wideGrid.locate(Method::Bvh, xyz.data(), n, a.data());
  wideRoot.locate(Method::Bvh, xyz.data(), n, b.data());
  pairs.locate(Method::Bvh, xyz.data(), n, c.data());
  EXPECT_EQ(a, b) << "the grid keeps the wide tree's answers";
  std::size_t inside = 0, differ = 0;
  for (std::size_t i = 0; i < n; ++i)
  {
    EXPECT_EQ(a[i] >= 0, c[i] >= 0) << "point " << i << ": inside for one tree, outside for the other";
    inside += a[i] >= 0;
    // Random points are inside one cell almost surely; the mesh's points lie on several, where the trees
    // may meet them in another order and name another.
    differ += i < 4000 && a[i] != c[i];
  }
  EXPECT_GT(inside, n / 2);
  EXPECT_LE(differ, 2u);
  // Leaves of more than 8 cells: the wide tree cannot name them, so bvh builds pairs, with their answers.
  BuildOptions bigLeaves = build;
  bigLeaves.bvhLeafSize = 16;
  bigLeaves.bvhWidth = 4;
  Scene bigWide(testDevice(), m, bigLeaves);
  bigLeaves.bvhWidth = 2;
  Scene bigPairs(testDevice(), m, bigLeaves);
  bigWide.locate(Method::Bvh, xyz.data(), n, a.data());
  bigPairs.locate(Method::Bvh, xyz.data(), n, b.data());
  EXPECT_EQ(a, b);
  EXPECT_EQ(bigWide.specialisation(Method::Bvh, Output::CellId).bvhWidth, 2u);
  EXPECT_EQ(wideGrid.specialisation(Method::Bvh, Output::CellId).bvhWidth, 4u);
  BuildOptions bad = build;
  bad.bvhWidth = 3;
  Scene refused(testDevice(), m, bad);
  EXPECT_THROW(refused.locate(Method::Bvh, xyz.data(), 1, a.data()), std::invalid_argument);
}

// The ray marcher's bvh starts (RenderFrame::occupancyStarts): for a range of cells, the pair returned
// holds every cell of the range in its subtree and neither of its inner children does; a range within one
// leaf starts below the root.
TEST(Bvh, DeepestPairsHoldingTheirRangesAndNoChildDoes)
{
  std::mt19937 random(11);
  const std::vector<gpu::BvhPair> pairs = pairBvh(buildBvh(boxesAlongX(3000, random)));
  auto cellsBelow = [&](std::uint32_t root) { return cellRangeBelow(pairs, root); };
  std::vector<std::uint32_t> first, last;
  randomRanges(3000, random, first, last);
  first.push_back(5); // one cell
  last.push_back(5);
  first.push_back(1); // empty: starts at the root
  last.push_back(0);
  const std::vector<std::uint32_t> starts = deepestPairsHolding(pairs, first, last);
  ASSERT_EQ(starts.size(), first.size());
  for (std::size_t i = 0; i + 1 < first.size(); ++i)
  {
    const auto [lo, hi] = cellsBelow(starts[i]);
    EXPECT_LE(lo, first[i]);
    EXPECT_GE(hi, last[i]);
    for (const gpu::BvhChild& c : pairs[starts[i]].child)
      if (c.count == 0 && c.index != 0)
      {
        const auto [clo, chi] = cellsBelow(c.index);
        EXPECT_FALSE(clo <= first[i] && last[i] <= chi) << "a child holds the range too: not the deepest";
      }
  }
  EXPECT_NE(starts[first.size() - 2], 0u) << "a single cell's range starts below the root";
  EXPECT_EQ(starts.back(), 0u);
}

// The start grid: every cell whose box holds a point lies below its voxel's start (so a traversal from
// there meets it), and a voxel no box touches is marked empty; on a mesh with a gap, queries with the grid
// and from the root answer the same, inside, in the gap, on faces and outside.
TEST(Bvh, StartGridHoldsEveryCellThatMayHoldAPointAndKeepsTheAnswers)
{
  // Slabs with gaps between them.
  const Mesh m = cellsWhoseCentre(procedural::mixedMesh(8), [](double x, double) { return std::fmod(std::floor(x * 3), 2.0) == 0.0; });
  double lo[3] = { 1e30, 1e30, 1e30 }, hi[3] = { -1e30, -1e30, -1e30 };
  for (std::size_t p = 0; p < m.pointCount(); ++p)
    for (int a = 0; a < 3; ++a)
    {
      lo[a] = std::min(lo[a], m.points[3 * p + a]);
      hi[a] = std::max(hi[a], m.points[3 * p + a]);
    }
  std::mt19937 random(5);
  std::vector<double> xyz;
  for (int i = 0; i < 4000; ++i)
    for (int a = 0; a < 3; ++a)
    {
      const double margin = 0.1 * (hi[a] - lo[a]);
      xyz.push_back(std::uniform_real_distribution<double>(lo[a] - margin, hi[a] + margin)(random));
    }
  for (std::size_t p = 0; p < m.pointCount(); p += 7) // mesh points: on faces, edges and corners
    xyz.insert(xyz.end(), m.points.begin() + std::ptrdiff_t(3 * p), m.points.begin() + std::ptrdiff_t(3 * p + 3));
  const std::size_t n = xyz.size() / 3;

  BuildOptions build = BuildOptions::forDevice(*testDevice());
  build.bvhStartGrid = true;
  Scene withGrid(testDevice(), m, build);
  build.bvhStartGrid = false;
  Scene fromRoot(testDevice(), m, build);
  std::vector<std::int64_t> with(n), without(n);
  withGrid.locate(Method::Bvh, xyz.data(), n, with.data());
  fromRoot.locate(Method::Bvh, xyz.data(), n, without.data());
  std::size_t inside = 0;
  for (std::int64_t c : with)
    inside += c >= 0;
  EXPECT_GT(inside, n / 5);
  EXPECT_LT(inside, n - n / 5);
  EXPECT_EQ(with, without);

  // The grid itself, on boxes in Morton order with gaps: for random points, every box holding the point
  // lies in the subtree of the voxel's start.
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  std::vector<Box> boxes;
  for (int i = 0; i < 4000; ++i)
  {
    const float x = float(i) / 4000.0f;
    if (std::fmod(std::floor(x * 4.0f), 2.0f) != 0.0f)
      continue;
    Box b;
    for (int a = 0; a < 3; ++a)
    {
      const float c = a == 0 ? x : unit(random), r = 0.01f + 0.04f * unit(random);
      b.lo[a] = c - r;
      b.hi[a] = c + r;
    }
    boxes.push_back(b);
  }
  const std::vector<gpu::BvhPair> pairs = pairBvh(buildBvh(boxes));
  const BvhStartGrid grid = buildBvhStartGrid(pairs, boxes);
  const std::uint32_t packed = grid.header.resolution;
  const std::uint32_t resolution[3] = { packed & 1023u, (packed >> 10) & 1023u, packed >> 20 };
  ASSERT_EQ(grid.starts.size(), std::size_t(resolution[0]) * resolution[1] * resolution[2]);
  EXPECT_GT(grid.starts.size(), boxes.size() / 8);
  auto cellsBelow = [&](std::uint32_t root) { return cellRangeBelow(pairs, root); };
  std::size_t empty = 0, belowRoot = 0, held = 0;
  for (int i = 0; i < 20000; ++i)
  {
    float p[3], at[3];
    bool outside = false;
    for (int a = 0; a < 3; ++a)
    {
      p[a] = -0.05f + 1.1f * unit(random);
      at[a] = (p[a] - grid.header.lo[a]) * grid.header.scale[a]; // as the kernel maps it, in float
      outside = outside || !(at[a] >= 0.0f && at[a] < float(resolution[a]));
    }
    std::vector<std::uint32_t> holders;
    for (std::uint32_t c = 0; c < boxes.size(); ++c)
      if (boxHolds(boxes[c].lo, boxes[c].hi, p))
        holders.push_back(c);
    if (outside)
    {
      EXPECT_TRUE(holders.empty()) << "a box holds a point outside the grid";
      continue;
    }
    const std::uint32_t start = grid.startOf(p);
    if (start == RQV_BVH_NO_CELL)
    {
      ++empty;
      EXPECT_TRUE(holders.empty()) << "a voxel marked empty has a box holding a point in it";
      continue;
    }
    belowRoot += start != 0;
    const auto [from, to] = cellsBelow(start);
    for (std::uint32_t c : holders)
    {
      ++held;
      EXPECT_TRUE(from <= c && c <= to) << "box " << c << " is not below the voxel's start " << start;
    }
  }
  EXPECT_GT(empty, 1000u);
  EXPECT_GT(belowRoot, 10000u);
  EXPECT_GT(held, 5000u);
}

// 3000 points in cells near their faces, and every fifth mesh point (on faces, edges and corners): where two
// ways of reading the same cells would first part.
std::vector<double> pointsInCellsAndOnFaces(const Mesh& m)
{
  std::vector<double> xyz = procedural::pointsInCells(m, 3000, 0.05, 3);
  for (std::size_t p = 0; p < m.pointCount(); p += 5)
    xyz.insert(xyz.end(), m.points.begin() + std::ptrdiff_t(3 * p), m.points.begin() + std::ptrdiff_t(3 * p + 3));
  return xyz;
}

// bvh with each tet's corners in cell order (BuildOptions::tetCorners) runs the same test on the same
// floats: the same cells, parametric coordinates and scalars bit for bit, and the same image; cell-id
// queries then read neither the point ids nor the points, which the memory report shows. rt-bvh's
// candidates likewise. A mesh with other cells than tets ignores the option.
TEST(Bvh, TetCornersGiveTheSameAnswersAndReadNoPointsForIds)
{
  Mesh m = procedural::tetGrid(9, 0.25, 11);
  procedural::addPointField(m, procedural::smoothField);
  const std::vector<double> xyz = pointsInCellsAndOnFaces(m);
  const std::size_t n = xyz.size() / 3;
  BuildOptions build = BuildOptions::forDevice(*testDevice());
  for (const unsigned width : { 2u, 4u })
  {
    SCOPED_TRACE(width);
    build.bvhWidth = width;
    build.tetCorners = false;
    Scene shared(testDevice(), m, build);
    build.tetCorners = true;
    Scene own(testDevice(), m, build);
    EXPECT_FALSE(shared.specialisation(Method::Bvh, Output::CellId).tetCorners);
    EXPECT_TRUE(own.specialisation(Method::Bvh, Output::CellId).tetCorners);
    std::vector<std::int64_t> cellsShared(n), cellsOwn(n);
    std::vector<double> pcShared(3 * n), pcOwn(3 * n);
    std::vector<float> valuesShared(n), valuesOwn(n);
    shared.locateParametric(Method::Bvh, xyz.data(), n, cellsShared.data(), pcShared.data());
    own.locateParametric(Method::Bvh, xyz.data(), n, cellsOwn.data(), pcOwn.data());
    EXPECT_EQ(cellsShared, cellsOwn);
    EXPECT_EQ(pcShared, pcOwn);
    shared.sample(Method::Bvh, xyz.data(), n, valuesShared.data());
    own.sample(Method::Bvh, xyz.data(), n, valuesOwn.data());
    EXPECT_EQ(0, std::memcmp(valuesShared.data(), valuesOwn.data(), n * sizeof(float)));
    std::size_t inside = 0;
    for (std::int64_t c : cellsOwn)
      inside += c >= 0;
    EXPECT_GT(inside, n / 2);

    const MemoryReport ids = own.memory(Method::Bvh, Output::CellId);
    EXPECT_EQ(ids.buffers.count("tet corners"), 1u);
    EXPECT_EQ(ids.buffers.count("points"), 0u);
    EXPECT_EQ(ids.buffers.count("cell point ids"), 0u);
    const MemoryReport values = own.memory(Method::Bvh, Output::Scalar);
    EXPECT_EQ(values.buffers.count("points"), 1u) << "interpolation reads the points' ids and values";
    EXPECT_EQ(shared.memory(Method::Bvh, Output::CellId).buffers.count("tet corners"), 0u);

    RenderRequest request = tiltedView(48);
    std::vector<std::uint32_t> imageShared(48 * 48), imageOwn(48 * 48);
    shared.render(Method::Bvh, request, imageShared.data());
    own.render(Method::Bvh, request, imageOwn.data());
    EXPECT_EQ(imageShared, imageOwn);
  }
  // rt-bvh's candidates read them too.
  build.tetCorners = false;
  Scene shared(testDevice(), m, build);
  build.tetCorners = true;
  Scene own(testDevice(), m, build);
  if (testDevice()->rayPath() != RayPath::None)
  {
    std::vector<std::int64_t> cellsShared(n), cellsOwn(n);
    std::vector<double> pcShared(3 * n), pcOwn(3 * n);
    shared.locateParametric(Method::RtBvh, xyz.data(), n, cellsShared.data(), pcShared.data());
    own.locateParametric(Method::RtBvh, xyz.data(), n, cellsOwn.data(), pcOwn.data());
    EXPECT_EQ(cellsShared, cellsOwn);
    EXPECT_EQ(pcShared, pcOwn);
    EXPECT_TRUE(own.specialisation(Method::RtBvh, Output::CellId).tetCorners);
    EXPECT_EQ(own.memory(Method::RtBvh, Output::CellId).buffers.count("cell point ids"), 0u);
  }
  Mesh mixed = procedural::mixedMesh(4);
  Scene notTets(testDevice(), mixed, build);
  EXPECT_FALSE(notTets.specialisation(Method::Bvh, Output::CellId).tetCorners);
  EXPECT_EQ(notTets.memory(Method::Bvh, Output::CellId).buffers.count("tet corners"), 0u);
}

} // namespace

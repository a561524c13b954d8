// The scene's promises: bad input gets its error; the kernels are specialised to what the scene holds;
// the memory report names exactly the buffers a method reads.
#include "KernelTestSupport.h"
#include "Kernels/SceneTuning.h"

#include <gtest/gtest.h>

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

std::shared_ptr<Device> testDevice()
{
  return rayTracingDevice();
}

// One of the marcher's optional structures on or off, the others on (their defaults).
void tune(Scene& scene, bool RenderTuning::*structure, bool on)
{
  RenderTuning tuning;
  tuning.*structure = on;
  SceneTuning::setRenderTuning(scene, tuning);
}

template <typename F>
std::string errorOf(F&& f)
{
  try
  {
    f();
  }
  catch (const std::exception& e)
  {
    return e.what();
  }
  return "";
}

// The range of cells [first, last] in the subtree below pair `root`, by walking it.
std::pair<std::uint32_t, std::uint32_t> cellRangeBelow(const std::vector<gpu::BvhPair>& pairs, std::uint32_t root)
{
  std::uint32_t first = ~0u, last = 0;
  std::vector<std::uint32_t> stack{ root };
  while (!stack.empty())
  {
    const gpu::BvhPair& pair = pairs[stack.back()];
    stack.pop_back();
    for (const gpu::BvhChild& c : pair.child)
      if (c.count > 0)
      {
        first = std::min(first, c.index);
        last = std::max(last, c.index + c.count - 1);
      }
      else if (c.index != 0)
        stack.push_back(c.index);
  }
  return { first, last };
}

// Whether the box [lo, hi] holds p, its bounds included.
bool boxHolds(const float lo[3], const float hi[3], const float p[3])
{
  return p[0] >= lo[0] && p[1] >= lo[1] && p[2] >= lo[2] && p[0] <= hi[0] && p[1] <= hi[1] && p[2] <= hi[2];
}

// The same for a tree child's box.
bool boxHolds(const gpu::BvhChild& c, const float p[3])
{
  return boxHolds(glm::value_ptr(c.lo), glm::value_ptr(c.hi), p);
}

// The same below node `root` of the wide tree.
std::pair<std::uint32_t, std::uint32_t> cellRangeBelow(const std::vector<gpu::BvhQuad>& quads, std::uint32_t root)
{
  std::uint32_t first = ~0u, last = 0;
  std::vector<std::uint32_t> stack{ root };
  while (!stack.empty())
  {
    const gpu::BvhQuad& node = quads[stack.back()];
    stack.pop_back();
    for (int k = 0; k < 4; ++k)
    {
      const QuadChild c = quadChild(node, k);
      if (!c.exists)
        continue;
      if (c.ref & RQV_BVH_LEAF)
      {
        first = std::min(first, quadLeafFirst(c.ref));
        last = std::max(last, quadLeafFirst(c.ref) + quadLeafCount(c.ref) - 1);
      }
      else
        stack.push_back(c.ref);
    }
  }
  return { first, last };
}

// `n` boxes of half size 0.01 spread along x in order (as cell boxes in Morton order are), random in y, z.
std::vector<Box> boxesAlongX(std::size_t n, std::mt19937& random)
{
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  std::vector<Box> boxes(n);
  for (std::size_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a)
    {
      const float c = a == 0 ? float(i) / float(n) : unit(random);
      boxes[i].lo[a] = c - 0.01f;
      boxes[i].hi[a] = c + 0.01f;
    }
  return boxes;
}

// 300 random ranges [first[i], last[i]] of up to 200 of `n` cells, mostly short.
void randomRanges(std::size_t n, std::mt19937& random, std::vector<std::uint32_t>& first, std::vector<std::uint32_t>& last)
{
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  for (int i = 0; i < 300; ++i)
  {
    const std::uint32_t a = std::uint32_t(unit(random) * float(n - 1)), width = std::uint32_t(unit(random) * unit(random) * 200);
    first.push_back(a);
    last.push_back(std::min<std::uint32_t>(std::uint32_t(n - 1), a + width));
  }
}

// The cells of `block` whose centre (the mean of their points) `keep` accepts, on all of its points: a
// mesh with gaps in it.
Mesh cellsWhoseCentre(const Mesh& block, const std::function<bool(double x, double y)>& keep)
{
  Mesh m;
  for (std::size_t p = 0; p < block.pointCount(); ++p)
    m.addPoint(block.points[3 * p], block.points[3 * p + 1], block.points[3 * p + 2]);
  for (std::size_t c = 0; c < block.cellCount(); ++c)
  {
    double x = 0, y = 0;
    for (std::int64_t k = 0; k < block.cellSize(c); ++k)
    {
      x += block.points[3 * block.cellPoints(c)[k]] / double(block.cellSize(c));
      y += block.points[3 * block.cellPoints(c)[k] + 1] / double(block.cellSize(c));
    }
    if (keep(x, y))
      m.addCell(block.cellPoints(c), std::size_t(block.cellSize(c)));
  }
  return m;
}

TEST(BadInput, EmptyMesh)
{
  EXPECT_NE(errorOf([] { Scene(testDevice(), Mesh()); }).find("empty"), std::string::npos);
}

TEST(BadInput, PointIdOutOfRange)
{
  Mesh m = procedural::singleCell(CellType::Tetra);
  m.connectivity[2] = 99;
  EXPECT_NE(errorOf([&] { Scene(testDevice(), m); }).find("refers to point 99"), std::string::npos);
  m.connectivity[2] = -1;
  EXPECT_NE(errorOf([&] { Scene(testDevice(), m); }).find("refers to point -1"), std::string::npos);
}

TEST(BadInput, UnsupportedCellSize)
{
  Mesh m = procedural::singleCell(CellType::Hexahedron);
  m.addCell({ 0, 1, 2, 3, 4, 5, 6 });
  EXPECT_NE(errorOf([&] { Scene(testDevice(), m); }).find("has 7 points"), std::string::npos);
}

TEST(BadInput, NonFinitePoint)
{
  Mesh m = procedural::singleCell(CellType::Wedge);
  m.points[4] = std::nan("");
  EXPECT_NE(errorOf([&] { Scene(testDevice(), m); }).find("non-finite"), std::string::npos);
}

TEST(BadInput, ScalarCountMismatch)
{
  Mesh m = procedural::singleCell(CellType::Pyramid);
  m.association = ScalarAssociation::Points;
  m.scalars = { 1, 2 };
  EXPECT_NE(errorOf([&] { Scene(testDevice(), m); }).find("2 scalars for 5 points"), std::string::npos);
}

TEST(BadInput, ScalarQueryWithoutScalars)
{
  Scene scene(testDevice(), procedural::singleCell(CellType::Tetra));
  const double p[3] = { 0.2, 0.2, 0.2 };
  float v;
  EXPECT_NE(errorOf([&] { scene.sample(Method::Bvh, p, 1, &v); }).find("without scalars"), std::string::npos);
}

TEST(BadInput, UnknownMethodName)
{
  EXPECT_NE(errorOf([] { parseMethod("octree"); }).find("methods are bvh, rt-bvh"), std::string::npos);
}

// No GPU on this machine: asking for one is a clear NoDevice, not a crash. (On a machine with a GPU the
// same request must give a GPU.)
TEST(BadInput, GpuAskedForWhereThereIsNone)
{
  DeviceOptions options;
  options.kind = DeviceOptions::Kind::Gpu;
  try
  {
    Device device(options);
    EXPECT_FALSE(device.info().isCpu);
  }
  catch (const NoDevice& e)
  {
    EXPECT_NE(std::string(e.what()).find("no GPU device"), std::string::npos) << e.what();
  }
}

TEST(Specialisation, TetsOnlyHasNoNewton)
{
  Mesh mesh = procedural::tetGrid(2);
  procedural::addPointField(mesh, procedural::smoothField);
  Scene scene(testDevice(), mesh);
  for (Method m : kAllMethods)
  {
    const Specialisation s = scene.specialisation(m, Output::Scalar);
    EXPECT_TRUE(s.tetra);
    EXPECT_FALSE(s.newton()) << s.describe();
    EXPECT_EQ(s.cellStride, 4u);
    EXPECT_FALSE(s.bilinear) << methodName(m);
    // Only rep-faces needs a final test (its false positives outside the mesh); the shared methods
    // read the cell from the face's side.
    EXPECT_EQ(s.finalTest, m == Method::RepFaces || m == Method::Bvh || m == Method::RtBvh) << methodName(m);
  }
}

TEST(Memory, SharedFacesReadNoCellsForIds)
{
  Scene scene(testDevice(), procedural::tetGrid(3));
  for (Method m : { Method::SharedFaces, Method::SharedBilinearFaces })
  {
    const MemoryReport r = scene.memory(m, Output::CellId);
    EXPECT_EQ(r.buffers.count("points"), 0u) << r.describe();
    EXPECT_EQ(r.buffers.count("cell point ids"), 0u) << r.describe();
    EXPECT_GT(r.buffers.at("triangle sides"), 0u);
    EXPECT_EQ(r.buffers.count("blas input points"), 0u) << "build input is freed";
  }
  const MemoryReport rep = scene.memory(Method::RepFaces, Output::CellId);
  EXPECT_EQ(rep.buffers.count("triangle cells"), 0u) << "a uniform mesh derives the cell from the triangle index";
}

TEST(Specialisation, MixedMeshHasEveryTypeAndOffsets)
{
  Mesh mesh = procedural::mixedMesh(4);
  procedural::addCellField(mesh, procedural::smoothField);
  Scene scene(testDevice(), mesh);
  const Specialisation s = scene.specialisation(Method::Bvh, Output::Scalar);
  EXPECT_TRUE(s.tetra && s.pyramid && s.wedge && s.hexahedron);
  EXPECT_TRUE(s.newton());
  EXPECT_EQ(s.cellStride, 0u);
  EXPECT_TRUE(s.cellScalars);
  EXPECT_FALSE(scene.specialisation(Method::Bvh, Output::CellId).cellScalars);
}

TEST(Memory, CellDataUploadsNoPointScalarsAndIdsNoScalars)
{
  Mesh mesh = procedural::hexGrid(3, 3, 3);
  procedural::addCellField(mesh, procedural::smoothField);
  Scene scene(testDevice(), mesh);
  for (Method m : { Method::Bvh, Method::RtBvh })
  {
    const MemoryReport ids = scene.memory(m, Output::CellId);
    EXPECT_EQ(ids.buffers.count("point scalars"), 0u) << ids.describe();
    EXPECT_EQ(ids.buffers.count("cell scalars"), 0u) << ids.describe();
    EXPECT_EQ(ids.buffers.count("cell offsets"), 0u) << "a uniform mesh needs no offsets: " << ids.describe();
    const MemoryReport values = scene.memory(m, Output::Scalar);
    EXPECT_EQ(values.buffers.count("point scalars"), 0u) << values.describe();
    EXPECT_GE(values.buffers.at("cell scalars"), ids.cells * sizeof(float)) << values.describe();
    EXPECT_LT(values.buffers.at("cell scalars"), ids.cells * sizeof(float) + 4096) << values.describe();
  }
}

TEST(Memory, ReportAddsUpAndPeakBoundsFinal)
{
  Mesh mesh = procedural::mixedMesh(5);
  Scene scene(testDevice(), mesh);
  for (Method m : { Method::Bvh, Method::RtBvh })
  {
    const MemoryReport r = scene.memory(m, Output::CellId);
    std::uint64_t sum = 0;
    for (const auto& [name, bytes] : r.buffers)
      sum += bytes;
    EXPECT_EQ(sum, r.finalBytes);
    EXPECT_GE(r.peakBytes, r.finalBytes);
    EXPECT_GT(r.buffers.at("points"), 0u);
    EXPECT_GT(r.buffers.at("cell point ids"), 0u);
    EXPECT_GT(r.buffers.at("cell offsets"), 0u);
    if (m == Method::Bvh)
      EXPECT_GT(r.buffers.at("bvh nodes"), 0u);
    else
    {
      EXPECT_GT(r.buffers.at("blas"), 0u);
      EXPECT_GT(r.peakBytes, r.finalBytes) << "the build's scratch and uncompacted BLAS count in the peak";
      EXPECT_EQ(r.buffers.count("blas build scratch"), 0u) << "scratch is freed after the build";
    }
  }
}

// Acceleration structures are split into groups of 2^20 primitives: a mesh just over one group must
// answer correctly in both groups.
TEST(AccelerationStructure, TwoGroupsAnswerAcrossTheSplit)
{
  const int n = 56; // 6 * 56^3 = 1,053,696 tets: just over 2^20
  Mesh mesh = procedural::tetGrid(n);
  Scene scene(testDevice(), mesh);
  std::vector<std::int64_t> expected;
  const std::vector<double> points = procedural::pointsInCells(mesh, 20000, 1e-3, 5, &expected);
  std::vector<std::int64_t> cells(expected.size());
  scene.locate(Method::RtBvh, points.data(), cells.size(), cells.data());
  EXPECT_EQ(cells, expected);
}

// The device's own time of a query (timestamps) is within the host's wall time around its submission,
// which also holds the recording, the submission and the wait; a chunked query sums its chunks; an empty
// one times nothing.
TEST(Timing, DeviceTimeIsWithinTheHostsTimeAroundTheSubmission)
{
  Mesh mesh = procedural::tetGrid(16);
  Scene scene(testDevice(), mesh);
  const std::vector<double> points = procedural::pointsInCells(mesh, 50000, 0.0, 9);
  std::vector<std::int64_t> cells(points.size() / 3);
  scene.locate(Method::Bvh, points.data(), cells.size(), cells.data());
  const double host = scene.lastKernelSeconds(), device = scene.lastGpuSeconds();
  EXPECT_GT(host, 0.0);
  if (device != -1.0) // -1: a queue without timestamps
  {
    EXPECT_GT(device, 0.0);
    EXPECT_LE(device, host * 1.001 + 1e-6);
  }
  scene.locate(Method::Bvh, points.data(), 0, cells.data());
  EXPECT_EQ(scene.lastKernelSeconds(), 0.0);
  EXPECT_EQ(scene.lastGpuSeconds(), -1.0);
}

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
} // namespace

namespace
{

// A parallel view of the unit cube, tilted so that its edges and faces cross the image obliquely.
RenderRequest tiltedView(std::uint32_t size)
{
  RenderRequest r;
  r.width = r.height = size;
  r.parallel = true;
  const double direction[3] = { -0.35, -0.25, -1.0 };
  for (int a = 0; a < 3; ++a)
    r.viewDirection[a] = direction[a];
  // The image plane at z = 2, wide enough that the cube's shadow leaves a background border.
  const double lo[3] = { -0.1 + 0.7, -0.1 + 0.5, 2.0 };
  for (int a = 0; a < 3; ++a)
  {
    r.pixelDx[a] = a == 0 ? 1.3 / size : 0.0;
    r.pixelDy[a] = a == 1 ? 1.3 / size : 0.0;
    r.pixel00[a] = lo[a] + 0.5 * (r.pixelDx[a] + r.pixelDy[a]);
  }
  r.sampleDistance = 0.02;
  r.scalarMin[0] = 0;
  r.scalarMax[0] = 1;
  for (int i = 0; i < 32; ++i)
  {
    const float x = i / 31.0f;
    r.transfer.insert(r.transfer.end(), { x, 1 - x, 0.5f, -std::log(1.0f - (0.03f + 0.2f * x)) / 0.02f });
  }
  return r;
}

unsigned channelDistance(std::uint32_t a, std::uint32_t b)
{
  unsigned worst = 0;
  for (int c = 0; c < 32; c += 8)
    worst = std::max(worst, unsigned(std::abs(int((a >> c) & 255u) - int((b >> c) & 255u))));
  return worst;
}

} // namespace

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

// bvh's point queries in the marcher start at the voxel's deepest pair (the default) or at the root: the
// same cells are met in the same order, so the image is the same, on a mesh whose gap makes samples near
// the blocks search the tree and find no cell.
TEST(Render, BvhStartsLeaveTheImageUnchanged)
{
  // Columns in a checkerboard.
  Mesh m = cellsWhoseCentre(procedural::hexGrid(10, 10, 10, 0.3, 0.1, 1),
    [](double x, double y) { return std::fmod(std::floor(x * 5) + std::floor(y * 5), 2.0) == 0.0; });
  procedural::addPointField(m, procedural::smoothField);
  Scene scene(testDevice(), m);
  RenderRequest request = tiltedView(48);
  std::vector<std::uint32_t> with(48 * 48), without(48 * 48);
  tune(scene, &RenderTuning::bvhStarts, true);
  scene.render(Method::Bvh, request, with.data());
  tune(scene, &RenderTuning::bvhStarts, false);
  scene.render(Method::Bvh, request, without.data());
  std::size_t visible = 0;
  for (std::uint32_t p : with)
    visible += (p >> 24) > 0;
  EXPECT_GT(visible, with.size() / 5);
  EXPECT_EQ(with, without);

  // The other tree (pairs or the wide tree, BuildOptions::bvhWidth 2 or 4, whichever the device does not
  // default to) with its own starts: the same image to a rounding step (a sample on a face may meet its
  // other cell first, whose interpolation differs in the last bits).
  BuildOptions other = BuildOptions::forDevice(*testDevice());
  other.bvhWidth = other.bvhWidth == 4 ? 2 : 4;
  Scene otherScene(testDevice(), m, other);
  for (bool starts : { true, false })
  {
    tune(otherScene, &RenderTuning::bvhStarts, starts);
    std::vector<std::uint32_t> image(48 * 48);
    otherScene.render(Method::Bvh, request, image.data());
    unsigned worst = 0;
    for (std::size_t i = 0; i < image.size(); ++i)
      worst = std::max(worst, channelDistance(image[i], with[i]));
    EXPECT_LE(worst, 1u) << "starts " << starts;
  }
}

// Adaptive sampling: the coarsest lattice's rays are the full frame's, bit for bit; every other pixel is
// the full frame's too (traced) or lies within the corners of its block at some level, corners that agree
// to the tolerance; the tolerance decides how many are traced, from the lattice and the mesh's silhouette
// alone (tolerance 1) to nearly all.
TEST(Render, AdaptiveSamplingTracesTheLatticeExactlyAndInterpolatesWithinCorners)
{
  Mesh m = procedural::mixedMesh(6);
  procedural::addPointField(m, procedural::smoothField);
  Scene scene(testDevice(), m);
  const std::uint32_t size = 70, block = 8; // 69 = 8 * 8 + 5: partial blocks at the top and right
  RenderRequest request = tiltedView(size);
  std::vector<std::uint32_t> full(size * size), sparse(size * size);
  scene.render(Method::Bvh, request, full.data());
  EXPECT_EQ(scene.lastRenderRays(), full.size());
  std::size_t visible = 0;
  for (std::uint32_t p : full)
    visible += (p >> 24) > 0;
  ASSERT_GT(visible, full.size() / 5) << "the cube fills part of the view";
  ASSERT_LT(visible, full.size() * 9 / 10) << "and leaves background";

  auto node = [&](std::uint32_t i, std::uint32_t s) { return std::min(i * s, size - 1); };
  const std::uint32_t nodes = (size - 1 + block - 1) / block + 1;
  std::size_t previousRays = 0;
  for (double tolerance : { 1.0, 0.1, 0.02, 0.0 })
  {
    SCOPED_TRACE(tolerance);
    request.adaptiveBlock = block;
    request.adaptiveTolerance = tolerance;
    scene.render(Method::Bvh, request, sparse.data());
    const std::size_t rays = scene.lastRenderRays();
    // At tolerance 1 colours split nothing: only where the cube's silhouette or its footprint (where it
    // may show between corners that miss it) crosses a block.
    if (tolerance == 1.0)
    {
      EXPECT_GT(rays, std::size_t(nodes) * nodes);
      EXPECT_LT(rays, full.size() / 2);
    }
    EXPECT_GE(rays, previousRays);
    previousRays = rays;
    std::size_t traced = 0;
    for (std::uint32_t y = 0; y < size; ++y)
      for (std::uint32_t x = 0; x < size; ++x)
      {
        const std::uint32_t p = sparse[y * size + x], f = full[y * size + x];
        if ((x % block == 0 || x == size - 1) && (y % block == 0 || y == size - 1))
          EXPECT_EQ(p, f) << "lattice node " << x << ", " << y;
        if (p == f)
        {
          ++traced;
          continue;
        }
        bool explained = false;
        for (std::uint32_t s = block; s >= 2 && !explained; s /= 2)
        {
          const std::uint32_t bx = std::min(x / s, (size - 2) / s), by = std::min(y / s, (size - 2) / s);
          const std::uint32_t corners[4] = { full[node(by, s) * size + node(bx, s)],
            full[node(by, s) * size + node(bx + 1, s)], full[node(by + 1, s) * size + node(bx, s)],
            full[node(by + 1, s) * size + node(bx + 1, s)] };
          unsigned spread = 0;
          bool within = true;
          for (int c = 0; c < 32; c += 8)
          {
            unsigned lo = 255, hi = 0;
            for (std::uint32_t corner : corners)
            {
              lo = std::min(lo, (corner >> c) & 255u);
              hi = std::max(hi, (corner >> c) & 255u);
            }
            spread = std::max(spread, hi - lo);
            within = within && ((p >> c) & 255u) >= lo && ((p >> c) & 255u) <= hi;
          }
          explained = within && spread <= tolerance * 255.0 + 1e-9;
        }
        EXPECT_TRUE(explained) << "pixel " << x << ", " << y << ": neither traced nor between agreeing corners";
      }
    EXPECT_GT(traced, 0u);
  }
  EXPECT_GT(previousRays, std::size_t(nodes) * nodes + full.size() / 10) << "tolerance 0 refines the cube's blocks";
  EXPECT_LT(previousRays, full.size()) << "and interpolates the background's";
}

// The occupancy grid changes no pixel: on a mesh of two blocks with a gap between them (where, without a
// boundary shell, bvh's samples each cost a failing point query), with the grid and without, every
// method's frame is the same up to the boundary crossings' rounding.
TEST(Render, OccupancyGridLeavesTheImageUnchanged)
{
  const Mesh block = procedural::hexGrid(8, 8, 8, 0.3, 0.1, 1);
  Mesh m = cellsWhoseCentre(block, [](double x, double) { return x < 0.35 || x > 0.65; }); // the middle slab removed
  ASSERT_LT(m.cellCount(), block.cellCount());
  procedural::addPointField(m, procedural::smoothField);
  Scene scene(testDevice(), m);
  RenderRequest request = tiltedView(48);
  std::vector<std::uint32_t> with(48 * 48), without(48 * 48);
  for (Method method : { Method::Bvh, Method::SharedFaces })
  {
    SCOPED_TRACE(methodName(method));
    for (bool coherent : { true, false })
    {
      request.coherent = coherent;
      tune(scene, &RenderTuning::occupancy, true);
      scene.render(method, request, with.data());
      tune(scene, &RenderTuning::occupancy, false);
      scene.render(method, request, without.data());
      std::size_t visible = 0;
      for (std::uint32_t p : with)
        visible += (p >> 24) > 0;
      EXPECT_GT(visible, with.size() / 5);
      // The same samples in the same cells; where a ray crosses the boundary, the bisection's walks start
      // from the cell a sample was found in, which may be either side of a face: a few pixels within 2/255.
      unsigned worst = 0;
      std::size_t differ = 0;
      for (std::size_t i = 0; i < with.size(); ++i)
      {
        worst = std::max(worst, channelDistance(with[i], without[i]));
        differ += with[i] != without[i];
      }
      EXPECT_LE(worst, 2u) << (coherent ? "coherent" : "plain");
      EXPECT_LE(differ, with.size() / 100) << (coherent ? "coherent" : "plain");
    }
  }
}

// The tets' records (inverse edge matrix and scalars, one read a tet) give the image of the path that
// reads vertices and scalars, up to float rounding on faces; and they follow new scalars, point or cell.
TEST(Render, TetRecordsGiveTheVertexPathsImageAndFollowTheScalars)
{
  Mesh m = procedural::tetGrid(7, 0.2, 3);
  procedural::addPointField(m, procedural::smoothField);
  Scene scene(testDevice(), m);
  RenderRequest request = tiltedView(64);
  std::vector<std::uint32_t> records(64 * 64), vertices(64 * 64);
  auto compare = [&](const char* what) {
    SCOPED_TRACE(what);
    tune(scene, &RenderTuning::tetRecords, true);
    scene.render(Method::Bvh, request, records.data());
    tune(scene, &RenderTuning::tetRecords, false);
    scene.render(Method::Bvh, request, vertices.data());
    std::size_t close = 0, visible = 0;
    for (std::size_t i = 0; i < records.size(); ++i)
    {
      close += channelDistance(records[i], vertices[i]) <= 2;
      visible += (vertices[i] >> 24) > 0;
    }
    EXPECT_GT(visible, records.size() / 5);
    EXPECT_GE(close, records.size() * 998 / 1000);
  };
  compare("point scalars");
  // New values, then cell scalars: records built for the old ones must not be reused.
  std::vector<float> reversed(m.pointCount());
  for (std::size_t p = 0; p < m.pointCount(); ++p)
    reversed[p] = 1.0f - m.scalars[p];
  scene.setScalars(reversed, ScalarAssociation::Points);
  compare("new point scalars");
  std::vector<float> perCell(m.cellCount());
  for (std::size_t c = 0; c < m.cellCount(); ++c)
    perCell[c] = float(c % 7) / 6.0f;
  scene.setScalars(perCell, ScalarAssociation::Cells);
  compare("cell scalars");
}

// Build options by device: a CPU device (lavapipe) keeps the pre-split its BVH builder needs and leaves of
// 4 cells; a GPU drops the pre-split and takes leaves of 2 (BENCHMARKS.md, "A fifth run").
TEST(BuildOptions, ForDeviceFollowsTheDeviceType)
{
  const std::shared_ptr<Device> device = testDevice();
  const BuildOptions options = BuildOptions::forDevice(*device);
  EXPECT_EQ(options.presplit, device->info().isCpu);
  EXPECT_EQ(options.bvhLeafSize, device->info().isCpu ? 4u : 2u);
  EXPECT_EQ(options.bvhWidth, device->info().isCpu ? 4u : 2u);
  EXPECT_TRUE(options.localRayLength);
}

// The query order's passes on their own: every query's index comes back exactly once, and the indices run
// along the Morton curve of their points' bins (points outside the box and NaN included).
TEST(QueryOrder, EveryQueryOnceInBinOrder)
{
  auto device = testDevice();
  const float lo[3] = { 0.0f, 0.0f, 0.0f }, hi[3] = { 1.0f, 2.0f, 4.0f };
  QueryOrder order(*device, lo, hi);
  std::mt19937 random(11);
  std::uniform_real_distribution<float> unit(-0.1f, 1.1f);
  const std::uint32_t n = 20011;
  std::vector<float> points(3 * n);
  for (std::uint32_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a)
      points[3 * i + a] = unit(random) * hi[a];
  points[3 * 17 + 1] = std::nanf("");
  Buffer in(*device, "points", points.size() * 4, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, MemoryUse::Device);
  Buffer out(*device, "ordered indices", std::size_t(n) * 4, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, MemoryUse::Device);
  in.upload(points.data(), points.size() * 4);
  device->submit([&](VkCommandBuffer cmd) { order.record(cmd, in.address(), out.address(), n); });
  std::vector<std::uint32_t> indices(n);
  out.download(indices.data(), indices.size() * 4);

  const std::uint32_t bits = QueryOrder::binBits(n);
  EXPECT_GE(bits, 2u);
  auto bin = [&](const float* p) {
    std::uint32_t key = 0;
    for (int a = 0; a < 3; ++a)
    {
      float at = (p[a] - lo[a]) * (float(1u << bits) / (hi[a] - lo[a]));
      if (std::isnan(p[0]) || std::isnan(p[1]) || std::isnan(p[2]))
        at = 0.0f;
      const auto q = std::uint32_t(std::clamp(at, 0.0f, float((1u << bits) - 1)));
      for (std::uint32_t b = 0; b < bits; ++b)
        key |= ((q >> b) & 1u) << (3 * b + a);
    }
    return key;
  };
  std::vector<int> seen(n, 0);
  std::uint32_t previous = 0;
  for (std::uint32_t k = 0; k < n; ++k)
  {
    ASSERT_LT(indices[k], n);
    ++seen[indices[k]];
    const std::uint32_t key = bin(points.data() + 3 * indices[k]);
    EXPECT_GE(key, previous) << "index " << k << " is out of bin order";
    previous = key;
  }
  EXPECT_EQ(std::count(seen.begin(), seen.end(), 1), std::ptrdiff_t(n));
  EXPECT_GT(order.memoryBytes(), 0u);
}

// Every method answers an ordered batch exactly as the same points in the order given: cell ids, values
// and parametric coordinates, bit for bit (each query is computed alike; the face methods' random ray
// directions follow the query's own index), on a mixed mesh with points outside it and a NaN.
TEST(QueryOrder, OrderedBatchesGiveTheGivenOrdersAnswers)
{
  Mesh m = procedural::mixedMesh(6);
  procedural::addPointField(m, procedural::smoothField);
  std::vector<double> xyz;
  std::mt19937 random(3);
  std::uniform_real_distribution<double> unit(-0.1, 1.1);
  for (int i = 0; i < 6000; ++i)
    for (int a = 0; a < 3; ++a)
      xyz.push_back(unit(random));
  xyz[3 * 100 + 2] = std::nan("");
  const std::size_t n = xyz.size() / 3;
  ASSERT_GE(n, std::size_t(QueryOrder::minimumBatch));
  // On both dispatch paths (the ray-tracing pipeline's shaders wait on the order's passes by another stage);
  // a GPU whose driver offers one path only tests that one (deviceIfAvailable fails lavapipe without both).
  int pathsRun = 0;
  for (RayPath path : rayPaths())
  {
    std::shared_ptr<Device> device = deviceIfAvailable(path);
    if (!device)
      continue;
    ++pathsRun;
    // Two scenes (as given, ordered): one's output buffers never hold the other's answers.
    Scene scenes[2] = { Scene(device, m), Scene(device, m) };
    QueryOptions given = SceneTuning::queryOptions(scenes[0]);
    given.spatialOrder = QueryOptions::SpatialOrder::Off;
    SceneTuning::setQueryOptions(scenes[0], given);
    ASSERT_EQ(SceneTuning::queryOptions(scenes[1]).spatialOrder, QueryOptions::SpatialOrder::Auto) << "the default";
    for (Method method : { Method::Bvh, Method::RtBvh, Method::SharedFaces, Method::SharedBilinearFaces })
    {
      std::vector<std::int64_t> cells[2];
      std::vector<float> values[2];
      std::vector<double> pcoords[2];
      for (int k = 0; k < 2; ++k)
      {
        Scene& scene = scenes[k];
        cells[k].resize(n);
        values[k].resize(n);
        pcoords[k].resize(3 * n);
        scene.locate(method, xyz.data(), n, cells[k].data());
        EXPECT_EQ(SceneTuning::lastQueriesOrdered(scene), k >= 1) << methodName(method) << ", " << rayPathName(path);
        scene.sample(method, xyz.data(), n, values[k].data());
        std::vector<std::int64_t> withParametric(n);
        scene.locateParametric(method, xyz.data(), n, withParametric.data(), pcoords[k].data());
        EXPECT_EQ(withParametric, cells[k]) << methodName(method) << ", " << rayPathName(path);
      }
      std::size_t inside = 0;
      for (std::int64_t c : cells[0])
        inside += c >= 0;
      EXPECT_GT(inside, n / 2) << methodName(method) << ", " << rayPathName(path);
      EXPECT_LT(inside, n) << methodName(method) << ", " << rayPathName(path);
      const std::string what = std::string(methodName(method)) + ", " + rayPathName(path);
      EXPECT_EQ(cells[0], cells[1]) << what;
      EXPECT_EQ(0, std::memcmp(values[0].data(), values[1].data(), n * sizeof(float))) << what;
      EXPECT_EQ(pcoords[0], pcoords[1]) << what;
    }
  }
  EXPECT_GE(pathsRun, 1) << "no dispatch path on this device";
}

// Points already in a spatial order (cell centres along the cells' Morton order) and small batches run as
// given by default: the order would cost its passes and gain nothing. Always orders them too.
TEST(QueryOrder, CoherentAndSmallBatchesRunAsGiven)
{
  Mesh m = procedural::tetGrid(12);
  const std::vector<double> centres = procedural::cellCentres(m);
  std::vector<std::uint32_t> byMorton = mortonOrder(std::vector<float>(centres.begin(), centres.end()));
  std::vector<double> sorted;
  for (std::uint32_t i : byMorton)
    sorted.insert(sorted.end(), centres.begin() + 3 * i, centres.begin() + 3 * i + 3);
  const std::size_t n = sorted.size() / 3;
  ASSERT_GE(n, std::size_t(QueryOrder::minimumBatch));
  Scene scene(testDevice(), m);
  std::vector<std::int64_t> cells(n);
  scene.locate(Method::Bvh, sorted.data(), n, cells.data());
  EXPECT_FALSE(SceneTuning::lastQueriesOrdered(scene));
  for (std::size_t k = 0; k < n; ++k)
    ASSERT_EQ(cells[k], std::int64_t(byMorton[k]));
  // The same points shuffled are ordered, and give the same cells.
  std::vector<std::size_t> shuffle(n);
  for (std::size_t k = 0; k < n; ++k)
    shuffle[k] = k;
  std::shuffle(shuffle.begin(), shuffle.end(), std::mt19937(9));
  std::vector<double> shuffled;
  for (std::size_t k : shuffle)
    shuffled.insert(shuffled.end(), sorted.begin() + 3 * k, sorted.begin() + 3 * k + 3);
  scene.locate(Method::Bvh, shuffled.data(), n, cells.data());
  EXPECT_TRUE(SceneTuning::lastQueriesOrdered(scene));
  for (std::size_t k = 0; k < n; ++k)
    ASSERT_EQ(cells[k], std::int64_t(byMorton[shuffle[k]]));
  scene.locate(Method::Bvh, shuffled.data(), QueryOrder::minimumBatch - 1, cells.data());
  EXPECT_FALSE(SceneTuning::lastQueriesOrdered(scene));
  // Always: the coherent batch too, with the same cells.
  QueryOptions always = SceneTuning::queryOptions(scene);
  always.spatialOrder = QueryOptions::SpatialOrder::Always;
  SceneTuning::setQueryOptions(scene, always);
  scene.locate(Method::Bvh, sorted.data(), n, cells.data());
  EXPECT_TRUE(SceneTuning::lastQueriesOrdered(scene));
  for (std::size_t k = 0; k < n; ++k)
    ASSERT_EQ(cells[k], std::int64_t(byMorton[k]));
}

// QueryOptions::launches repeats each submission's queries back to back: the same answers, for a batch put
// in the query order too; out-of-range counts are refused.
TEST(QueryLaunches, RepeatedLaunchesGiveTheSameAnswers)
{
  const Mesh m = procedural::tetGrid(10, 0.2, 5);
  const std::vector<double> xyz = procedural::pointsInCells(m, std::max<std::size_t>(QueryOrder::minimumBatch, 5000), 0.0, 9);
  const std::size_t n = xyz.size() / 3;
  Scene scene(testDevice(), m);
  QueryOptions options = SceneTuning::queryOptions(scene);
  options.spatialOrder = QueryOptions::SpatialOrder::Always;
  SceneTuning::setQueryOptions(scene, options);
  std::vector<std::int64_t> once(n), repeated(n);
  for (Method method : { Method::Bvh, Method::RtBvh })
  {
    options.launches = 1;
    SceneTuning::setQueryOptions(scene, options);
    scene.locate(method, xyz.data(), n, once.data());
    options.launches = 4;
    SceneTuning::setQueryOptions(scene, options);
    scene.locate(method, xyz.data(), n, repeated.data());
    EXPECT_TRUE(SceneTuning::lastQueriesOrdered(scene));
    EXPECT_EQ(once, repeated) << methodName(method);
    EXPECT_EQ(std::count(once.begin(), once.end(), std::int64_t(-1)), 0) << methodName(method);
  }
  for (unsigned bad : { 0u, 1001u })
  {
    options.launches = bad;
    EXPECT_NE(errorOf([&] { SceneTuning::setQueryOptions(scene, options); }), "") << bad;
  }
}

// The measuring stages (QueryOptions::Stage) return what they promise, and leave the full query's
// kernel as it was: a stage is its own kernel, never the answers'.
TEST(QueryStage, EachStageReturnsWhatItPromises)
{
  const Mesh m = procedural::tetGrid(8);
  std::vector<double> xyz = procedural::cellCentres(m);
  const std::size_t inside = xyz.size() / 3;
  for (double far : { -5.0, 7.0 })
    xyz.insert(xyz.end(), { far, 0.5, 0.5 });
  const std::size_t n = xyz.size() / 3;
  Scene scene(testDevice(), m);
  std::vector<std::int64_t> full(n), cells(n);
  scene.locate(Method::Bvh, xyz.data(), n, full.data());
  for (std::size_t k = 0; k < inside; ++k)
    ASSERT_EQ(full[k], std::int64_t(k));
  auto staged = [&](QueryOptions::Stage stage, Method method) {
    QueryOptions options = SceneTuning::queryOptions(scene);
    options.stage = stage;
    SceneTuning::setQueryOptions(scene, options);
    std::fill(cells.begin(), cells.end(), std::int64_t(-7));
    scene.locate(method, xyz.data(), n, cells.data());
  };
  for (Method method : { Method::Bvh, Method::RtBvh })
  {
    staged(QueryOptions::Stage::ReadPoint, method);
    EXPECT_EQ(std::count(cells.begin(), cells.end(), std::int64_t(-1)), std::ptrdiff_t(n)) << methodName(method);
  }
  staged(QueryOptions::Stage::Start, Method::Bvh);
  // Cell 0 of the scene's own (Morton) order for every point with a start, whatever its id in the mesh.
  ASSERT_GE(cells[0], 0);
  EXPECT_EQ(std::count(cells.begin(), cells.begin() + inside, cells[0]), std::ptrdiff_t(inside));
  EXPECT_EQ(cells[inside], -1);
  EXPECT_EQ(cells[inside + 1], -1);
  // Cell c, the first of a leaf whose box holds point k: near it, within a leaf of at most
  // BuildOptions::bvhLeafSize cells of the grid's 1/8 cubes, if not always its own cell.
  auto expectNear = [&](std::size_t k, std::int64_t c) {
    for (int a = 0; a < 3; ++a)
    {
      double lo = 1e30, hi = -1e30;
      for (std::int64_t j = m.cellOffsets[c]; j < m.cellOffsets[c + 1]; ++j)
      {
        lo = std::min(lo, m.points[3 * m.connectivity[j] + a]);
        hi = std::max(hi, m.points[3 * m.connectivity[j] + a]);
      }
      EXPECT_LT(std::abs(xyz[3 * k + a] - 0.5 * (lo + hi)), 4.0 / 8) << k;
    }
  };
  staged(QueryOptions::Stage::Boxes, Method::Bvh);
  std::size_t notItsOwn = 0;
  for (std::size_t k = 0; k < inside; ++k)
  {
    ASSERT_GE(cells[k], 0) << k;
    expectNear(k, cells[k]);
    notItsOwn += cells[k] != std::int64_t(k);
  }
  EXPECT_GT(notItsOwn, 0u) << "the cell tests were skipped, so some leaves answer with a neighbour";
  EXPECT_EQ(cells[inside], -1);
  // Back to the whole query: the answers are the first run's.
  staged(QueryOptions::Stage::Full, Method::Bvh);
  EXPECT_EQ(cells, full);
  // Stages are for cell ids; Start and Boxes for bvh alone.
  QueryOptions options = SceneTuning::queryOptions(scene);
  options.stage = QueryOptions::Stage::Start;
  SceneTuning::setQueryOptions(scene, options);
  EXPECT_NE(errorOf([&] { scene.locate(Method::RtBvh, xyz.data(), n, cells.data()); }), "");
  std::vector<float> values(n);
  options.stage = QueryOptions::Stage::ReadPoint;
  Mesh withField = m;
  procedural::addPointField(withField, procedural::smoothField);
  Scene sampled(testDevice(), withField);
  SceneTuning::setQueryOptions(sampled, options);
  EXPECT_NE(errorOf([&] { sampled.sample(Method::Bvh, xyz.data(), n, values.data()); }), "");
}

// The image does not depend on where along a ray the samples fall: stretches between samples are
// integrated, entries and exits run from the boundary. On slabs thinner than a step (so that most rays hold
// one sample or none) of tets and of hexes, with point and cell data, renders with the samples at three
// phases (seed 0 and two jitters) differ by at most 2/255 anywhere, for every method that enters by the
// boundary shell's ray (coherent frames; every method on lavapipe, the ray-traced ones on a device with
// ray-tracing pipelines only): without it a stretch thinner than a step can fall between two samples.
TEST(Render, SamplePhaseLeavesTheImageUnchanged)
{
  for (const char* kind : { "tets", "hexes" })
    for (bool cellData : { false, true })
    {
      Mesh m = std::string(kind) == "tets" ? procedural::tetGrid(6) : procedural::hexGrid(6, 6, 6);
      for (std::size_t i = 0; i < m.pointCount(); ++i)
        m.points[3 * i + 2] *= 0.05; // a slab 0.05 thick; the step is 0.02 along the view
      if (cellData)
        procedural::addCellField(m, procedural::smoothField);
      else
        procedural::addPointField(m, procedural::smoothField);
      Scene scene(testDevice(), m);
      RenderRequest request = tiltedView(64);
      request.sampleDistance = 0.04;
      std::vector<std::uint32_t> images[3];
      for (Method method : kAllMethods)
        for (bool coherent : { true })
        {
          if (method == Method::Bvh && testDevice()->rayPath() != RayPath::RayQuery)
            continue; // bvh's compute kernel cannot trace the shell there
          SCOPED_TRACE(std::string(kind) + (cellData ? " cell data " : " point data ") + methodName(method) +
            (coherent ? " coherent" : " plain"));
          request.coherent = coherent;
          const std::uint32_t seeds[3] = { 0, 1, 2 };
          for (int s = 0; s < 3; ++s)
          {
            request.seed = seeds[s];
            images[s].assign(64 * 64, 0);
            scene.render(method, request, images[s].data());
          }
          std::size_t visible = 0;
          for (std::uint32_t p : images[0])
            visible += (p >> 24) > 8;
          EXPECT_GT(visible, images[0].size() / 4);
          for (int s = 1; s < 3; ++s)
          {
            unsigned worst = 0;
            std::size_t at = 0;
            for (std::size_t i = 0; i < images[0].size(); ++i)
              if (channelDistance(images[0][i], images[s][i]) > worst)
              {
                worst = channelDistance(images[0][i], images[s][i]);
                at = i;
              }
            EXPECT_LE(worst, 2u) << "seed " << seeds[s] << " at pixel " << at % 64 << ", " << at / 64;
          }
        }
    }
}

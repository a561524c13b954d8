// The scene's promises: bad input gets its error; the kernels are specialised to what the scene holds;
// the memory report names exactly the buffers a method reads.
#include "KernelTestSupport.h"

#include <gtest/gtest.h>

#include "Kernels/Bvh.h"

#include <cmath>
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
  auto holds = [](const float lo[3], const float hi[3], const float p[3]) {
    return p[0] >= lo[0] && p[1] >= lo[1] && p[2] >= lo[2] && p[0] <= hi[0] && p[1] <= hi[1] && p[2] <= hi[2];
  };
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
      if (n.count > 0 && holds(n.lo, n.hi, p))
        expected.push_back(n.leftOrFirst);
    std::vector<std::uint32_t> stack{ 0 };
    std::size_t visits = 0; // a wrong index could cycle: each pair is visited at most once per point
    while (!stack.empty() && ++visits <= pairs.size())
    {
      const gpu::BvhPair& pair = pairs[stack.back()];
      stack.pop_back();
      for (const gpu::BvhChild& c : pair.child)
        if (holds(c.lo, c.hi, p))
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
  EXPECT_TRUE(holds(one[0].child[0].lo, one[0].child[0].hi, inside));
  EXPECT_FALSE(holds(one[0].child[1].lo, one[0].child[1].hi, inside));
  const std::vector<gpu::BvhPair> none = pairBvh(buildBvh({}));
  ASSERT_EQ(none.size(), 1u);
  for (const gpu::BvhChild& c : none[0].child)
    EXPECT_FALSE(holds(c.lo, c.hi, inside));
}

} // namespace

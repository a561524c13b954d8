// The scene's promises: bad input gets its error; the kernels are specialised to what the scene holds;
// the memory report names exactly the buffers a method reads; device time and build options by device.
// The scene's other suites (one executable, TestScene): TestSceneBvh.cpp, TestSceneRender.cpp,
// TestSceneQueryOrder.cpp.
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

// Build options by device: a CPU device (lavapipe) keeps the pre-split its BVH builder needs and leaves of
// 4 cells; a GPU drops the pre-split and takes leaves of 2, and bvh's tree as pairs.
TEST(BuildOptions, ForDeviceFollowsTheDeviceType)
{
  const std::shared_ptr<Device> device = testDevice();
  const BuildOptions options = BuildOptions::forDevice(*device);
  EXPECT_EQ(options.presplit, device->info().isCpu);
  EXPECT_EQ(options.bvhLeafSize, device->info().isCpu ? 4u : 2u);
  EXPECT_EQ(options.bvhWidth, device->info().isCpu ? 4u : 2u);
  EXPECT_TRUE(options.localRayLength);
}

} // namespace

// The scene's query order and launches (part of TestScene): every query once in bin order, ordered batches
// give the given order's answers, repeated launches the same answers, each measuring stage what it promises.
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

} // namespace

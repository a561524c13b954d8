// Every method, on every dispatch path, against the double-precision CPU reference on the procedural
// meshes: the same cell and scalar well inside cells, -1 / -inf outside, one of the two cells on faces.
#include "KernelTestSupport.h"
#include "Kernels/SceneTuning.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <sstream>

using namespace rqv;
using namespace rqv::testing;

namespace
{

struct MethodCase
{
  Method method;
  RayPath path;
  std::size_t mesh;
  unsigned bvhWidth = 2; // bvh: its tree as pairs (2) or as quantized nodes of four (4)
};

std::string caseName(const ::testing::TestParamInfo<MethodCase>& info)
{
  std::string name = std::string(methodName(info.param.method)) + (info.param.bvhWidth == 4 ? "4" : "") + "_" +
    (info.param.path == RayPath::None ? "compute" : rayPathName(info.param.path)) + "_" +
    meshCases()[info.param.mesh].name;
  for (char& c : name)
    if (!std::isalnum(static_cast<unsigned char>(c)))
      c = '_';
  return name;
}

std::vector<MethodCase> allCases()
{
  std::vector<MethodCase> cases;
  for (Method m : kAllMethods)
  {
    // The software BVH never touches a ray path: it runs once per tree layout, on the device as the
    // library picks it (RayPath::None here), so that it runs on a GPU without ray queries too.
    if (m == Method::Bvh)
    {
      for (std::size_t i = 0; i < meshCases().size(); ++i)
        for (unsigned width : { 2u, 4u })
          cases.push_back({ m, RayPath::None, i, width });
      continue;
    }
    for (RayPath path : rayPaths())
      for (std::size_t i = 0; i < meshCases().size(); ++i)
        cases.push_back({ m, path, i });
  }
  return cases;
}

class MethodsAgainstReference : public ::testing::TestWithParam<MethodCase>
{
};

TEST_P(MethodsAgainstReference, SameCellsAndScalars)
{
  const MethodCase& param = GetParam();
  std::string why;
  const std::shared_ptr<Device> device = param.path == RayPath::None ? rayTracingDevice() : deviceIfAvailable(param.path, &why);
  if (!device)
    GTEST_SKIP() << why;
  Mesh mesh = meshCases()[param.mesh].make();
  procedural::addPointField(mesh, procedural::smoothField);
  const Queries q = makeQueries(mesh, 3000, 1000, 11);
  ASSERT_GT(q.outside.size(), 0u);
  BuildOptions build = BuildOptions::forDevice(*device);
  build.bvhWidth = param.bvhWidth;
  Scene scene(device, mesh, build);
  // rep-faces and shared-faces represent a non-planar quad by two triangles: the paper's approximation,
  // exact outside the quad's bounding tetrahedron only. There they are not held to the reference.
  const bool approximate = param.method == Method::RepFaces || param.method == Method::SharedFaces;
  auto excluded = [&](const std::vector<double>& points) {
    return approximate ? inBoundingTetrahedra(mesh, points) : std::vector<bool>(points.size() / 3, false);
  };
  const std::vector<bool> skipInside = excluded(q.inside), skipOutside = excluded(q.outside),
                          skipFaces = excluded(q.onFaces);

  // Inside: the reference's cell and value.
  const std::size_t n = q.inside.size() / 3;
  std::vector<std::int64_t> cells(n);
  std::vector<float> values(n);
  scene.locate(param.method, q.inside.data(), n, cells.data());
  scene.sample(param.method, q.inside.data(), n, values.data());
  std::size_t wrongCell = 0, wrongValue = 0;
  std::ostringstream firstWrong;
  for (std::size_t i = 0; i < n; ++i)
  {
    if (skipInside[i])
      continue;
    if (cells[i] != q.insideCells[i] && wrongCell++ == 0)
      firstWrong << "point " << i << " (" << q.inside[3 * i] << ", " << q.inside[3 * i + 1] << ", "
                 << q.inside[3 * i + 2] << "): cell " << cells[i] << ", expected " << q.insideCells[i];
    const double expected = q.insideValues[i];
    if (!(std::abs(values[i] - expected) <= 1e-5 * std::max(1.0, std::abs(expected))))
      ++wrongValue;
  }
  EXPECT_EQ(wrongCell, 0u) << firstWrong.str();
  EXPECT_EQ(wrongValue, 0u);

  // Outside: -1 and -inf.
  const std::size_t m = q.outside.size() / 3;
  std::vector<std::int64_t> outCells(m);
  std::vector<float> outValues(m);
  scene.locate(param.method, q.outside.data(), m, outCells.data());
  scene.sample(param.method, q.outside.data(), m, outValues.data());
  for (std::size_t i = 0; i < m; ++i)
  {
    if (skipOutside[i])
      continue;
    EXPECT_EQ(outCells[i], -1) << "outside point " << i;
    EXPECT_EQ(outValues[i], -std::numeric_limits<float>::infinity());
  }

  // On interior faces: one of the two cells, never -1 (watertight).
  const std::size_t f = q.onFaces.size() / 3;
  std::vector<std::int64_t> faceResults(f);
  scene.locate(param.method, q.onFaces.data(), f, faceResults.data());
  for (std::size_t i = 0; i < f; ++i)
    EXPECT_TRUE(skipFaces[i] || faceResults[i] == q.faceCells[i][0] || faceResults[i] == q.faceCells[i][1])
      << "face point " << i << ": " << faceResults[i] << " not " << q.faceCells[i][0] << " or " << q.faceCells[i][1];

  // Parametric output: the same cells, and coordinates that map back to the point.
  std::vector<std::int64_t> pcells(n);
  std::vector<double> pcoords(3 * n);
  scene.locateParametric(param.method, q.inside.data(), n, pcells.data(), pcoords.data());
  EXPECT_EQ(pcells, cells);
  double worst = 0;
  for (std::size_t i = 0; i < n; ++i)
  {
    if (skipInside[i] || pcells[i] < 0)
      continue;
    double x[3];
    reference::evaluateLocation(mesh, std::size_t(pcells[i]), &pcoords[3 * i], x);
    const double size = reference::longestEdge(mesh, std::size_t(pcells[i]));
    for (int a = 0; a < 3; ++a)
      worst = std::max(worst, std::abs(x[a] - q.inside[3 * i + a]) / size);
  }
  EXPECT_LT(worst, 1e-5);
}

INSTANTIATE_TEST_SUITE_P(Kernels, MethodsAgainstReference, ::testing::ValuesIn(allCases()), caseName);

// Cell data: per-cell values, no interpolation.
TEST(Methods, CellScalarsAreTheCellsValue)
{
  Mesh mesh = procedural::mixedMesh(5);
  procedural::addCellField(mesh, procedural::smoothField);
  const Queries q = makeQueries(mesh, 2000, 10, 3);
  for (Method method : kAllMethods)
  {
    Scene scene(rayTracingDevice(), mesh);
    const std::size_t n = q.inside.size() / 3;
    std::vector<float> values(n);
    scene.sample(method, q.inside.data(), n, values.data());
    for (std::size_t i = 0; i < n; ++i)
      ASSERT_EQ(values[i], mesh.scalars[std::size_t(q.insideCells[i])]) << methodName(method) << " point " << i;
  }
}

// NaN scalars travel through as NaN (the transfer function treats them as transparent), NaN points
// are in no cell.
TEST(Methods, NaNScalarsAndPoints)
{
  Mesh mesh = procedural::tetGrid(3, 0.0, 1);
  mesh.association = ScalarAssociation::Cells;
  mesh.scalars.assign(mesh.cellCount(), std::numeric_limits<float>::quiet_NaN());
  Scene scene(rayTracingDevice(), mesh);
  const double points[6] = { 0.5, 0.5, 0.5, std::nan(""), 0.5, 0.5 };
  for (Method method : { Method::Bvh, Method::RtBvh })
  {
    float values[2];
    std::int64_t cells[2];
    scene.sample(method, points, 2, values);
    scene.locate(method, points, 2, cells);
    EXPECT_TRUE(std::isnan(values[0]));
    EXPECT_EQ(values[1], -std::numeric_limits<float>::infinity());
    EXPECT_GE(cells[0], 0);
    EXPECT_EQ(cells[1], -1);
  }
}

// Both dispatch paths give identical answers.
TEST(Methods, DispatchPathsAgree)
{
  Mesh mesh = procedural::mixedMesh(5);
  const std::vector<double> points = procedural::randomPointsInBox(meshBounds(mesh), 5000, 9, 0.05);
  const std::size_t n = points.size() / 3;
  std::string why;
  const std::shared_ptr<Device> query = deviceIfAvailable(RayPath::RayQuery, &why);
  const std::shared_ptr<Device> pipeline = deviceIfAvailable(RayPath::Pipeline, &why);
  if (!query || !pipeline)
    GTEST_SKIP() << why;
  Scene viaQuery(query, mesh);
  Scene viaPipeline(pipeline, mesh);
  std::vector<std::int64_t> a(n), b(n);
  viaQuery.locate(Method::RtBvh, points.data(), n, a.data());
  viaPipeline.locate(Method::RtBvh, points.data(), n, b.data());
  EXPECT_EQ(a, b);
}

} // namespace

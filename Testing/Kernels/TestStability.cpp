// The numerical-stability suite (STABILITY.md): every stiff and extreme case of StiffMeshes through all five
// methods, judged against the double-precision reference with the tolerances StiffMeshes.h states. Each case
// prints its row of the table (misclassified fraction / worst scalar error per method); with
// RQV_STABILITY_TABLE=<file> the rows are appended to that file as Markdown.
#include "KernelTestSupport.h"
#include "Kernels/SceneTuning.h"
#include "StiffMeshes.h"

#include "Kernels/MethodChoice.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <limits>
#include <sstream>

using namespace rqv;
using namespace rqv::testing;
using namespace rqv::stiff;

namespace
{

bool approximateNearNonPlanar(Method m)
{
  return m == Method::RepFaces || m == Method::SharedFaces;
}

// Where a method cannot be exact (STABILITY.md says why): its misclassified fraction stays below `bound`
// (`gpuBound` on a GPU's traversal, where given: it breaks ties on edges its own way), and auto must not
// pick it for that scene on any device. Everything else must be exact.
struct Limit
{
  const char* caseName;
  Method method;
  double bound;
  const char* why;
  double gpuBound = 0;
};
const std::vector<Limit>& limits()
{
  static const std::vector<Limit> list = {
    // A ray exactly along a mesh edge meets every face around that edge edge-on; the face it reports may
    // belong to a cell beyond the edge. Fixed directions are a measuring option; the default (random
    // directions) is exact on the same lattices (checked below).
    // lavapipe misclassifies 0.7 % of grazing_mixed_z this way, an H100's driver traversal 5.3 %.
    { "grazing_mixed_z", Method::SharedFaces, 0.05, "rays along mesh edges", 0.1 },
    { "grazing_mixed_z", Method::SharedBilinearFaces, 0.05, "rays along mesh edges", 0.1 },
    { "grazing_tets_diagonal", Method::SharedFaces, 0.05, "rays along mesh edges", 0.1 },
    { "grazing_tets_diagonal", Method::SharedBilinearFaces, 0.05, "rays along mesh edges", 0.1 },
    // Cells thinner than float resolves along a ray: two faces 1e-9 apart are one hit for the traversal.
    { "sliver_1e-9", Method::RepFaces, 0.05, "cell thinner than float along a ray" },
    { "sliver_1e-9", Method::SharedFaces, 0.1, "cell thinner than float along a ray" },
    { "sliver_1e-9", Method::SharedBilinearFaces, 0.1, "cell thinner than float along a ray" },
    { "pancakes_1e-9", Method::RepFaces, 0.005, "cell thinner than float along a ray" },
    { "flat_pyramids_1e-7", Method::RepFaces, 0.02, "cell thinner than float along a ray" },
    { "flat_pyramids_1e-7", Method::SharedFaces, 0.02, "cell thinner than float along a ray" },
    { "flat_pyramids_1e-7", Method::SharedBilinearFaces, 0.02, "cell thinner than float along a ray" },
    // rep-faces: coincident copies of a face from two overlapping cells on the same side, and the knife edge
    // of a pinch-out, where its final test refuses the cell every ray named.
    { "over_shared_face", Method::RepFaces, 0.02, "overlapping cells" },
    { "pinched_hexes", Method::RepFaces, 0.005, "knife edge of a pinch-out" },
  };
  return list;
}

const Limit* limitFor(const std::string& caseName, Method m)
{
  for (const Limit& l : limits())
    if (caseName == l.caseName && m == l.method)
      return &l;
  return nullptr;
}

QueryOptions optionsFor(Rays rays)
{
  QueryOptions o;
  using D = QueryOptions::Direction;
  o.direction = rays == Rays::AxisX ? D::AxisX : rays == Rays::AxisZ ? D::AxisZ : rays == Rays::Diagonal ? D::Diagonal : D::Random;
  o.secondRay = true;
  return o;
}

struct Outcome
{
  std::string error; // the method refused the mesh
  Score all;         // every query
  Score judged;      // without the queries near non-planar quads, for rep-faces and shared-faces
};

Outcome run(Scene& scene, const StiffCase& c, Method m)
{
  Outcome o;
  try
  {
    const std::size_t n = c.count();
    std::vector<std::int64_t> cells(n);
    std::vector<float> values(n);
    scene.locate(m, c.points.data(), n, cells.data());
    scene.sample(m, c.points.data(), n, values.data());
    o.all = score(c, cells, &values, false);
    o.judged = approximateNearNonPlanar(m) ? score(c, cells, &values, true) : o.all;
  }
  catch (const InvalidMesh& e)
  {
    o.error = e.what();
  }
  return o;
}

std::string cellText(const Outcome& o)
{
  if (!o.error.empty())
    return "InvalidMesh";
  char text[64];
  std::snprintf(text, sizeof text, "%.4f / %.1e", o.all.misclassified(), o.all.worstScalar);
  std::string s = text;
  if (o.judged.excluded && o.judged.wrong != o.all.wrong)
  {
    std::snprintf(text, sizeof text, " (%.4f)", o.judged.misclassified());
    s += text;
  }
  return s;
}

void record(const std::string& row)
{
  std::printf("%s\n", row.c_str());
  if (const char* path = std::getenv("RQV_STABILITY_TABLE"))
    if (std::FILE* f = std::fopen(path, "a"))
    {
      std::fprintf(f, "%s\n", row.c_str());
      std::fclose(f);
    }
}

class Stability : public ::testing::TestWithParam<std::string>
{
};

TEST_P(Stability, EveryMethod)
{
  const StiffCase c = makeStiffCase(GetParam());
  std::unique_ptr<Scene> scene;
  std::string sceneError;
  try
  {
    scene = std::make_unique<Scene>(rayTracingDevice(), c.mesh);
  }
  catch (const InvalidMesh& e)
  {
    sceneError = e.what();
  }
  if (!c.meshError.empty())
  {
    EXPECT_NE(sceneError.find(c.meshError), std::string::npos) << "expected an error naming '" << c.meshError
                                                               << "', got '" << sceneError << "'";
    record("| " + c.name + " | " + std::to_string(c.count()) +
      " | InvalidMesh | InvalidMesh | InvalidMesh | InvalidMesh | InvalidMesh | - |");
    return;
  }
  ASSERT_TRUE(scene) << sceneError;
  EXPECT_TRUE(c.meshError.empty());
  SceneTuning::setQueryOptions(*scene, optionsFor(c.rays));
  std::size_t inside = 0, band = 0, outside = 0;
  for (const ExpectedQuery& e : c.expected)
    (e.kind == Kind::Inside ? inside : e.kind == Kind::Band ? band : outside) += 1;
  ASSERT_GT(inside, 0u) << "every case has points in the mesh";
  std::string row = "| " + c.name + " | " + std::to_string(c.count()) + " |";
  for (Method m : kAllMethods)
  {
    const Outcome o = run(*scene, c, m);
    row += " " + cellText(o) + " |";
    const bool sharesFaces = m == Method::SharedFaces || m == Method::SharedBilinearFaces;
    if (sharesFaces && !c.faceSharingError.empty())
    {
      EXPECT_NE(o.error.find(c.faceSharingError), std::string::npos) << methodName(m) << ": " << o.error;
      continue;
    }
    EXPECT_TRUE(o.error.empty()) << methodName(m) << ": " << o.error;
    if (!o.error.empty())
      continue;
    // Where the cell is right, so must the value be, in a bounded case too: a bound excuses the location only.
    EXPECT_EQ(o.judged.scalarFailures, 0u) << methodName(m) << ": worst " << o.judged.worstScalar << "; first: "
                                           << o.judged.firstFailure;
    if (const Limit* limit = limitFor(c.name, m))
    {
      const bool gpu = !scene->device().info().isCpu;
      const double bound = gpu && limit->gpuBound > 0 ? limit->gpuBound : limit->bound;
      EXPECT_LE(o.judged.misclassified(), bound) << methodName(m) << " (" << limit->why << ")";
      // Auto avoids it. (Fixed ray directions are a measuring option.)
      if (c.rays == Rays::Default)
        EXPECT_NE(kAutoMethod, m) << "auto picks " << methodName(m) << " (" << limit->why << ")";
      continue;
    }
    EXPECT_EQ(o.judged.wrong, 0u) << methodName(m) << ": " << o.judged.wrongInside << " -1 inside, "
                                  << o.judged.wrongOutside << " found outside, " << o.judged.wrongCell
                                  << " wrong cells of " << o.judged.queries << "; first: " << o.judged.firstFailure;
  }
  // The grazing lattices with the default rays (random directions, every retry): exact for every method.
  if (c.rays != Rays::Default)
  {
    Scene plain(rayTracingDevice(), c.mesh);
    for (Method m : { Method::RepFaces, Method::SharedFaces, Method::SharedBilinearFaces })
    {
      const Outcome o = run(plain, c, m);
      EXPECT_EQ(o.judged.wrong, 0u) << methodName(m) << " with the default rays: " << o.judged.firstFailure;
    }
  }
  char counts[96];
  std::snprintf(counts, sizeof counts, " %zu / %zu / %zu |", inside, band, outside);
  record(row + counts);
}

INSTANTIATE_TEST_SUITE_P(Cases, Stability, ::testing::ValuesIn(stiffCaseNames()),
  [](const ::testing::TestParamInfo<std::string>& info) {
    std::string name = info.param;
    for (char& ch : name)
      if (!std::isalnum(static_cast<unsigned char>(ch)))
        ch = '_';
    return name;
  });

// Edge ratios of 1e4 in one mesh: without a local bound every face-method ray is as long as the largest
// cell. Measures queries/s with and without the ray-length grid (BuildOptions::localRayLength), alternating,
// best of three, and a uniform mesh of as many cells for scale (printed for STABILITY.md); asserts only that
// the bound changes no answer (speed belongs in benchmarks).
TEST(StabilityCost, EdgeRatioRayLength)
{
  const StiffCase graded = makeStiffCase("edge_ratio_1e4"), longCell = makeStiffCase("one_long_cell");
  const Mesh uniform = procedural::hexGrid(12, 12, 12);
  std::printf("queries/s (M), %s\n%-16s %-22s %12s %12s\n", rayTracingDevice()->info().name.c_str(), "mesh", "method",
    "grid bound", "group bound");
  // RQV_STABILITY_COST_SCALE=k multiplies the query counts (STABILITY.md's numbers: k = 4).
  const char* scaleText = std::getenv("RQV_STABILITY_COST_SCALE");
  const std::size_t scale = scaleText ? std::max(1, std::atoi(scaleText)) : 1;
  for (const Mesh* mesh : { &graded.mesh, &longCell.mesh, &uniform })
  {
    // 40k points in cells, 20k in the mesh's box (outside where the box is empty) or, for the long cell,
    // in the box of its 12^3 hexes (all inside).
    std::vector<double> points = procedural::pointsInCells(*mesh, 40000 * scale, 0.0, 51);
    const Bounds box = mesh == &longCell.mesh ? Bounds{ { 0, 0, 0 }, { 1, 1, 1 } } : meshBounds(*mesh);
    const std::vector<double> around = procedural::randomPointsInBox(box, 20000 * scale, 52, 0.0);
    points.insert(points.end(), around.begin(), around.end());
    if (mesh == &longCell.mesh)
    {
      // and 20k in the long cell's box: almost all outside.
      const std::vector<double> outside = procedural::randomPointsInBox(meshBounds(*mesh), 20000 * scale, 53, 0.0);
      points.insert(points.end(), outside.begin(), outside.end());
    }
    const std::size_t n = points.size() / 3;
    BuildOptions local, group;
    group.localRayLength = false;
    Scene withGrid(rayTracingDevice(), *mesh, local), withoutGrid(rayTracingDevice(), *mesh, group);
    for (Method m : { Method::RepFaces, Method::SharedFaces, Method::SharedBilinearFaces })
    {
      std::vector<std::int64_t> a(n), b(n);
      double best[2] = { 1e30, 1e30 };
      for (int repeat = 0; repeat < 3; ++repeat)
      {
        withGrid.locate(m, points.data(), n, a.data());
        best[0] = std::min(best[0], withGrid.lastKernelSeconds());
        withoutGrid.locate(m, points.data(), n, b.data());
        best[1] = std::min(best[1], withoutGrid.lastKernelSeconds());
      }
      std::size_t differ = 0;
      for (std::size_t i = 0; i < n; ++i)
        differ += a[i] != b[i];
      std::printf("%-16s %-22s %12.3f %12.3f\n",
        mesh == &uniform ? "uniform 12^3" : mesh == &graded.mesh ? "graded 1e-4..1" : "one long cell", methodName(m),
        n / best[0] * 1e-6, n / best[1] * 1e-6);
      // The rays start a float resolution behind p, which depends a little on the ray's reach: on a face, the
      // two may name its two cells.
      EXPECT_LE(differ, n / 1000) << methodName(m) << ": the bound changed " << differ << " answers";
      // The rates are printed for STABILITY.md, never asserted: a timed test fails on a loaded machine.
    }
  }
}

// whyInexact names what keeps the face methods from being exact, and nothing where they are: exact on stitched hanging nodes, a crack, a pinch-out and slivers
// of 1e-6; not where a face bounds three cells, where an interface overlaps without tiling, where a cell
// is thinner than float resolves along a ray, nor (shared-faces only) at non-planar quads.
TEST(StabilityAuto, WhyFaceMethodsAreInexact)
{
  auto why = [](const Mesh& mesh, Method m) {
    Scene scene(rayTracingDevice(), mesh);
    return whyInexact(scene, m);
  };
  for (const char* exact : { "mixed_features", "hanging_nodes", "cracked_1e-7", "pinched_hexes", "sliver_1e-6" })
  {
    EXPECT_EQ(why(makeStiffCase(exact).mesh, Method::SharedBilinearFaces), "") << exact;
    EXPECT_EQ(why(makeStiffCase(exact).mesh, Method::RtBvh), "") << exact;
  }
  EXPECT_NE(why(makeStiffCase("over_shared_face").mesh, Method::SharedFaces).find("at most two cells"), std::string::npos);
  EXPECT_NE(why(makeStiffCase("sliver_1e-9").mesh, Method::SharedBilinearFaces).find("thinner"), std::string::npos);
  EXPECT_NE(why(makeStiffCase("flat_pyramids_1e-7").mesh, Method::SharedFaces).find("thinner"), std::string::npos);
  EXPECT_NE(why(makeStiffCase("partial_interface").mesh, Method::SharedBilinearFaces).find("interface"), std::string::npos);
  const Mesh twisted = procedural::hexGrid(3, 3, 3, 0.9, 0.1);
  EXPECT_NE(why(twisted, Method::SharedFaces).find("non-planar"), std::string::npos);
  EXPECT_EQ(why(twisted, Method::SharedBilinearFaces), "");
  EXPECT_EQ(why(twisted, Method::Bvh), "");
}

// The judge itself: the reference agrees with how the points were made, and the tolerances bite.
TEST(StabilityJudge, TolerancesSeparateInsideBandAndOutside)
{
  StiffCase c;
  c.name = "unit";
  c.mesh = procedural::singleCell(CellType::Hexahedron);
  // The hex's face r = 0 is near x = 0; from its centre: on it, 1e-6 out (band), 1e-2 out (outside).
  reference::CellLocation where;
  const double pc[3] = { 0.0, 0.5, 0.5 };
  double x[3];
  reference::evaluateLocation(c.mesh, 0, pc, x);
  c.points = { x[0], x[1], x[2], x[0] - 1e-6, x[1], x[2], x[0] - 1e-2, x[1], x[2], 0.5, 0.5, 0.5 };
  classify(c);
  EXPECT_EQ(c.expected[0].kind, Kind::Inside);
  EXPECT_EQ(c.expected[1].kind, Kind::Band);
  EXPECT_EQ(c.expected[2].kind, Kind::Outside);
  EXPECT_EQ(c.expected[3].kind, Kind::Inside);
  const Score good = score(c, { 0, -1, -1, 0 }, nullptr, false);
  EXPECT_EQ(good.wrong, 0u);
  const Score bad = score(c, { -1, 0, 0, -1 }, nullptr, false);
  EXPECT_EQ(bad.wrongInside, 2u);
  EXPECT_EQ(bad.wrongOutside, 1u);
}

} // namespace

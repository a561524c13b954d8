// Rays that graze edges and vertices: points on a grid-aligned lattice (on vertices, edges, faces and
// inside cells of axis-aligned meshes), traced along axis-aligned, diagonal and random directions, with
// and without the second ray. A false answer is -1 for a point in the mesh, or a cell that does not hold
// the point. The defaults (random direction, second ray) must give none; the table of all variants is
// printed (recorded in STABILITY.md).
#include "KernelTestSupport.h"
#include "Kernels/SceneTuning.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>

using namespace rqv;
using namespace rqv::testing;

namespace
{

std::vector<double> lattice(int n, int steps)
{
  std::vector<double> points;
  for (int i = 0; i <= n * steps; ++i)
    for (int j = 0; j <= n * steps; ++j)
      for (int k = 0; k <= n * steps; ++k)
        points.insert(points.end(), { double(i) / (n * steps), double(j) / (n * steps), double(k) / (n * steps) });
  return points;
}

double falseRate(Scene& scene, Method method, const Mesh& mesh, const std::vector<double>& points,
  const reference::ReferenceLocator& reference)
{
  const std::size_t n = points.size() / 3;
  std::vector<std::int64_t> cells(n);
  scene.locate(method, points.data(), n, cells.data());
  std::size_t wrong = 0;
  for (std::size_t i = 0; i < n; ++i)
  {
    const double* p = &points[3 * i];
    if (cells[i] < 0)
    {
      const bool bad = reference.locate(p).cell >= 0;
      if (bad && std::getenv("RQV_DEBUG_GRAZING"))
        std::printf("  miss at %g %g %g\n", p[0], p[1], p[2]);
      wrong += bad;
      continue;
    }
    reference::CellLocation where;
    reference::evaluatePosition(mesh, std::size_t(cells[i]), p, where);
    if (!(where.margin >= -1e-5) && std::getenv("RQV_DEBUG_GRAZING"))
      std::printf("  wrong cell %lld (margin %g) at %g %g %g\n", (long long)cells[i], where.margin, p[0], p[1], p[2]);
    wrong += !(where.margin >= -1e-5);
  }
  return double(wrong) / double(n);
}

TEST(Grazing, LatticePointsOnAxisAlignedMeshes)
{
  struct Case
  {
    const char* name;
    Mesh mesh;
  };
  const std::vector<Case> cases = { { "hexes", procedural::hexGrid(6, 6, 6) }, { "tets", procedural::tetGrid(6) },
    { "mixed", procedural::mixedMesh(6) } };
  struct Variant
  {
    const char* name;
    QueryOptions options;
  };
  using D = QueryOptions::Direction;
  const std::vector<Variant> variants = { { "random + second ray", { D::Random, true } },
    { "random", { D::Random, false } }, { "+x + second ray", { D::AxisX, true } }, { "+x", { D::AxisX, false } },
    { "(1,1,1) + second ray", { D::Diagonal, true } }, { "(1,1,1)", { D::Diagonal, false } } };
  const std::vector<double> points = lattice(6, 2); // every vertex, edge midpoint, face and cell centre
  std::printf("false-answer rate, %zu lattice points\n%-8s %-22s", points.size() / 3, "mesh", "rays");
  for (Method m : { Method::RepFaces, Method::SharedFaces, Method::SharedBilinearFaces })
    std::printf(" %22s", methodName(m));
  std::printf("\n");
  for (const Case& c : cases)
  {
    const reference::ReferenceLocator reference(c.mesh);
    // The BVH methods cast no rays: lattice points are the watertight tet test's and Newton's business.
    for (Method m : { Method::Bvh, Method::RtBvh })
    {
      Scene scene(rayTracingDevice(), c.mesh);
      EXPECT_EQ(falseRate(scene, m, c.mesh, points, reference), 0.0) << c.name << " " << methodName(m);
    }
    for (const Variant& v : variants)
    {
      std::printf("%-8s %-22s", c.name, v.name);
      for (Method m : { Method::RepFaces, Method::SharedFaces, Method::SharedBilinearFaces })
      {
        Scene scene(rayTracingDevice(), c.mesh);
        SceneTuning::setQueryOptions(scene, v.options);
        const double rate = falseRate(scene, m, c.mesh, points, reference);
        std::printf(" %22.5f", rate);
        if (v.options.direction == D::Random && v.options.secondRay)
          EXPECT_EQ(rate, 0.0) << c.name << " " << methodName(m);
      }
      std::printf("\n");
    }
  }
}

// Rays that leave the cell holding the point exactly through one of its edges: every face around that
// edge is met at the same t, and the traversal may report any of them, whose sides name the cells around
// it. For each tet of a jittered grid and each of its edges, a point a little behind the edge's midpoint
// along +x (or along (1, 1, 1)) where that is inside the tet; traced along that fixed direction (through the
// edge within float rounding), each must still be found in its own tet by the face methods.
TEST(Grazing, RaysThroughAnEdgeOfTheCellHoldingThePoint)
{
  const Mesh mesh = procedural::tetGrid(6, 0.2, 3);
  using D = QueryOptions::Direction;
  static const int edges[6][2] = { { 0, 1 }, { 1, 2 }, { 2, 0 }, { 0, 3 }, { 1, 3 }, { 2, 3 } };
  for (const D direction : { D::AxisX, D::Diagonal })
  {
    const double back = 0.01, along = direction == D::AxisX ? 0.0 : back; // a fifteenth of the spacing
    const double step[3] = { back, along, along };
    std::vector<double> points;
    std::vector<std::int64_t> holders;
    for (std::size_t cell = 0; cell < mesh.cellCount(); ++cell)
      for (const auto& edge : edges)
      {
        const double* a = &mesh.points[3 * mesh.cellPoints(cell)[edge[0]]];
        const double* b = &mesh.points[3 * mesh.cellPoints(cell)[edge[1]]];
        const double p[3] = { 0.5 * (a[0] + b[0]) - step[0], 0.5 * (a[1] + b[1]) - step[1], 0.5 * (a[2] + b[2]) - step[2] };
        reference::CellLocation where;
        if (reference::evaluatePosition(mesh, cell, p, where) && where.margin > 1e-3)
        {
          points.insert(points.end(), p, p + 3);
          holders.push_back(std::int64_t(cell));
        }
      }
    ASSERT_GT(holders.size(), 100u);
    // Both dispatch paths: each hands the hit's barycentrics over its own way (a ray query's, a hit
    // shader's attributes).
    for (const RayPath path : rayPaths())
    {
      const std::shared_ptr<Device> device = deviceIfAvailable(path);
      if (!device)
        continue; // a GPU driver without ray queries (lavapipe must have both)
      for (Method method : { Method::SharedFaces, Method::SharedBilinearFaces, Method::RepFaces })
      {
        Scene scene(device, mesh);
        QueryOptions options;
        options.direction = direction;
        SceneTuning::setQueryOptions(scene, options);
        std::vector<std::int64_t> cells(holders.size());
        scene.locate(method, points.data(), holders.size(), cells.data());
        std::size_t wrong = 0;
        for (std::size_t i = 0; i < holders.size(); ++i)
          wrong += cells[i] != holders[i];
        EXPECT_EQ(wrong, 0u) << methodName(method) << " (" << rayPathName(path) << "), " << holders.size()
                             << " points, direction " << (direction == D::AxisX ? "+x" : "(1, 1, 1)");
      }
    }
  }
}

} // namespace

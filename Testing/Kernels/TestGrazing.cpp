// Rays that graze edges and vertices: points on a grid-aligned lattice (on vertices, edges, faces and
// inside cells of axis-aligned meshes), traced along axis-aligned, diagonal and random directions, with
// and without the second ray. A false answer is -1 for a point in the mesh, or a cell that does not hold
// the point. The defaults (random direction, second ray) must give none; the table of all variants is
// printed (recorded in STABILITY.md).
#include "KernelTestSupport.h"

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
        scene.setQueryOptions(v.options);
        const double rate = falseRate(scene, m, c.mesh, points, reference);
        std::printf(" %22.5f", rate);
        if (v.options.direction == D::Random && v.options.secondRay)
          EXPECT_EQ(rate, 0.0) << c.name << " " << methodName(m);
      }
      std::printf("\n");
    }
  }
}

} // namespace

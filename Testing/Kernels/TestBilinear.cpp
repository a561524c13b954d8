// The paper's Fig. 11 case: two hexahedra sharing one strongly non-planar face, queried densely around
// the patch. shared-faces may err inside the bounding tetrahedron (and does); shared-bilinear-faces must
// not err anywhere; outside that tetrahedron both are exact.
#include "KernelTestSupport.h"

#include <gtest/gtest.h>

using namespace rqv;
using namespace rqv::testing;

namespace
{

// Hex A on x in [0, 1], hex B on [1, 2]; the shared face at x = 1 twisted by +-twist at its corners.
Mesh twoHexesSharingAPatch(double twist)
{
  Mesh m;
  const double xs[3] = { 0.0, 1.0, 2.0 };
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 2; ++k)
      for (int j = 0; j < 2; ++j)
      {
        const double shift = i == 1 ? ((j + k) % 2 == 0 ? twist : -twist) : 0.0;
        m.addPoint(xs[i] + shift, j, k);
      }
  auto id = [](int i, int j, int k) { return std::int64_t(i * 4 + k * 2 + j); };
  for (int i = 0; i < 2; ++i)
    m.addCell({ id(i, 0, 0), id(i + 1, 0, 0), id(i + 1, 1, 0), id(i, 1, 0), id(i, 0, 1), id(i + 1, 0, 1),
      id(i + 1, 1, 1), id(i, 1, 1) });
  return m;
}

struct Tally
{
  std::size_t total = 0, wrong = 0, wrongOutsideHull = 0;
};

Tally tally(Method method, RayPath path, const Mesh& mesh, const std::vector<double>& points,
  const std::vector<std::int64_t>& expected, const std::vector<bool>& inHull)
{
  Scene scene(deviceFor(path), mesh);
  std::vector<std::int64_t> cells(expected.size());
  scene.locate(method, points.data(), cells.size(), cells.data());
  Tally t;
  for (std::size_t i = 0; i < cells.size(); ++i)
  {
    ++t.total;
    if (cells[i] != expected[i])
    {
      ++t.wrong;
      t.wrongOutsideHull += !inHull[i];
    }
  }
  return t;
}

TEST(BilinearPatch, TwoHexesSharingAStronglyNonPlanarFace)
{
  const Mesh mesh = twoHexesSharingAPatch(0.3);
  ASSERT_EQ(nonPlanarQuadCount(mesh), 1u) << "the shifts lie in the side faces' planes: only the shared face is warped";
  const reference::ReferenceLocator reference(mesh);
  // A dense lattice around the patch, inside and just outside the two cells; points within 1e-4 of a
  // face (parametrically) are left out, as any side is right there.
  std::vector<double> points;
  std::vector<std::int64_t> expected;
  const int n = 48;
  for (int a = 0; a < n; ++a)
    for (int b = 0; b < n; ++b)
      for (int c = 0; c < n; ++c)
      {
        const double p[3] = { 0.55 + 0.9 * (a + 0.5) / n, -0.1 + 1.2 * (b + 0.37) / n, -0.1 + 1.2 * (c + 0.61) / n };
        const reference::CellLocation where = reference.locate(p);
        if (where.cell >= 0 && where.margin < 1e-4)
          continue;
        if (where.cell < 0)
        {
          bool near = false;
          for (std::size_t cell = 0; cell < mesh.cellCount() && !near; ++cell)
          {
            reference::CellLocation other;
            reference::evaluatePosition(mesh, cell, p, other);
            near = other.margin > -1e-4;
          }
          if (near)
            continue;
        }
        points.insert(points.end(), p, p + 3);
        expected.push_back(where.cell);
      }
  const std::vector<bool> inHull = inBoundingTetrahedra(mesh, points, 0.0);
  for (RayPath path : rayPaths())
  {
    if (!deviceIfAvailable(path))
      continue;
    const Tally shared = tally(Method::SharedFaces, path, mesh, points, expected, inHull);
    const Tally bilinear = tally(Method::SharedBilinearFaces, path, mesh, points, expected, inHull);
    EXPECT_GT(shared.wrong, 0u) << "two triangles cannot represent this patch: shared-faces must show it";
    EXPECT_EQ(shared.wrongOutsideHull, 0u) << "shared-faces errs only inside the bounding tetrahedra";
    EXPECT_EQ(bilinear.wrong, 0u) << rayPathName(path) << ": " << bilinear.wrong << " of " << bilinear.total;
    const Tally rep = tally(Method::RepFaces, path, mesh, points, expected, inHull);
    EXPECT_EQ(rep.wrongOutsideHull, 0u);
    for (Method exact : { Method::Bvh, Method::RtBvh })
      EXPECT_EQ(tally(exact, path, mesh, points, expected, inHull).wrong, 0u) << methodName(exact);
  }
}

// Planar meshes build no bounding tetrahedra and carry no patch test.
TEST(BilinearPatch, PlanarMeshesLeaveThePatchTestOut)
{
  Scene scene(rayTracingDevice(), procedural::tetGrid(3));
  const Specialisation s = scene.specialisation(Method::SharedBilinearFaces, Output::CellId);
  EXPECT_FALSE(s.bilinear);
  EXPECT_FALSE(s.finalTest);
  EXPECT_EQ(scene.memory(Method::SharedBilinearFaces, Output::CellId).buffers.count("bilinear quads"), 0u);
  EXPECT_EQ(scene.memory(Method::SharedBilinearFaces, Output::CellId).buffers.count("points"), 0u)
    << "ids from a planar mesh read no point positions";
  Scene twisted(rayTracingDevice(), procedural::hexGrid(3, 3, 3, 0.5));
  EXPECT_TRUE(twisted.specialisation(Method::SharedBilinearFaces, Output::CellId).bilinear);
  EXPECT_GT(twisted.memory(Method::SharedBilinearFaces, Output::CellId).buffers.at("bilinear quads"), 0u);
}

} // namespace

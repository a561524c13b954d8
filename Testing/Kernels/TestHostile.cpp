// Hostile meshes at the kernel library's level (STABILITY.md, "Hostile input"; the VTK-level cases are
// Testing/Python/test_hostile.py): coincident points, coordinates beyond float, a far-field mesh of cells
// from 1e-6 to 9e5 across, flat cells, scalars of the wrong length. Nothing crashes; the exact locators
// (reference, host) answer right; what float cannot hold is refused with an error naming where.
#include "Kernels/Mesh.h"
#include "Kernels/Scene.h"
#include "Kernels/host/HostLocator.h"
#include "Kernels/reference/CpuReference.h"
#include "KernelTestSupport.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

namespace
{

using namespace rqv;

// A structured block of hexes (or six Kuhn tets each) with node coordinates `nodes` on every axis.
Mesh blockMesh(const std::vector<double>& nodes, bool tets)
{
  Mesh mesh;
  const std::size_t n = nodes.size();
  for (std::size_t k = 0; k < n; ++k)
    for (std::size_t j = 0; j < n; ++j)
      for (std::size_t i = 0; i < n; ++i)
        mesh.addPoint(nodes[i], nodes[j], nodes[k]);
  auto id = [n](std::size_t i, std::size_t j, std::size_t k) { return std::int64_t((k * n + j) * n + i); };
  for (std::size_t k = 0; k + 1 < n; ++k)
    for (std::size_t j = 0; j + 1 < n; ++j)
      for (std::size_t i = 0; i + 1 < n; ++i)
      {
        const std::int64_t v[8] = { id(i, j, k), id(i + 1, j, k), id(i + 1, j + 1, k), id(i, j + 1, k),
          id(i, j, k + 1), id(i + 1, j, k + 1), id(i + 1, j + 1, k + 1), id(i, j + 1, k + 1) };
        if (!tets)
        {
          mesh.addCell(v, 8);
          continue;
        }
        // Kuhn's six tets around the diagonal 0-6, each positively oriented.
        const int kuhn[6][4] = { { 0, 1, 2, 6 }, { 0, 2, 3, 6 }, { 0, 3, 7, 6 }, { 0, 7, 4, 6 }, { 0, 4, 5, 6 },
          { 0, 5, 1, 6 } };
        for (const auto& t : kuhn)
          mesh.addCell({ v[t[0]], v[t[1]], v[t[2]], v[t[3]] });
      }
  return mesh;
}

// Nodes 0, +-1e-6, +-1e-5, ..., +-1e6: a far-field mesh, its smallest cells at its centre.
std::vector<double> gradedNodes()
{
  std::vector<double> nodes{ 0.0 };
  for (int e = -6; e <= 6; ++e)
  {
    nodes.push_back(std::pow(10.0, e));
    nodes.push_back(-std::pow(10.0, e));
  }
  std::sort(nodes.begin(), nodes.end());
  return nodes;
}

// A point deep inside each of `count` random cells (parametric centre nudged at random within the cell).
std::vector<double> pointsInCells(const Mesh& mesh, std::size_t count, std::vector<std::int64_t>& cells)
{
  std::mt19937 rng(11);
  std::uniform_int_distribution<std::size_t> pick(0, mesh.cellCount() - 1);
  std::uniform_real_distribution<double> u(0.2, 0.8);
  std::vector<double> xyz;
  for (std::size_t q = 0; q < count; ++q)
  {
    const std::size_t c = pick(rng);
    double pc[3] = { u(rng), u(rng), u(rng) };
    if (mesh.cellType(c) == CellType::Tetra)
      for (double& p : pc)
        p /= 3.0; // r + s + t < 1
    double x[3];
    reference::evaluateLocation(mesh, c, pc, x);
    xyz.insert(xyz.end(), x, x + 3);
    cells.push_back(std::int64_t(c));
  }
  return xyz;
}

TEST(Hostile, AFarFieldMeshIsAnsweredExactlyByTheExactLocators)
{
  for (bool tets : { false, true })
  {
    SCOPED_TRACE(tets ? "tets" : "hexes");
    const Mesh mesh = blockMesh(gradedNodes(), tets);
    std::vector<std::int64_t> made;
    const std::vector<double> xyz = pointsInCells(mesh, 2000, made);
    // No cell of the graded mesh is taken for a flat one: its slabs (aspect up to 1e12) are sound.
    std::size_t degenerate = 0;
    for (std::size_t c = 0; c < mesh.cellCount(); ++c)
      degenerate += reference::isDegenerate(mesh, c) ? 1 : 0;
    EXPECT_EQ(degenerate, 0u);
    const reference::ReferenceLocator ref(mesh);
    HostLocator host(mesh);
    std::vector<std::int64_t> found(made.size());
    host.locate(xyz.data(), made.size(), found.data(), nullptr);
    std::size_t refWrong = 0, hostWrong = 0;
    for (std::size_t q = 0; q < made.size(); ++q)
    {
      refWrong += ref.locate(&xyz[3 * q]).cell == made[q] ? 0 : 1;
      hostWrong += found[q] == made[q] ? 0 : 1;
    }
    EXPECT_EQ(refWrong, 0u);
    EXPECT_EQ(hostWrong, 0u);
    // Float holds every cell where it lies (the small ones sit at the centre): the kernels take it.
    EXPECT_NO_THROW(Scene(rqv::testing::rayTracingDevice(), mesh));
  }
}

TEST(Hostile, SmallCellsFarFromTheCentreAreRefusedInFloatWithWhere)
{
  // Unit cells 1e8 from a huge cell's far corner: float rounds there to 8, more than a unit cell.
  std::vector<double> nodes{ 1e8, 1e8 + 1, 1e8 + 2 };
  Mesh mesh = blockMesh(nodes, false);
  const std::int64_t a = std::int64_t(mesh.addPoint(0, 0, 0)), b = std::int64_t(mesh.addPoint(1e8, 0, 0)),
                     c = std::int64_t(mesh.addPoint(0, 1e8, 0)), d = std::int64_t(mesh.addPoint(0, 0, 1e8));
  mesh.addCell({ a, b, c, d });
  try
  {
    Scene scene(rqv::testing::rayTracingDevice(), mesh);
    FAIL() << "the scene took cells it cannot tell apart";
  }
  catch (const InvalidMesh& e)
  {
    const std::string what = e.what();
    EXPECT_NE(what.find("cannot hold the mesh"), std::string::npos) << what;
    EXPECT_NE(what.find("more than a quarter of its size"), std::string::npos) << what;
  }
  // The host's double holds it, and answers the unit cells.
  HostLocator host(mesh);
  const double p[3] = { 1e8 + 0.5, 1e8 + 1.5, 1e8 + 0.5 };
  std::int64_t cell = -2;
  host.locate(p, 1, &cell, nullptr);
  EXPECT_EQ(cell, 2);
}

TEST(Hostile, CoordinatesBeyondFloatAreRefusedNamingThePoint)
{
  for (double x : { 1e30, 1e300 })
  {
    SCOPED_TRACE(x);
    Mesh mesh = blockMesh({ 0.0, 1.0, 2.0 }, true);
    mesh.points[0] = x;
    try
    {
      Scene scene(rqv::testing::rayTracingDevice(), mesh);
      FAIL() << "the scene took a coordinate of " << x;
    }
    catch (const InvalidMesh& e)
    {
      EXPECT_NE(std::string(e.what()).find("cannot hold the mesh"), std::string::npos) << e.what();
    }
  }
}

TEST(Hostile, CoincidentAndFlatCellsHoldNoPointAndCrashNothing)
{
  Mesh mesh = blockMesh({ 0.0, 1.0, 2.0, 3.0 }, true);
  const std::size_t good = mesh.cellCount();
  const std::int64_t p = std::int64_t(mesh.addPoint(1.5, 1.5, 1.5));
  mesh.addCell({ p, p, p, p }); // four coincident points
  const std::int64_t q[4] = { std::int64_t(mesh.addPoint(0.5, 0.5, 0.5)), std::int64_t(mesh.addPoint(2.5, 0.5, 0.5)),
    std::int64_t(mesh.addPoint(0.5, 2.5, 0.5)), std::int64_t(mesh.addPoint(2.5, 2.5, 0.5)) };
  mesh.addCell(q, 4); // coplanar
  EXPECT_TRUE(reference::isDegenerate(mesh, good));
  EXPECT_TRUE(reference::isDegenerate(mesh, good + 1));
  const reference::ReferenceLocator ref(mesh);
  HostLocator host(mesh);
  std::vector<std::int64_t> made;
  Mesh goodOnly = blockMesh({ 0.0, 1.0, 2.0, 3.0 }, true);
  const std::vector<double> xyz = pointsInCells(goodOnly, 500, made);
  std::vector<std::int64_t> found(made.size());
  host.locate(xyz.data(), made.size(), found.data(), nullptr);
  for (std::size_t i = 0; i < made.size(); ++i)
  {
    EXPECT_LT(found[i], std::int64_t(good));
    EXPECT_LT(ref.locate(&xyz[3 * i]).cell, std::int64_t(good));
  }
  // A mesh whose points all coincide: no crash, no cell found.
  Mesh point;
  for (int k = 0; k < 4; ++k)
    point.addPoint(1, 1, 1);
  point.addCell({ 0, 1, 2, 3 });
  const reference::ReferenceLocator pointRef(point);
  const double at[3] = { 1, 1, 1 };
  EXPECT_EQ(pointRef.locate(at).cell, -1);
}

TEST(Hostile, DuplicateCellsNameTheFaceForTheFaceMethodsAndLocateForBvh)
{
  Mesh mesh = blockMesh({ 0.0, 1.0, 2.0 }, true);
  const std::size_t n = mesh.cellCount();
  for (std::size_t c = 0; c < n; ++c)
    mesh.addCell(mesh.cellPoints(c), 4);
  Scene scene(rqv::testing::rayTracingDevice(), mesh);
  std::vector<std::int64_t> made;
  const std::vector<double> xyz = pointsInCells(blockMesh({ 0.0, 1.0, 2.0 }, true), 200, made);
  std::vector<std::int64_t> found(made.size());
  scene.locate(Method::Bvh, xyz.data(), made.size(), found.data());
  for (std::size_t i = 0; i < made.size(); ++i)
    EXPECT_EQ(found[i] % std::int64_t(n), made[i]); // the cell or its copy
  try
  {
    scene.locate(Method::SharedFaces, xyz.data(), made.size(), found.data());
    FAIL() << "shared-faces took faces of four cells";
  }
  catch (const OverSharedFace& e)
  {
    EXPECT_NE(std::string(e.what()).find("at most two cells"), std::string::npos) << e.what();
  }
}

TEST(Hostile, ScalarsOfTheWrongLengthAreAnError)
{
  Mesh mesh = blockMesh({ 0.0, 1.0, 2.0 }, true);
  mesh.scalars.assign(1, 1.0f);
  mesh.association = ScalarAssociation::Cells;
  EXPECT_THROW(mesh.validate(), InvalidMesh);
  mesh.association = ScalarAssociation::Points;
  EXPECT_THROW(mesh.validate(), InvalidMesh);
  mesh.scalars.clear();
  mesh.association = ScalarAssociation::None;
  Scene scene(rqv::testing::rayTracingDevice(), mesh);
  EXPECT_THROW(scene.setScalars(std::vector<float>(mesh.cellCount() - 1, 1.0f), ScalarAssociation::Cells), InvalidMesh);
  EXPECT_THROW(scene.setScalars(std::vector<float>(mesh.pointCount(), 1.0f), ScalarAssociation::Points, 5),
    std::invalid_argument);
  EXPECT_NO_THROW(scene.setScalars(std::vector<float>(2 * mesh.pointCount(), 1.0f), ScalarAssociation::Points, 2));
}

} // namespace

// The procedural volumes feed every other test, the demo and the benchmarks: check they are what
// their comments promise (conforming, positive, deterministic, and located back exactly).
#include "Data/Procedural/ProceduralMeshes.h"
#include "Kernels/reference/CpuReference.h"

#include <gtest/gtest.h>

#include <map>
#include <string>
#include <vector>

namespace
{

using namespace rqv;
using namespace rqv::procedural;
using rqv::reference::cellVolume;
using rqv::reference::CellLocation;
using rqv::reference::minCornerJacobian;
using rqv::reference::ReferenceLocator;

struct NamedMesh
{
  std::string name;
  Mesh mesh;
};

// Every generator, in a few flavours.
std::vector<NamedMesh> allGenerators()
{
  std::vector<NamedMesh> meshes;
  meshes.push_back({ "singleCell(tet)", singleCell(CellType::Tetra) });
  meshes.push_back({ "singleCell(pyramid)", singleCell(CellType::Pyramid) });
  meshes.push_back({ "singleCell(wedge)", singleCell(CellType::Wedge) });
  meshes.push_back({ "singleCell(hex)", singleCell(CellType::Hexahedron) });
  meshes.push_back({ "tetGrid(4)", tetGrid(4) });
  meshes.push_back({ "tetGrid(5, 0.25)", tetGrid(5, 0.25, 7) });
  meshes.push_back({ "hexGrid(3,4,5)", hexGrid(3, 4, 5) });
  meshes.push_back({ "hexGrid(4,4,4, twist 1, jitter 0.25)", hexGrid(4, 4, 4, 1.0, 0.25, 3) });
  meshes.push_back({ "mixedMesh(4)", mixedMesh(4) });
  meshes.push_back({ "mixedMesh(7)", mixedMesh(7) });
  meshes.push_back({ "wedgeLayers(4, 3)", wedgeLayers(4, 3) });
  meshes.push_back({ "wedgeLayers(5, 4, 1)", wedgeLayers(5, 4, 1.0, 9) });
  return meshes;
}

std::size_t faceIncidences(const Mesh& mesh)
{
  std::size_t count = 0;
  for (std::size_t c = 0; c < mesh.cellCount(); ++c)
    count += reference::faceTable(mesh.cellType(c)).faceCount;
  return count;
}

std::map<CellType, std::size_t> typeCounts(const Mesh& mesh)
{
  std::map<CellType, std::size_t> counts;
  for (std::size_t c = 0; c < mesh.cellCount(); ++c)
    ++counts[mesh.cellType(c)];
  return counts;
}

// ---- Validity ----

TEST(Procedural, EveryGeneratorIsValidConformingAndPositive)
{
  for (const NamedMesh& m : allGenerators())
  {
    SCOPED_TRACE(m.name);
    ASSERT_NO_THROW(m.mesh.validate());
    const FaceStats stats = faceStats(m.mesh, 1e-9);
    EXPECT_EQ(stats.overShared, 0u);
    EXPECT_EQ(stats.sameWinding, 0u) << "neighbours disagree on orientation";
    EXPECT_EQ(stats.boundary + 2 * stats.interior, faceIncidences(m.mesh));
    for (std::size_t c = 0; c < m.mesh.cellCount(); ++c)
    {
      ASSERT_GT(cellVolume(m.mesh, c), 0) << "cell " << c;
      ASSERT_GT(minCornerJacobian(m.mesh, c), 0) << "cell " << c;
    }
  }
}

TEST(Procedural, FaceCountsOfSmallMeshes)
{
  for (int n : { 1, 2, 3 })
  {
    const FaceStats tets = faceStats(tetGrid(n), 1e-12);
    EXPECT_EQ(tets.boundary, 12u * n * n);
    EXPECT_EQ(tets.interior, 12u * n * n * n - 6u * n * n);
    EXPECT_NEAR(tets.boundaryArea, 6.0, 1e-12);
  }
  {
    const int nx = 2, ny = 3, nz = 4;
    const FaceStats hexes = faceStats(hexGrid(nx, ny, nz), 1e-12);
    const std::size_t sides = nx * ny + ny * nz + nx * nz;
    EXPECT_EQ(hexes.boundary, 2 * sides);
    EXPECT_EQ(hexes.interior, 3u * nx * ny * nz - sides);
    EXPECT_NEAR(hexes.boundaryArea, 6.0, 1e-12);
  }
  for (int n : { 1, 3 })
    for (int layers : { 1, 2, 5 })
    {
      const FaceStats wedges = faceStats(wedgeLayers(n, layers), 1e-12);
      EXPECT_EQ(wedges.boundary, 4u * n * n + 4u * n * layers); // floor and top triangles, side quads
      EXPECT_EQ(wedges.interior, 2u * n * n * (layers - 1) + (3u * n * n - 2u * n) * layers);
      EXPECT_NEAR(wedges.boundaryArea, 6.0, 1e-12);
    }
}

TEST(Procedural, MixedMeshHasEveryTypeConformingly)
{
  for (int n : { 4, 5, 6 })
  {
    SCOPED_TRACE(n);
    const Mesh mesh = mixedMesh(n);
    const int p = n / 2;
    const std::size_t wedgeCubes = static_cast<std::size_t>(p - 1) * (n / 2) * n;
    const std::size_t hexCubes = static_cast<std::size_t>(p) * n * n - wedgeCubes;
    const std::size_t tetCubes = static_cast<std::size_t>(n - p - 1) * n * n;
    auto counts = typeCounts(mesh);
    EXPECT_EQ(counts[CellType::Hexahedron], hexCubes);
    EXPECT_EQ(counts[CellType::Wedge], 2 * wedgeCubes);
    // The pyramid layer: one pyramid per cube face, those facing the tet region cut in two.
    EXPECT_EQ(counts[CellType::Pyramid], 5u * n * n);
    EXPECT_EQ(counts[CellType::Tetra], 2u * n * n + 12 * tetCubes);
    const FaceStats stats = faceStats(mesh, 1e-12);
    EXPECT_EQ(stats.overShared, 0u);
    EXPECT_EQ(stats.sameWinding, 0u);
    EXPECT_EQ(stats.nonPlanarQuads, 0u);
    // A mismatched interface (a quad against two triangles) would leave extra boundary inside.
    EXPECT_NEAR(stats.boundaryArea, 6.0, 1e-12);
    double volume = 0;
    for (std::size_t c = 0; c < mesh.cellCount(); ++c)
      volume += cellVolume(mesh, c);
    EXPECT_NEAR(volume, 1.0, 1e-12);
  }
  EXPECT_THROW(mixedMesh(3), std::invalid_argument);
}

TEST(Procedural, HexesNeverShareAQuadWithTets)
{
  const Mesh mesh = mixedMesh(6);
  // Points used by hexes and by tets: a shared quad would need four of them in one tet pair.
  std::vector<char> usedBy(mesh.pointCount(), 0);
  for (std::size_t c = 0; c < mesh.cellCount(); ++c)
    for (std::int64_t i = 0; i < mesh.cellSize(c); ++i)
      usedBy[mesh.cellPoints(c)[i]] |= mesh.cellType(c) == CellType::Hexahedron ? 1 : mesh.cellType(c) == CellType::Tetra ? 2 : 0;
  std::size_t shared = 0;
  for (char flags : usedBy)
    shared += flags == 3;
  EXPECT_EQ(shared, 0u) << "the pyramid layer keeps the hex and tet regions apart";
}

TEST(Procedural, VolumesFillTheUnitCube)
{
  const std::vector<Mesh> meshes = { tetGrid(4, 0.25, 2), hexGrid(3, 2, 4, 0.0, 0.25, 5), wedgeLayers(4, 3) };
  for (const Mesh& mesh : meshes)
  {
    double volume = 0;
    for (std::size_t c = 0; c < mesh.cellCount(); ++c)
      volume += cellVolume(mesh, c);
    EXPECT_NEAR(volume, 1.0, 1e-12);
  }
}

TEST(Procedural, JitteredTetsStayWellShaped)
{
  // The worst case for jitter 0.25 keeps 1/8 of a Kuhn tet's volume (h^3 / 6).
  for (unsigned seed = 1; seed <= 10; ++seed)
  {
    const int n = 6;
    const Mesh mesh = tetGrid(n, 0.25, seed);
    const double nominal = 1.0 / (6.0 * n * n * n);
    for (std::size_t c = 0; c < mesh.cellCount(); ++c)
      ASSERT_GT(cellVolume(mesh, c), 0.12 * nominal) << "seed " << seed << " cell " << c;
  }
  EXPECT_THROW(tetGrid(3, 0.3, 1), std::invalid_argument);
  EXPECT_THROW(tetGrid(0), std::invalid_argument);
}

TEST(Procedural, TwistedHexesAreValidAndNonPlanar)
{
  for (double twist : { -1.0, 0.3, 1.0 })
    for (const auto& res : std::vector<std::array<int, 3>>{ { 1, 1, 1 }, { 2, 2, 1 }, { 1, 1, 6 }, { 3, 3, 3 }, { 8, 2, 5 }, { 6, 6, 6 } })
      for (double jitter : { 0.0, 0.25 })
      {
        const Mesh mesh = hexGrid(res[0], res[1], res[2], twist, jitter, 11);
        for (std::size_t c = 0; c < mesh.cellCount(); ++c)
          ASSERT_GT(minCornerJacobian(mesh, c), 0) << "twist " << twist << " res " << res[0] << "x" << res[1] << "x"
                                                   << res[2] << " jitter " << jitter << " cell " << c;
      }
  const FaceStats flat = faceStats(hexGrid(4, 4, 4), 1e-12);
  EXPECT_EQ(flat.nonPlanarQuads, 0u);
  const FaceStats twisted = faceStats(hexGrid(4, 4, 4, 0.5), 1e-6);
  EXPECT_GT(twisted.nonPlanarQuads, (twisted.boundary + twisted.interior) / 2) << "most quads warp";
  EXPECT_EQ(twisted.overShared, 0u);
  EXPECT_THROW(hexGrid(2, 2, 2, 1.5), std::invalid_argument);
}

TEST(Procedural, UnevenWedgeLayersHaveNonPlanarSides)
{
  EXPECT_EQ(faceStats(wedgeLayers(4, 3), 1e-12).nonPlanarQuads, 0u);
  const FaceStats uneven = faceStats(wedgeLayers(4, 3, 0.8, 2), 1e-6);
  EXPECT_GT(uneven.nonPlanarQuads, 0u);
  const Mesh mesh = wedgeLayers(4, 3, 0.8, 2);
  EXPECT_EQ(mesh.cellCount(), 2u * 4 * 4 * 3);
  EXPECT_EQ(typeCounts(mesh)[CellType::Wedge], mesh.cellCount());
}

TEST(Procedural, DeterministicForASeed)
{
  EXPECT_EQ(tetGrid(4, 0.2, 5).points, tetGrid(4, 0.2, 5).points);
  EXPECT_NE(tetGrid(4, 0.2, 5).points, tetGrid(4, 0.2, 6).points);
  EXPECT_EQ(hexGrid(3, 3, 3, 0.5, 0.2, 5).points, hexGrid(3, 3, 3, 0.5, 0.2, 5).points);
  EXPECT_EQ(wedgeLayers(3, 3, 0.5, 5).points, wedgeLayers(3, 3, 0.5, 5).points);
  EXPECT_NE(wedgeLayers(3, 3, 0.5, 5).points, wedgeLayers(3, 3, 0.5, 6).points);
  const Mesh mesh = mixedMesh(4);
  EXPECT_EQ(pointsInCells(mesh, 100, 0.01, 3), pointsInCells(mesh, 100, 0.01, 3));
  EXPECT_EQ(randomPointsInBox(meshBounds(mesh), 100, 3), randomPointsInBox(meshBounds(mesh), 100, 3));
}

// ---- Query points ----

TEST(Procedural, PointsInCellsLocateBackToTheirCell)
{
  for (const NamedMesh& m : allGenerators())
  {
    SCOPED_TRACE(m.name);
    const ReferenceLocator locator(m.mesh);
    std::vector<std::int64_t> cells;
    std::vector<double> pcoords;
    const std::vector<double> points = pointsInCells(m.mesh, 3000, 0.01, 21, &cells, &pcoords);
    std::map<CellType, std::size_t> typesSeen;
    for (std::size_t q = 0; q < cells.size(); ++q)
    {
      const CellType type = m.mesh.cellType(static_cast<std::size_t>(cells[q]));
      ASSERT_GE(reference::parametricMargin(type, &pcoords[3 * q]), 0.01 - 1e-15);
      const CellLocation loc = locator.locate(&points[3 * q]);
      ASSERT_EQ(loc.cell, cells[q]) << "query " << q;
      for (int a = 0; a < 3; ++a)
        ASSERT_NEAR(loc.pcoords[a], pcoords[3 * q + a], 1e-9) << "query " << q;
      ++typesSeen[type];
    }
    EXPECT_EQ(typesSeen.size(), typeCounts(m.mesh).size()) << "every cell type was sampled";
  }
}

TEST(Procedural, CellCentresLieInTheirCells)
{
  for (const NamedMesh& m : allGenerators())
  {
    SCOPED_TRACE(m.name);
    const ReferenceLocator locator(m.mesh);
    const std::vector<double> centres = cellCentres(m.mesh);
    ASSERT_EQ(centres.size(), 3 * m.mesh.cellCount());
    for (std::size_t c = 0; c < m.mesh.cellCount(); ++c)
      ASSERT_EQ(locator.locate(&centres[3 * c]).cell, static_cast<std::int64_t>(c));
  }
}

TEST(Procedural, RandomPointsInBoxRespectTheGrownBox)
{
  Bounds bounds;
  bounds.lo[0] = -1;
  bounds.hi[0] = 1;
  bounds.hi[1] = 2;
  bounds.lo[2] = 5;
  bounds.hi[2] = 6;
  const std::vector<double> points = randomPointsInBox(bounds, 5000, 4, 0.1);
  ASSERT_EQ(points.size(), 15000u);
  std::size_t outsideOriginal = 0;
  for (std::size_t q = 0; q < 5000; ++q)
  {
    bool outside = false;
    for (int a = 0; a < 3; ++a)
    {
      const double grow = 0.1 * bounds.extent(a);
      EXPECT_GE(points[3 * q + a], bounds.lo[a] - grow);
      EXPECT_LE(points[3 * q + a], bounds.hi[a] + grow);
      outside |= points[3 * q + a] < bounds.lo[a] || points[3 * q + a] > bounds.hi[a];
    }
    outsideOriginal += outside;
  }
  // 1 - (1/1.2)^3 = 42% expected outside the original box.
  EXPECT_GT(outsideOriginal, 1800u);
  EXPECT_LT(outsideOriginal, 2400u);
  EXPECT_THROW(pointsInCells(tetGrid(1), 10, 0.3, 1), std::invalid_argument);
}

// ---- Fields ----

TEST(Procedural, FieldsFillScalarsOfTheRightAssociation)
{
  Mesh mesh = mixedMesh(4);
  addPointField(mesh, smoothField);
  EXPECT_EQ(mesh.association, ScalarAssociation::Points);
  ASSERT_EQ(mesh.scalars.size(), mesh.pointCount());
  EXPECT_NO_THROW(mesh.validate());
  EXPECT_FLOAT_EQ(mesh.scalars[5], static_cast<float>(smoothField(mesh.points[15], mesh.points[16], mesh.points[17])));

  addCellField(mesh, [](double x, double, double) { return x; }); // capture-less lambda
  EXPECT_EQ(mesh.association, ScalarAssociation::Cells);
  ASSERT_EQ(mesh.scalars.size(), mesh.cellCount());
  EXPECT_NO_THROW(mesh.validate());
  double centroidX = 0;
  for (std::int64_t i = 0; i < mesh.cellSize(0); ++i)
    centroidX += mesh.points[3 * mesh.cellPoints(0)[i]] / static_cast<double>(mesh.cellSize(0));
  EXPECT_NEAR(mesh.scalars[0], centroidX, 1e-7) << "the value at the mean of the cell's vertices";

  const double offset = 2;
  addPointField(mesh, [offset](double x, double y, double z) { return x + y + z + offset; }); // capturing
  EXPECT_NEAR(mesh.scalars[0], 2.0, 1e-7);
  const ScalarFunction function = [](double, double, double) { return 3.0; };
  addCellField(mesh, function);
  EXPECT_EQ(mesh.scalars.back(), 3.0f);
}

TEST(Procedural, SmoothFieldStaysInTheUnitInterval)
{
  const std::vector<double> points = randomPointsInBox(Bounds{ { -0.5, -0.5, -0.5 }, { 1.5, 1.5, 1.5 } }, 20000, 8);
  double lo = 1, hi = 0;
  for (std::size_t q = 0; q < points.size() / 3; ++q)
  {
    const double v = smoothField(points[3 * q], points[3 * q + 1], points[3 * q + 2]);
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  EXPECT_GE(lo, 0.0);
  EXPECT_LE(hi, 1.0);
  EXPECT_GT(hi - lo, 0.4) << "it has visible structure";
}

// ---- The checker itself ----

TEST(FaceStats, DetectsNonConformingOverSharedAndInsideOutNeighbours)
{
  // Two unit cubes side by side but with duplicated points on the shared face: no face matches.
  Mesh split = hexGrid(1, 1, 1);
  const Mesh second = hexGrid(1, 1, 1);
  const auto base = static_cast<std::int64_t>(split.pointCount());
  for (std::size_t p = 0; p < second.pointCount(); ++p)
    split.addPoint(second.points[3 * p] + 1, second.points[3 * p + 1], second.points[3 * p + 2]);
  std::vector<std::int64_t> ids;
  for (int i = 0; i < 8; ++i)
    ids.push_back(second.connectivity[i] + base);
  split.addCell(ids.data(), 8);
  FaceStats stats = faceStats(split, 1e-9);
  EXPECT_EQ(stats.boundary, 12u);
  EXPECT_EQ(stats.interior, 0u);
  EXPECT_NEAR(stats.boundaryArea, 12.0, 1e-12);

  // Three tets on one triangle.
  Mesh fan;
  for (const auto& p : std::vector<std::array<double, 3>>{ { 0, 0, 0 }, { 1, 0, 0 }, { 0, 1, 0 }, { 0, 0, 1 }, { 0, 0, -1 }, { 0, 0, 2 } })
    fan.addPoint(p[0], p[1], p[2]);
  fan.addCell({ 0, 1, 2, 3 });
  fan.addCell({ 0, 2, 1, 4 });
  fan.addCell({ 0, 1, 2, 5 });
  stats = faceStats(fan, 1e-9);
  EXPECT_EQ(stats.overShared, 1u);

  // Two tets on one triangle, one of them inside out.
  Mesh pair;
  for (const auto& p : std::vector<std::array<double, 3>>{ { 0, 0, 0 }, { 1, 0, 0 }, { 0, 1, 0 }, { 0, 0, 1 }, { 0, 0, -1 } })
    pair.addPoint(p[0], p[1], p[2]);
  pair.addCell({ 0, 1, 2, 3 });
  pair.addCell({ 0, 1, 2, 4 }); // should be 0, 2, 1, 4
  stats = faceStats(pair, 1e-9);
  EXPECT_EQ(stats.interior, 1u);
  EXPECT_EQ(stats.sameWinding, 1u);

  // A warped quad.
  Mesh warped = hexGrid(1, 1, 1);
  for (int a = 0; a < 3; ++a)
    warped.points[3 * 6 + a] += 0.1; // pull one corner out of all three of its faces' planes
  EXPECT_EQ(faceStats(warped, 1e-6).nonPlanarQuads, 3u);
}

} // namespace

// The host locator (Kernels/host) against the CPU reference it builds on: the same masks everywhere, the
// reference's cell wherever the point is not on a face, and the walk actually doing the work.
#include "Data/Procedural/ProceduralMeshes.h"
#include "Kernels/Morton.h"
#include "Kernels/host/HostLocator.h"
#include "Kernels/host/HostLocatorInspection.h"
#include "Kernels/reference/CpuReference.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <random>
#include <string>
#include <vector>

namespace
{

using namespace rqv;
using namespace rqv::procedural;

const CellType kAllTypes[] = { CellType::Tetra, CellType::Pyramid, CellType::Wedge, CellType::Hexahedron };

// Points reordered along the Morton curve, as the probe filter sends them.
std::vector<double> mortonSorted(const std::vector<double>& xyz)
{
  std::vector<float> f(xyz.begin(), xyz.end());
  std::vector<double> sorted;
  for (std::uint32_t i : mortonOrder(f))
    sorted.insert(sorted.end(), xyz.begin() + 3 * i, xyz.begin() + 3 * i + 3);
  return sorted;
}

// `count` points within 0.03 (parametric) of a face of a random cell (a wedge's slanted face too), on both
// sides: where a shortcut that rounds or bounds a warped face wrongly would show.
std::vector<double> pointsNearFaces(const Mesh& mesh, int count, unsigned seed)
{
  std::mt19937 random(seed);
  std::uniform_real_distribution<double> unit(0, 1), nearFace(-0.03, 0.03);
  std::vector<double> xyz;
  for (int i = 0; i < count; ++i)
  {
    const std::size_t cell = random() % mesh.cellCount();
    const CellType type = mesh.cellType(cell);
    double pc[3] = { unit(random), unit(random), unit(random) };
    if (type == CellType::Wedge && pc[0] + pc[1] > 1)
      pc[0] = 1 - pc[0], pc[1] = 1 - pc[1];
    const int axis = int(random() % 3);
    const bool high = random() % 2 == 1;
    pc[axis] = (high ? 1.0 : 0.0) + nearFace(random);
    if (type == CellType::Wedge && axis < 2 && high) // the wedge's slanted face: 1 - r - s near 0
    {
      pc[axis] = unit(random);
      pc[1 - axis] = 1 - pc[axis] + nearFace(random);
    }
    double x[3];
    reference::evaluateLocation(mesh, cell, pc, x, nullptr);
    xyz.insert(xyz.end(), x, x + 3);
  }
  return xyz;
}

// Every point: the host's mask is the reference's; its cell is the reference's unless the point is within
// 1e-7 (parametric) of the reference cell's boundary (or, with `overlapping`, anywhere), where any cell that
// holds it is right; pcoords are those of its cell. The same for cell ids alone (no pcoords asked for: a
// hex or wedge may then take a point deep inside its face planes without Newton). `statistics`: of the
// first (with pcoords), `idsOnly`: of the second.
void expectAgreesWithReference(const Mesh& mesh, const std::vector<double>& xyz, const std::string& what,
  unsigned threads = 0, HostLocatorStatistics* statistics = nullptr, bool overlapping = false,
  HostLocatorStatistics* idsOnly = nullptr)
{
  const reference::ReferenceLocator ref(mesh);
  HostLocator host(mesh, threads);
  const std::size_t n = xyz.size() / 3;
  std::vector<std::int64_t> cells(n), cellsAlone(n);
  std::vector<double> pcoords(3 * n);
  host.locate(xyz.data(), n, cells.data(), pcoords.data());
  if (statistics)
    *statistics = HostLocatorInspection::lastStatistics(host);
  host.locate(xyz.data(), n, cellsAlone.data(), nullptr);
  if (idsOnly)
    *idsOnly = HostLocatorInspection::lastStatistics(host);
  std::size_t failures = 0;
  for (std::size_t i = 0; i < n && failures < 5; ++i)
  {
    const reference::CellLocation expected = ref.locate(&xyz[3 * i]);
    for (const bool parametric : { true, false })
    {
      const std::int64_t cell = parametric ? cells[i] : cellsAlone[i];
      bool ok = (expected.cell >= 0) == (cell >= 0);
      if (ok && cell >= 0)
      {
        reference::CellLocation own;
        const bool holds = reference::evaluatePosition(mesh, std::size_t(cell), &xyz[3 * i], own);
        ok = holds && (cell == expected.cell || expected.margin < 1e-7 || overlapping);
        for (int a = 0; ok && parametric && a < 3; ++a)
          ok = std::abs(own.pcoords[a] - pcoords[3 * i + a]) < 1e-9;
      }
      if (!ok)
      {
        ++failures;
        ADD_FAILURE() << what << (parametric ? "" : ", cell ids alone") << ": point " << i << " (" << xyz[3 * i]
                      << ", " << xyz[3 * i + 1] << ", " << xyz[3 * i + 2] << "): host cell " << cell << ", reference "
                      << expected.cell << " (margin " << expected.margin << ")";
      }
    }
  }
}

// The mesh with every point moved a little along a smooth, non-linear field (0.4 % of the unit box): no
// hex or wedge stays affine, every cell keeps its orientation.
Mesh warped(Mesh mesh)
{
  for (std::size_t i = 0; i < mesh.pointCount(); ++i)
  {
    double* x = &mesh.points[3 * i];
    const double y = x[1], z = x[2];
    x[0] += 0.004 * std::sin(7.0 * y + 3.0 * z);
    x[1] += 0.004 * std::sin(5.0 * z + 2.0 * x[0]);
    x[2] += 0.004 * std::sin(6.0 * x[0] + 4.0 * y);
  }
  return mesh;
}

TEST(HostLocator, EachConstraintNamesTheFaceItVanishesOn)
{
  for (CellType type : kAllTypes)
  {
    const FaceTable& faces = faceTable(type);
    double centre[3], c[6];
    reference::parametricCenter(type, centre);
    const int count = parametricConstraints(type, centre, c);
    std::vector<int> used(faces.faceCount, 0);
    for (int k = 0; k < count; ++k)
    {
      const int face = constraintFace(type, k);
      if (face < 0)
      {
        EXPECT_EQ(type, CellType::Pyramid) << "only the pyramid's apex has no face";
        continue;
      }
      ++used[face];
      for (int i = 0; i < faces.faceSize[face]; ++i)
      {
        const int vertex = faces.vertex[face][i];
        if (type == CellType::Pyramid && vertex == 4)
          continue; // the apex stands for the whole collapsed top (t = 1), any r and s
        double pc[3], values[6];
        reference::parametricVertex(type, vertex, pc);
        parametricConstraints(type, pc, values);
        EXPECT_NEAR(values[k], 0.0, 1e-15) << cellTypeName(type) << " constraint " << k << " face " << face;
      }
    }
    for (int f = 0; f < faces.faceCount; ++f)
      EXPECT_EQ(used[f], 1) << cellTypeName(type) << " face " << f << " has exactly one constraint";
  }
}

TEST(HostLocator, NeighboursAreTheSharedFaces)
{
  const Mesh meshes[] = { tetGrid(4, 0.2), hexGrid(4, 3, 5, 0.7), mixedMesh(6), wedgeLayers(4, 3, 1.0) };
  for (const Mesh& mesh : meshes)
  {
    const HostLocator host(mesh, 2);
    const FaceStats stats = faceStats(mesh);
    std::size_t linked = 0;
    for (std::size_t c = 0; c < mesh.cellCount(); ++c)
      for (int f = 0; f < faceTable(mesh.cellType(c)).faceCount; ++f)
        if (const std::int64_t other = HostLocatorInspection::neighbour(host, c, f); other >= 0)
        {
          ++linked;
          // The cell across face f holds every point of that face (not just some face of c: a permuted
          // face order would still link the right cells).
          const FaceTable& table = faceTable(mesh.cellType(c));
          const std::int64_t* otherPoints = mesh.cellPoints(std::size_t(other));
          const std::int64_t* otherEnd = otherPoints + mesh.cellSize(std::size_t(other));
          for (int i = 0; i < table.faceSize[f]; ++i)
            EXPECT_NE(std::find(otherPoints, otherEnd, mesh.cellPoints(c)[table.vertex[f][i]]), otherEnd)
              << "cell " << c << " face " << f << ": its neighbour lacks the face's point " << i;
          bool back = false;
          for (int g = 0; g < faceTable(mesh.cellType(std::size_t(other))).faceCount; ++g)
            back = back || HostLocatorInspection::neighbour(host, std::size_t(other), g) == std::int64_t(c);
          EXPECT_TRUE(back) << "cell " << c << " face " << f;
        }
    EXPECT_EQ(linked, 2 * stats.interior);
  }
}

TEST(HostLocator, AgreesWithTheReferenceOnEveryCellType)
{
  struct Case
  {
    std::string name;
    Mesh mesh;
  };
  const Case cases[] = { { "jittered tets", tetGrid(10, 0.2) }, { "twisted hexes", hexGrid(8, 7, 9, 0.9, 0.15) },
    { "mixed", mixedMesh(8) }, { "uneven wedges", wedgeLayers(8, 5, 1.0) } };
  for (const Case& c : cases)
  {
    const Bounds b = meshBounds(c.mesh);
    const std::vector<double> box = randomPointsInBox(b, 20000, 3, 0.1);
    const std::vector<double> inside = pointsInCells(c.mesh, 20000, 0.0, 4);
    expectAgreesWithReference(c.mesh, box, c.name + ", box points in input order");
    HostLocatorStatistics sorted;
    expectAgreesWithReference(c.mesh, mortonSorted(inside), c.name + ", inside points in Morton order", 0, &sorted);
    // The walk is what makes the host fast: in Morton order it, not the grid, finds nearly every point.
    EXPECT_GT(sorted.walked, 0.9 * double(sorted.points)) << c.name << ": " << sorted.gridLookups << " grid lookups";
    expectAgreesWithReference(c.mesh, mortonSorted(box), c.name + ", box points in Morton order, 3 threads", 3);
  }
}

TEST(HostLocator, SeedsStartWalksNearPointsInAnyOrder)
{
  // Points in random order, not sorted (the caller says they are): every walk starts from the seed grid's
  // cell at the point's bin, a cell or two away, so the walks stay short and the grid is rarely asked.
  const Mesh mesh = tetGrid(12, 0.2);
  const std::vector<double> xyz = pointsInCells(mesh, 20000, 0.0, 12);
  HostLocator host(mesh, 2);
  std::vector<std::int64_t> cells(xyz.size() / 3);
  host.locate(xyz.data(), cells.size(), cells.data(), nullptr, true);
  const HostLocatorStatistics& s = HostLocatorInspection::lastStatistics(host);
  EXPECT_FALSE(s.sorted);
  EXPECT_GT(s.walked, 0.99 * double(s.points)) << s.gridLookups << " grid lookups";
  EXPECT_LT(double(s.walkSteps) / double(s.points), 3.0);
  expectAgreesWithReference(mesh, xyz, "jittered tets, random order");
}

TEST(HostLocator, AnswersInTheMeshsOwnIdsWhateverItsOrder)
{
  // The locator renumbers cells and points along the Morton curve; ids in and out stay the mesh's own.
  // Cells and points shuffled at random: the answers still agree with the reference on the shuffled mesh.
  const Mesh ordered = mixedMesh(7);
  std::mt19937 random(5);
  std::vector<std::size_t> cellOrder(ordered.cellCount()), pointOrder(ordered.pointCount());
  std::iota(cellOrder.begin(), cellOrder.end(), 0);
  std::iota(pointOrder.begin(), pointOrder.end(), 0);
  std::shuffle(cellOrder.begin(), cellOrder.end(), random);
  std::shuffle(pointOrder.begin(), pointOrder.end(), random); // pointOrder[new] = old
  std::vector<std::int64_t> newPoint(ordered.pointCount());
  Mesh shuffled;
  for (std::size_t i = 0; i < pointOrder.size(); ++i)
  {
    newPoint[pointOrder[i]] = std::int64_t(i);
    shuffled.points.insert(shuffled.points.end(), &ordered.points[3 * pointOrder[i]], &ordered.points[3 * pointOrder[i]] + 3);
  }
  shuffled.cellOffsets.push_back(0);
  for (std::size_t c : cellOrder)
  {
    for (std::int64_t i = 0; i < ordered.cellSize(c); ++i)
      shuffled.connectivity.push_back(newPoint[ordered.cellPoints(c)[i]]);
    shuffled.cellOffsets.push_back(std::int64_t(shuffled.connectivity.size()));
  }
  const std::vector<double> xyz = randomPointsInBox(meshBounds(shuffled), 20000, 9, 0.1);
  HostLocatorStatistics s;
  expectAgreesWithReference(shuffled, xyz, "shuffled mixed mesh", 2, &s);
  EXPECT_TRUE(s.sorted);

  // Each answer's local cell names the mesh cell's own corners, in its order, in originalCorners().
  HostLocator host(shuffled, 2);
  std::vector<std::int64_t> cells(xyz.size() / 3);
  std::vector<std::uint32_t> local(cells.size());
  host.locate(xyz.data(), cells.size(), cells.data(), nullptr, false, local.data());
  const std::uint32_t* corners = host.originalCorners();
  std::size_t found = 0;
  for (std::size_t i = 0; i < cells.size(); ++i)
  {
    ASSERT_EQ(cells[i] < 0, local[i] == HostLocator::kNoCell) << "point " << i;
    if (cells[i] < 0)
      continue;
    ++found;
    const std::int64_t* ids = shuffled.cellPoints(std::size_t(cells[i]));
    for (std::int64_t k = 0; k < shuffled.cellSize(std::size_t(cells[i])); ++k)
      ASSERT_EQ(corners[HostLocator::kCornerSlots * local[i] + k], std::uint32_t(ids[k])) << "point " << i << " corner " << k;
  }
  EXPECT_GT(found, cells.size() / 2);
}

TEST(HostLocator, TetStepsAreTheReferencesTestOnSliversTinyAndFlatTets)
{
  // A tets-only mesh walks by each tet's inverse edge matrix in double, which must decide as the
  // reference's Cramer's rule does where conditioning and distance make rounding count. Beside a tet grid
  // on [0,1]^3: a tet of edge 1e-4 40 units away, a sliver of height 1e-4 (its map's rows are some 1e4
  // long) and a flat tet (no volume: it holds nothing and has no record to walk by). Points in them, on
  // the grid and around it are the reference's.
  Mesh mesh = tetGrid(8, 0.2);
  const std::size_t gridCells = mesh.cellCount();
  const double tiny[4][3] = { { 40, 40, 40 }, { 40.0001, 40, 40 }, { 40, 40.0001, 40 }, { 40, 40, 40.0001 } };
  const double sliver[4][3] = { { 2, 0, 0 }, { 3, 0, 0 }, { 2, 1, 0 }, { 2.3, 0.3, 1e-4 } };
  const double flat[4][3] = { { 0, 2, 0 }, { 1, 2, 0 }, { 0, 3, 0 }, { 0.3, 2.3, 0 } };
  for (const auto* cell : { tiny, sliver, flat })
  {
    std::int64_t ids[4];
    for (int k = 0; k < 4; ++k)
      ids[k] = std::int64_t(mesh.addPoint(cell[k][0], cell[k][1], cell[k][2]));
    mesh.addCell(ids, 4);
  }
  {
    const HostLocator host(mesh, 1);
    EXPECT_EQ(HostLocatorInspection::steppedTetCount(host), gridCells + 2) << "every tet but the flat one walks by its record";
  }
  std::vector<double> xyz = pointsInCells(mesh, 20000, 0.0, 11);
  std::mt19937 random(3);
  std::uniform_real_distribution<double> unit(0, 1);
  for (const auto* cell : { tiny, sliver, flat })
    for (int i = 0; i < 500; ++i)
    {
      double w[4] = { unit(random), unit(random), unit(random), unit(random) };
      const double sum = w[0] + w[1] + w[2] + w[3];
      for (int a = 0; a < 3; ++a)
        xyz.push_back((w[0] * cell[0][a] + w[1] * cell[1][a] + w[2] * cell[2][a] + w[3] * cell[3][a]) / sum);
    }
  const std::vector<double> box = randomPointsInBox(meshBounds(tetGrid(8)), 20000, 4, 0.1);
  xyz.insert(xyz.end(), box.begin(), box.end());
  expectAgreesWithReference(mesh, xyz, "grid, far tiny tet, sliver and flat tet");
  expectAgreesWithReference(mesh, mortonSorted(xyz), "grid, far tiny tet, sliver and flat tet, Morton order");

  // And the walk, not the grid behind it, finds them: wrong records would still give right answers.
  HostLocatorStatistics walk;
  expectAgreesWithReference(mesh, mortonSorted(pointsInCells(mesh, 20000, 0.0, 13)), "inside, Morton order", 1, &walk);
  EXPECT_GT(walk.walked, walk.points * 99 / 100) << walk.gridLookups << " grid lookups";

  // Far from the origin: the recentred copy keeps every record sound.
  Mesh far = tetGrid(8, 0.2);
  for (double& x : far.points)
    x += 1e6;
  EXPECT_EQ(HostLocatorInspection::steppedTetCount(HostLocator(far, 1)), far.cellCount());
  expectAgreesWithReference(far, pointsInCells(far, 5000, 0.0, 12), "grid at 1e6");
  // A mesh of mostly tets walks by them through its tets (the other cells by their face planes); a mesh of
  // mostly other cells never does.
  const Mesh mixed = mixedMesh(4);
  std::size_t mixedTets = 0;
  for (std::size_t c = 0; c < mixed.cellCount(); ++c)
    mixedTets += mixed.cellType(c) == CellType::Tetra ? 1 : 0;
  ASSERT_GT(2 * mixedTets, mixed.cellCount()) << "mixedMesh is mostly tets";
  EXPECT_EQ(HostLocatorInspection::steppedTetCount(HostLocator(mixed, 1)), mixedTets);
  EXPECT_EQ(HostLocatorInspection::steppedTetCount(HostLocator(hexGrid(4, 3, 5, 0.7), 1)), 0u);
}

TEST(HostLocator, AffineHexesAndWedgesSkipNewtonWithTheReferencesAnswers)
{
  // A parallelepiped hex or a straight prism wedge maps affinely: its frame solve is the exact inverse, and
  // the host takes it without Newton. Only such cells may: a hex twisted by a thousandth of a cell, or a
  // grid far from the locator's centre (where the points' own rounding is a larger twist than the
  // threshold), takes Newton. Either way the cells and parametric coordinates are the reference's (1e-9),
  // also within 0.03 of a face, on both sides.
  struct Case
  {
    std::string name;
    Mesh mesh;
    int affine; // 1 every cell affine, 0 none, -1 some
  };
  Mesh sheared = hexGrid(7, 6, 5);
  for (std::size_t i = 0; i < sheared.pointCount(); ++i)
  {
    double* x = &sheared.points[3 * i];
    const double y = x[1], z = x[2];
    x[0] += 0.6 * y - 0.3 * z, x[1] = 0.8 * y + 0.2 * z, x[2] = 1.7 * z; // a linear map keeps it affine
  }
  // Sheared, then moved to x = 1000: the rounding of the points there is a twist of up to about 1e-13,
  // 1e-12 in parametric coordinates, above the threshold, where it does not cancel (in about half the
  // cells it does: exact parallelepipeds still). Either way the answers must be the reference's.
  Mesh far = hexGrid(7, 6, 5);
  for (std::size_t i = 0; i < far.pointCount(); ++i)
    far.points[3 * i] = (far.points[3 * i] + 0.3 * far.points[3 * i + 1] + 3000.0) / 3.0;
  const Case cases[] = { { "regular hexes", hexGrid(7, 6, 5), 1 }, { "sheared hexes", sheared, 1 },
    { "straight wedge layers", wedgeLayers(6, 4, 0.0), 1 }, { "hexes twisted by 1e-3", hexGrid(7, 6, 5, 0.001), 0 },
    { "jittered hexes", hexGrid(7, 6, 5, 0.0, 0.1), 0 }, { "uneven wedge layers", wedgeLayers(6, 4, 0.2), 0 },
    { "sheared hexes near x = 1000", far, -1 } };
  for (const Case& c : cases)
  {
    const HostLocator host(c.mesh, 1);
    const std::size_t affine = HostLocatorInspection::affineCellCount(host);
    if (c.affine >= 0)
    {
      EXPECT_EQ(affine, c.affine ? c.mesh.cellCount() : 0u) << c.name;
      // A mesh of affine cells walks by their frames' step records, as tets do by theirs.
      EXPECT_EQ(HostLocatorInspection::steppedCellCount(host), affine) << c.name;
    }
    else
      EXPECT_LT(affine, c.mesh.cellCount()) << c.name;
    std::vector<double> xyz = pointsInCells(c.mesh, 5000, 0.0, 32);
    const std::vector<double> nearFaces = pointsNearFaces(c.mesh, 5000, 31);
    xyz.insert(xyz.end(), nearFaces.begin(), nearFaces.end());
    expectAgreesWithReference(c.mesh, mortonSorted(xyz), c.name);
  }
}

TEST(HostLocator, CellIdsAloneSkipNewtonOnlyWhereTheCellHoldsThePointBeyondDoubt)
{
  // Asked for cell ids alone, a hex or wedge accepts a point below every one of its face planes, each moved
  // inwards until its face lies above it, without Newton. A plane moved too little would accept points
  // between it and a face that bulges inwards: so points within 0.03 (parametric) of a face, on both sides,
  // on cells whose faces are far from planar (strongly twisted hexes; wedge layers of uneven depth), and
  // inside.
  struct Case
  {
    std::string name;
    Mesh mesh;
  };
  // (The bar of jittered cubes: points up to 200 cells from the centre the locator recentres on, where the
  // float plane test rounds most.)
  Mesh bar = hexGrid(400, 2, 2, 0.0, 0.25);
  for (std::size_t i = 0; i < bar.pointCount(); ++i)
    bar.points[3 * i + 1] /= 200, bar.points[3 * i + 2] /= 200;
  const Case cases[] = { { "twisted hexes", hexGrid(8, 7, 9, 1.0, 0.2) }, { "uneven wedges", wedgeLayers(8, 5, 1.0) },
    { "a bar of 1600 jittered hexes", bar } };
  for (const Case& c : cases)
  {
    std::vector<double> xyz = pointsNearFaces(c.mesh, 20000, 21);
    const std::vector<double> inside = pointsInCells(c.mesh, 20000, 0.0, 22);
    xyz.insert(xyz.end(), inside.begin(), inside.end());
    HostLocatorStatistics withPcoords, alone;
    expectAgreesWithReference(c.mesh, mortonSorted(xyz), c.name, 0, &withPcoords, false, &alone);
    EXPECT_EQ(withPcoords.insideByPlanes, 0u) << c.name << ": with pcoords every final cell takes Newton";
    // (Half the points are within 0.03 of a face, where a strongly twisted hex must take Newton.)
    EXPECT_GT(alone.insideByPlanes, alone.points / 4) << c.name << ": cell ids alone often skip Newton";
  }
  // In a mesh of mostly tets the other cells' planes sit in the tets' records: they skip Newton there too
  // (its hexes and wedges warped a little, so that none is affine: an affine one walks by its frame).
  const Mesh mixed = warped(mixedMesh(8));
  HostLocatorStatistics alone;
  expectAgreesWithReference(mixed, mortonSorted(pointsInCells(mixed, 20000, 0.0, 23)), "mixed", 0, nullptr, false, &alone);
  EXPECT_GT(alone.insideByPlanes, alone.points / 20) << "mixed: its hexes and wedges skip Newton for cell ids";
}

TEST(HostLocator, FacePlanesRuleOutOnlyPointsOutsideTheCell)
{
  // A step leaves a cell without Newton where the point is beyond the record's limit on a face: no point of
  // the cell is (it lies in its corners' hull). A limit taken too small would step out of the cell that
  // holds the point; the walk would still find it (or the grid would), so the answers alone cannot show it.
  // So each point, on and near the faces and corners of its cell (inside), asks its own cell directly.
  Mesh bar = hexGrid(400, 2, 2, 0.0, 0.25); // far from the centre the locator recentres on
  for (std::size_t i = 0; i < bar.pointCount(); ++i)
    bar.points[3 * i + 1] /= 200, bar.points[3 * i + 2] /= 200;
  struct Case
  {
    std::string name;
    Mesh mesh;
  };
  const Case cases[] = { { "twisted hexes", hexGrid(8, 7, 9, 1.0, 0.2) }, { "mildly warped hexes", hexGrid(8, 7, 9, 0.05, 0.1) },
    { "uneven wedges", wedgeLayers(8, 5, 1.0) }, { "a bar of 1600 jittered hexes", bar }, { "mixed", warped(mixedMesh(8)) } };
  for (const Case& c : cases)
  {
    const HostLocator locator(c.mesh, 1);
    std::mt19937 random(31);
    std::uniform_real_distribution<double> unit(0, 1), nearFace(0, 0.02);
    std::size_t ruledOut = 0, asked = 0, outsideRuledOut = 0, outsideAsked = 0;
    for (int i = 0; i < 30000; ++i)
    {
      const std::size_t cell = random() % c.mesh.cellCount();
      const CellType type = c.mesh.cellType(cell);
      if (type == CellType::Tetra)
        continue;
      double pc[3] = { unit(random), unit(random), unit(random) };
      if (type != CellType::Hexahedron && pc[0] + pc[1] > 1)
        pc[0] = 1 - pc[0], pc[1] = 1 - pc[1];
      // On a face (i % 3 == 0), near one inside, or at a corner (one point in 50).
      const int axis = int(random() % 3);
      const double depth = i % 3 == 0 ? 0.0 : nearFace(random);
      pc[axis] = random() % 2 ? depth : 1 - depth;
      if (type != CellType::Hexahedron && axis < 2 && pc[0] + pc[1] > 1)
        pc[1 - axis] = 1 - pc[axis];
      if (i % 50 == 0)
        for (double& v : pc)
          v = double(random() % 2);
      if (type != CellType::Hexahedron && pc[0] + pc[1] > 1)
        pc[1] = 0;
      double x[3];
      reference::evaluateLocation(c.mesh, cell, pc, x, nullptr);
      ++asked;
      if (HostLocatorInspection::outsideByPlanes(locator, cell, x))
      {
        ++ruledOut;
        ADD_FAILURE() << c.name << ": cell " << cell << " ruled out its own point at (" << pc[0] << ", " << pc[1] << ", "
                      << pc[2] << ")";
        if (ruledOut > 5)
          break;
      }
      // And not vacuous: a point a little outside the same cell (parametric 1.1) is often ruled out.
      double outside[3] = { pc[0], pc[1], pc[2] }, y[3];
      outside[axis] = outside[axis] < 0.5 ? -0.1 : 1.1;
      if (type != CellType::Hexahedron && axis < 2)
        continue; // beyond a wedge's or pyramid's slanted side, parametric 1.1 is not simply outside
      reference::evaluateLocation(c.mesh, cell, outside, y, nullptr);
      ++outsideAsked;
      outsideRuledOut += HostLocatorInspection::outsideByPlanes(locator, cell, y) ? 1 : 0;
    }
    EXPECT_EQ(ruledOut, 0u) << c.name << " (" << asked << " points)";
    EXPECT_GT(outsideRuledOut, outsideAsked / 3) << c.name << ": points outside are often ruled out by the planes";
  }
}

TEST(HostLocator, InterleavedWalksKeepEachAnswerInItsPlace)
{
  // Eight walks take turns; a point with no walk (NaN, off the mesh, handed to the grid) is answered as it
  // comes, and a lane that runs out of points retires. Each answer must still land at its own point, in
  // any order, with one thread or two, for tets (step records) and other cells (face planes).
  const Mesh meshes[] = { mixedMesh(8), tetGrid(12), hexGrid(9, 8, 7, 0.4, 0.1) };
  for (const Mesh& mesh : meshes)
  {
    const Bounds b = meshBounds(mesh);
    std::mt19937 random(41);
    std::vector<double> xyz;
    const double nan = std::numeric_limits<double>::quiet_NaN();
    for (int i = 0; i < 12000; ++i)
      for (int a = 0; a < 3; ++a)
      {
        // 5 % beyond the box on each side: some points are off the mesh.
        const double u = std::uniform_real_distribution<double>(-0.05, 1.05)(random);
        xyz.push_back(i % 13 == 5 ? nan : b.lo[a] + u * b.extent(a));
      }
    for (unsigned threads : { 1u, 2u })
    {
      expectAgreesWithReference(mesh, xyz, "points in no order, " + std::to_string(threads) + " thread(s)", threads);
      expectAgreesWithReference(mesh, mortonSorted(xyz), "points in Morton order, " + std::to_string(threads) + " thread(s)", threads);
    }
  }
}

TEST(HostLocator, ThreadedRadixSortIsTheStableSort)
{
  // The query points' sort (Kernels/Morton.h) splits each pass over threads; the result must be the
  // stable sort's whatever the thread count (many equal codes test the stability).
  std::mt19937 random(3);
  std::vector<std::uint32_t> codes(300000);
  for (std::uint32_t& c : codes)
    c = random() % 5000 * 214747u & ((1u << 30) - 1);
  std::vector<std::uint32_t> expected(codes.size());
  std::iota(expected.begin(), expected.end(), 0);
  std::stable_sort(expected.begin(), expected.end(), [&](std::uint32_t a, std::uint32_t b) { return codes[a] < codes[b]; });
  for (unsigned threads : { 1u, 2u, 3u })
  {
    std::vector<std::uint32_t> sortedCodes = codes, order(codes.size()), codeScratch, orderScratch;
    std::iota(order.begin(), order.end(), 0);
    radixSortByCode30(sortedCodes, order, codeScratch, orderScratch, threads);
    EXPECT_EQ(order, expected) << threads << " threads";
  }
}

TEST(HostLocator, MortonBucketsAreTheStableSortByTheCodesTopBits)
{
  // The probe filter's and the host's query order (Kernels/Morton.h, mortonBucketOrder): whatever the
  // thread count, the stable sort by the top bits of each point's 30-bit code, and the points copied in
  // that order. Clustered points (many in one bucket) test the stability; NaN and points off the box
  // go to the ends of the curve, as mortonCode30 clamps them.
  std::mt19937 random(5);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<double> xyz;
  for (int i = 0; i < 200000; ++i)
  {
    const double spread = i % 3 == 0 ? 1.0 : 0.01; // two points in three in a small corner
    for (int a = 0; a < 3; ++a)
      xyz.push_back(2.0 + 3.0 * spread * unit(random));
  }
  xyz[3] = std::nan(""), xyz[10] = -1e30, xyz[17] = 1e30;
  const double lo[3] = { 2.0, 2.0, 2.0 }, scale[3] = { 1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0 };
  const std::size_t n = xyz.size() / 3;
  const unsigned bits = mortonBucketBits(n);
  EXPECT_EQ(bits, 14u) << "about eight points a bucket";
  std::vector<std::uint32_t> bucket(n), expected(n);
  for (std::size_t i = 0; i < n; ++i)
    bucket[i] = mortonCode30((xyz[3 * i] - lo[0]) * scale[0], (xyz[3 * i + 1] - lo[1]) * scale[1],
                  (xyz[3 * i + 2] - lo[2]) * scale[2]) >> (30 - bits);
  std::iota(expected.begin(), expected.end(), 0);
  std::stable_sort(expected.begin(), expected.end(), [&](std::uint32_t a, std::uint32_t b) { return bucket[a] < bucket[b]; });
  for (unsigned threads : { 1u, 2u, 3u })
  {
    std::vector<std::uint32_t> order(n), buckets;
    std::vector<std::vector<std::uint32_t>> counts;
    std::vector<double> sorted(3 * n);
    mortonBucketOrder(xyz.data(), n, lo, scale, bits, order.data(), sorted.data(), buckets, counts, threads);
    EXPECT_EQ(order, expected) << threads << " threads";
    std::size_t misplaced = 0;
    for (std::size_t k = 0; k < n; ++k)
      for (int a = 0; a < 3; ++a)
        misplaced += std::memcmp(&sorted[3 * k + a], &xyz[3 * std::size_t(expected[k]) + a], sizeof(double)) != 0;
    EXPECT_EQ(misplaced, 0u) << threads << " threads";
  }
}

TEST(HostLocator, CellCornersEdgesAndFacesGetACell)
{
  // Points exactly on shared faces, edges and corners: inside, whichever cell holds them.
  const Mesh mesh = mixedMesh(6);
  std::vector<double> xyz;
  for (std::size_t c = 0; c < mesh.cellCount(); c += 7)
    for (std::int64_t i = 0; i < mesh.cellSize(c); ++i)
    {
      const double* p = &mesh.points[3 * mesh.cellPoints(c)[i]];
      xyz.insert(xyz.end(), p, p + 3);
    }
  expectAgreesWithReference(mesh, xyz, "corners");
}

TEST(HostLocator, BadInput)
{
  const Mesh empty;
  EXPECT_THROW(HostLocator{ empty }, InvalidMesh);

  // NaN and infinite points are outside; so is everything off the mesh.
  Mesh mesh = tetGrid(3);
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  const double odd[] = { nan, 0.5, 0.5, 0.5, inf, 0.5, -inf, nan, 0.2, 2.0, 0.5, 0.5, 0.5, 0.5, 0.5 };
  std::int64_t cells[5];
  HostLocator host(mesh, 1);
  host.locate(odd, 5, cells, nullptr);
  EXPECT_EQ(cells[0], -1);
  EXPECT_EQ(cells[1], -1);
  EXPECT_EQ(cells[2], -1);
  EXPECT_EQ(cells[3], -1);
  EXPECT_GE(cells[4], 0);

  // A flat tet among good ones holds nothing; a face of three cells links none of them; an inverted
  // (mirrored) mesh locates as the original.
  Mesh flat = tetGrid(3);
  const std::size_t p0 = flat.addPoint(0.2, 0.2, 0.2), p1 = flat.addPoint(0.4, 0.2, 0.2);
  const std::size_t p2 = flat.addPoint(0.2, 0.4, 0.2), p3 = flat.addPoint(0.3, 0.3, 0.2);
  flat.addCell({ std::int64_t(p0), std::int64_t(p1), std::int64_t(p2), std::int64_t(p3) });
  const std::vector<double> points = pointsInCells(tetGrid(3), 2000, 0.0, 9);
  expectAgreesWithReference(flat, mortonSorted(points), "with a flat tet");

  Mesh three = tetGrid(2);
  const std::int64_t* shared = three.cellPoints(0);
  const std::int64_t extra = std::int64_t(three.addPoint(0.1, 0.1, 0.9));
  three.addCell({ shared[0], shared[1], shared[3], extra }); // a third cell on face 0 of cell 0
  const HostLocator nonManifold(three, 1);
  for (int f = 0; f < 4; ++f)
    if (HostLocatorInspection::neighbour(nonManifold, 0, f) == std::int64_t(three.cellCount() - 1))
      ADD_FAILURE() << "a face of three cells is not a shared face";
  expectAgreesWithReference(
    three, mortonSorted(pointsInCells(three, 2000, 0.0, 10)), "a face of three cells", 0, nullptr, true);

  // Far from the origin (cells of 1e-2 at 1e7): every corner of every cell is inside, as in the mesh at 0.
  Mesh far = mixedMesh(4);
  for (double& x : far.points)
    x = 1e7 + 4e-2 * x;
  std::vector<double> corners;
  for (std::size_t c = 0; c < far.cellCount(); ++c)
    for (std::int64_t i = 0; i < far.cellSize(c); ++i)
      corners.insert(corners.end(), &far.points[3 * far.cellPoints(c)[i]], &far.points[3 * far.cellPoints(c)[i]] + 3);
  std::vector<std::int64_t> found(corners.size() / 3);
  HostLocator(far).locate(corners.data(), found.size(), found.data(), nullptr);
  EXPECT_EQ(std::count(found.begin(), found.end(), -1), 0) << "corners of cells at 1e7 found outside";

  Mesh mirrored = hexGrid(4, 4, 4, 0.6);
  for (std::size_t i = 0; i < mirrored.pointCount(); ++i)
    mirrored.points[3 * i] = -mirrored.points[3 * i];
  expectAgreesWithReference(mirrored, mortonSorted(pointsInCells(mirrored, 5000, 0.0, 11)), "inverted hexes");
}

} // namespace

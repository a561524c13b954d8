// The CPU reference is the ground truth for the GPU kernels, so these tests pin it to VTK 9.2 itself
// (values below were produced by VTK's own cells) and check its own consistency.
#include "Data/Procedural/ProceduralMeshes.h"
#include "Kernels/reference/CpuReference.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace
{

using namespace rqv;
using namespace rqv::reference;

const CellType kAllTypes[] = { CellType::Tetra, CellType::Pyramid, CellType::Wedge, CellType::Hexahedron };

int vertexCount(CellType type) { return static_cast<int>(type); }

Mesh meshOf(std::initializer_list<std::array<double, 3>> points)
{
  Mesh mesh;
  std::vector<std::int64_t> ids;
  for (const auto& p : points)
    ids.push_back(static_cast<std::int64_t>(mesh.addPoint(p[0], p[1], p[2])));
  mesh.addCell(ids.data(), ids.size());
  return mesh;
}

Mesh unitCube()
{
  return meshOf({ { 0, 0, 0 }, { 1, 0, 0 }, { 1, 1, 0 }, { 0, 1, 0 }, { 0, 0, 1 }, { 1, 0, 1 }, { 1, 1, 1 }, { 0, 1, 1 } });
}

// ---- Shape functions ----

TEST(ShapeFunctions, PartitionUnityAndDerivativesMatchFiniteDifferences)
{
  std::mt19937_64 random(5);
  std::uniform_real_distribution<double> pcoord(-0.2, 1.2);
  for (CellType type : kAllTypes)
    for (int trial = 0; trial < 100; ++trial)
    {
      const double pc[3] = { pcoord(random), pcoord(random), pcoord(random) };
      double w[8], d[3][8];
      shapeFunctions(type, pc, w);
      shapeDerivatives(type, pc, d);
      double sum = 0, derivativeSums[3] = { 0, 0, 0 };
      for (int i = 0; i < vertexCount(type); ++i)
      {
        sum += w[i];
        for (int a = 0; a < 3; ++a)
          derivativeSums[a] += d[a][i];
      }
      EXPECT_NEAR(sum, 1.0, 1e-14) << cellTypeName(type);
      for (int a = 0; a < 3; ++a)
      {
        EXPECT_NEAR(derivativeSums[a], 0.0, 1e-14) << cellTypeName(type);
        const double h = 1e-6;
        double plus[3] = { pc[0], pc[1], pc[2] }, minus[3] = { pc[0], pc[1], pc[2] };
        plus[a] += h;
        minus[a] -= h;
        double wp[8], wm[8];
        shapeFunctions(type, plus, wp);
        shapeFunctions(type, minus, wm);
        for (int i = 0; i < vertexCount(type); ++i)
          EXPECT_NEAR((wp[i] - wm[i]) / (2 * h), d[a][i], 1e-8) << cellTypeName(type) << " vertex " << i;
      }
    }
}

TEST(ShapeFunctions, InterpolateCorners)
{
  for (CellType type : kAllTypes)
    for (int v = 0; v < vertexCount(type); ++v)
    {
      double pc[3], w[8];
      parametricVertex(type, v, pc);
      shapeFunctions(type, pc, w);
      for (int i = 0; i < vertexCount(type); ++i)
        EXPECT_DOUBLE_EQ(w[i], i == v ? 1.0 : 0.0) << cellTypeName(type) << " corner " << v << " weight " << i;
      EXPECT_NEAR(parametricMargin(type, pc), 0.0, 1e-15) << "corners lie on the domain boundary";
    }
}

TEST(ShapeFunctions, ParametricCentresMatchVtk)
{
  // vtkCell::GetParametricCenter in VTK 9.2.
  const double expected[4][3] = { { 0.25, 0.25, 0.25 }, { 0.4, 0.4, 0.2 }, { 1.0 / 3, 1.0 / 3, 0.5 }, { 0.5, 0.5, 0.5 } };
  for (int t = 0; t < 4; ++t)
  {
    double pc[3];
    parametricCenter(kAllTypes[t], pc);
    for (int a = 0; a < 3; ++a)
      EXPECT_NEAR(pc[a], expected[t][a], 1e-15);
    EXPECT_GT(parametricMargin(kAllTypes[t], pc), 0.15);
  }
}

TEST(ShapeFunctions, MarginFollowsEachDomain)
{
  const double a[3] = { 0.2, 0.3, 0.4 };
  EXPECT_NEAR(parametricMargin(CellType::Tetra, a), 0.1, 1e-15);      // 1 - r - s - t
  EXPECT_NEAR(parametricMargin(CellType::Wedge, a), 0.2, 1e-15);      // r
  EXPECT_NEAR(parametricMargin(CellType::Pyramid, a), 0.2, 1e-15);    // r
  EXPECT_NEAR(parametricMargin(CellType::Hexahedron, a), 0.2, 1e-15); // r
  const double b[3] = { 0.5, 0.6, 0.5 };
  EXPECT_NEAR(parametricMargin(CellType::Wedge, b), -0.1, 1e-15);     // 1 - r - s
  EXPECT_NEAR(parametricMargin(CellType::Hexahedron, b), 0.4, 1e-15); // 1 - s
}

// ---- Pinned to VTK ----

struct VtkSample
{
  double x[3];
  int inside; // vtkCell::EvaluatePosition's return
  double pcoords[3];
  double weights[8];
};

struct VtkCase
{
  CellType type;
  std::vector<std::array<double, 3>> points;
  std::vector<VtkSample> samples;
};

// Produced with VTK 9.2 (ParaView's Python): x = EvaluateLocation(p0), then EvaluatePosition(x) gave
// inside, pcoords and weights. VTK's Newton stops at a 1e-3 step, so its pcoords carry errors up to
// ~4e-10; ours are tighter, hence the tolerance.
std::vector<VtkCase> vtkCases()
{
  return {
    { CellType::Hexahedron,
      { { 0, 0, 0 }, { 2, 0.3, 0.1 }, { 2.4, 1.9, -0.2 }, { 0.2, 1.5, 0.3 }, { 0.1, 0.2, 1.4 }, { 1.8, 0.1, 1.7 },
        { 2.6, 2.2, 1.9 }, { 0.3, 1.8, 1.2 } },
      {
        { { 0.49759999999999993, 0.58560000000000001, 0.61399999999999988 }, 1,
          { 0.20000000000991616, 0.30000000001037141, 0.39999999998764973 },
          { 0.33599999999777308, 0.084000000004649245, 0.036000000003770495, 0.14400000000615742, 0.22399999998698847,
            0.056000000000217778, 0.024000000001278637, 0.095999999999164851 } },
        { { 1.3602000000000001, 0.32920000000000005, 1.4620000000000002 }, 1,
          { 0.70000000000000018, 0.1000000000000002, 0.90000000000000036 },
          { 0.026999999999999885, 0.062999999999999778, 0.0069999999999999915, 0.0029999999999999936, 0.24299999999999991,
            0.56700000000000028, 0.063000000000000167, 0.027000000000000048 } },
        { { 1.175, 1, 0.79999999999999993 }, 1, { 0.5, 0.5, 0.5 },
          { 0.125, 0.125, 0.125, 0.125, 0.125, 0.125, 0.125, 0.125 } },
        { { 2.8150000000000004, 1.2, 0.91999999999999982 }, 0, { 1.3000000000000003, 0.49999999999999994, 0.49999999999999994 },
          { -0.075000000000000067, 0.32500000000000007, 0.32500000000000001, -0.075000000000000053, -0.075000000000000053,
            0.32500000000000001, 0.32499999999999996, -0.075000000000000039 } },
      } },
    // VTK's valid wedge orientation: triangle 0,1,2 clockwise seen from 3,4,5.
    { CellType::Wedge,
      { { 0, 0, 0 }, { 0.2, 1.6, 0.1 }, { 1.8, 0.3, -0.1 }, { 0.3, 0.2, 1.3 }, { 0.1, 1.9, 1.6 }, { 2.1, 0.5, 1.2 } },
      {
        { { 0.66800000000000004, 0.49800000000000005, 0.52600000000000002 }, 1,
          { 0.20000000000007159, 0.29999999999980725, 0.40000000000009645 },
          { 0.30000000000002447, 0.12000000000002366, 0.17999999999985541, 0.20000000000009671, 0.080000000000047922,
            0.11999999999995184 } },
        { { 0.34800000000000003, 1.198, 1.1860000000000002 }, 1,
          { 0.60000000000005627, 0.099999999999848335, 0.80000000000007598 },
          { 0.059999999999996285, 0.11999999999996566, 0.019999999999962069, 0.24000000000009913, 0.48000000000009058,
            0.079999999999886273 } },
        { { 1.3189999999999997, 0.40149999999999997, 0.13800000000000001 }, 1,
          { 0.10000000003747987, 0.69999999989900941, 0.1500000000505492 },
          { 0.17000000004387425, 0.085000000026802969, 0.5949999998787735, 0.030000000019636444, 0.0150000000106769,
            0.10500000002023585 } },
        { { 1.23, 1.4349999999999996, 0.72999999999999998 }, 0, { 0.69999999999999973, 0.59999999999999998, 0.5 },
          { -0.14999999999999986, 0.34999999999999987, 0.29999999999999999, -0.14999999999999986, 0.34999999999999987,
            0.29999999999999999 } },
      } },
    { CellType::Pyramid,
      { { 0, 0, 0 }, { 1.7, 0.2, 0.1 }, { 1.9, 1.8, -0.1 }, { -0.1, 1.5, 0.2 }, { 1.2, 0.4, 1.5 } },
      {
        { { 0.67679999999999996, 0.45760000000000001, 0.63360000000000005 }, 1,
          { 0.20000000044569885, 0.30000000005331723, 0.39999999997904706 },
          { 0.33599999979894785, 0.084000000183728857, 0.036000000087881033, 0.14399999995039517, 0.39999999997904706 } },
        { { 1.4196, 1.0371999999999999, 0.15720000000000003 }, 1,
          { 0.80000000013210815, 0.59999999999619391, 0.099999999949594479 },
          { 0.071999999957158597, 0.28800000006642906, 0.43200000009279266, 0.10799999993402516, 0.099999999949594479 } },
        { { 1.0980000000000001, 0.40300000000000002, 1.0649999999999997 }, 1,
          { 0.50000000000089628, 0.20000000000023629, 0.69999999999980644 },
          { 0.11999999999982686, 0.12000000000025708, 0.030000000000108579, 0.030000000000001022, 0.69999999999980644 } },
        { { 0.81000000000000005, 0.96999999999999997, -0.24000000000000005 }, 0,
          { 0.4999999999724245, 0.50000000000506106, -0.19999999998067469 },
          { 0.30000000000867733, 0.29999999997558674, 0.29999999998166005, 0.30000000001475063, -0.19999999998067469 } },
      } },
    { CellType::Tetra,
      { { 0.1, 0.2, 0 }, { 1.5, 0.1, 0.3 }, { 0.4, 1.7, -0.2 }, { 0.6, 0.5, 1.4 } },
      {
        { { 0.67000000000000004, 0.75, 0.55999999999999994 }, 1,
          { 0.20000000000000009, 0.29999999999999999, 0.40000000000000002 },
          { 0.099999999999999922, 0.20000000000000009, 0.29999999999999999, 0.40000000000000002 } },
        { { 0.32000000000000001, 0.37000000000000005, 0.14999999999999997 }, 1,
          { 0.10000000000000001, 0.10000000000000003, 0.10000000000000001 },
          { 0.70000000000000007, 0.10000000000000001, 0.10000000000000003, 0.10000000000000001 } },
        { { 1.0249999999999999, 0.45500000000000007, 0.20999999999999996 }, 1,
          { 0.60000000000000009, 0.20000000000000009, 0.049999999999999968 },
          { 0.14999999999999986, 0.60000000000000009, 0.20000000000000009, 0.049999999999999968 } },
        { { 1.0999999999999999, 0.98999999999999999, 0.46999999999999997 }, 0, { 0.49999999999999994, 0.5, 0.30000000000000004 },
          { -0.30000000000000004, 0.49999999999999994, 0.5, 0.30000000000000004 } },
      } },
  };
}

TEST(VtkConvention, PinnedPcoordsAndWeights)
{
  for (const VtkCase& vtkCase : vtkCases())
  {
    Mesh mesh;
    std::vector<std::int64_t> ids;
    for (const auto& p : vtkCase.points)
      ids.push_back(static_cast<std::int64_t>(mesh.addPoint(p[0], p[1], p[2])));
    mesh.addCell(ids.data(), ids.size());
    ASSERT_EQ(mesh.cellType(0), vtkCase.type);
    EXPECT_GT(cellVolume(mesh, 0), 0) << cellTypeName(vtkCase.type) << ": VTK-valid cells have positive volume";
    EXPECT_GT(minCornerJacobian(mesh, 0), 0) << cellTypeName(vtkCase.type);
    for (const VtkSample& sample : vtkCase.samples)
    {
      // The forward map at VTK's pcoords reproduces VTK's weights: pins shapeFunctions exactly.
      double w[8];
      shapeFunctions(vtkCase.type, sample.pcoords, w);
      for (int i = 0; i < vertexCount(vtkCase.type); ++i)
        EXPECT_NEAR(w[i], sample.weights[i], 1e-15) << cellTypeName(vtkCase.type);

      // The inversion agrees with VTK's (to VTK's own convergence).
      CellLocation loc;
      const bool inside = evaluatePosition(mesh, 0, sample.x, loc);
      EXPECT_EQ(inside, sample.inside == 1) << cellTypeName(vtkCase.type);
      EXPECT_EQ(loc.cell, inside ? 0 : -1);
      for (int a = 0; a < 3; ++a)
        EXPECT_NEAR(loc.pcoords[a], sample.pcoords[a], 1e-8) << cellTypeName(vtkCase.type) << " pcoord " << a;
      for (int i = 0; i < vertexCount(vtkCase.type); ++i)
        EXPECT_NEAR(loc.weights[i], sample.weights[i], 1e-8) << cellTypeName(vtkCase.type) << " weight " << i;
      EXPECT_EQ(loc.margin > 0, sample.inside == 1);
    }
  }
}

TEST(VtkConvention, FaceTablesAreOutwardForPositiveCells)
{
  // Each face's normal (right-hand rule) must point away from the cell's vertex mean.
  for (CellType type : kAllTypes)
  {
    const Mesh mesh = procedural::singleCell(type);
    const double* p = mesh.points.data();
    double centre[3] = { 0, 0, 0 };
    for (int i = 0; i < vertexCount(type); ++i)
      for (int a = 0; a < 3; ++a)
        centre[a] += p[3 * i + a] / vertexCount(type);
    const FaceTable& faces = faceTable(type);
    for (int f = 0; f < faces.faceCount; ++f)
    {
      const int* v = faces.vertex[f];
      const double* a = p + 3 * v[0];
      const double* b = p + 3 * v[1];
      const double* c = p + 3 * v[faces.faceSize[f] - 1];
      const double u[3] = { b[0] - a[0], b[1] - a[1], b[2] - a[2] };
      const double w[3] = { c[0] - a[0], c[1] - a[1], c[2] - a[2] };
      const double n[3] = { u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0] };
      const double out[3] = { a[0] - centre[0], a[1] - centre[1], a[2] - centre[2] };
      // (v1 - v0) x (v_last - v0): the face normal at corner 0, triangle or quad.
      EXPECT_GT(n[0] * out[0] + n[1] * out[1] + n[2] * out[2], 0) << cellTypeName(type) << " face " << f;
    }
  }
}

// ---- evaluatePosition ----

TEST(EvaluatePosition, RoundTripEveryCellType)
{
  std::mt19937_64 random(9);
  for (CellType type : kAllTypes)
  {
    const Mesh mesh = procedural::singleCell(type);
    std::vector<std::int64_t> cells;
    std::vector<double> pcoords;
    const std::vector<double> points = procedural::pointsInCells(mesh, 500, 0.001, 17, &cells, &pcoords);
    for (std::size_t q = 0; q < cells.size(); ++q)
    {
      CellLocation loc;
      ASSERT_TRUE(evaluatePosition(mesh, 0, &points[3 * q], loc)) << cellTypeName(type);
      for (int a = 0; a < 3; ++a)
        EXPECT_NEAR(loc.pcoords[a], pcoords[3 * q + a], 1e-9) << cellTypeName(type);
      EXPECT_GE(loc.margin, 0.001 - 1e-9);
    }
  }
}

TEST(EvaluatePosition, OutsidePointsGiveMinusOne)
{
  // Just past each of the domain's constraints (margin -0.05), and far away.
  const std::vector<std::vector<std::array<double, 3>>> outside = {
    { { -0.05, 0.2, 0.2 }, { 0.2, -0.05, 0.2 }, { 0.2, 0.2, -0.05 }, { 0.4, 0.4, 0.25 }, { 10, -7, 3 } },
    { { -0.05, 0.4, 0.2 }, { 1.05, 0.4, 0.2 }, { 0.4, -0.05, 0.2 }, { 0.4, 1.05, 0.2 }, { 0.4, 0.4, -0.05 }, { 10, -7, 3 } },
    { { -0.05, 0.3, 0.5 }, { 0.3, -0.05, 0.5 }, { 0.55, 0.5, 0.5 }, { 0.3, 0.3, -0.05 }, { 0.3, 0.3, 1.05 }, { 10, -7, 3 } },
    { { -0.05, 0.5, 0.5 }, { 1.05, 0.5, 0.5 }, { 0.5, -0.05, 0.5 }, { 0.5, 1.05, 0.5 }, { 0.5, 0.5, -0.05 },
      { 0.5, 0.5, 1.05 }, { 10, -7, 3 } },
  };
  for (int t = 0; t < 4; ++t)
  {
    const CellType type = kAllTypes[t];
    const Mesh mesh = procedural::singleCell(type);
    for (const auto& pc : outside[t])
    {
      double x[3];
      evaluateLocation(mesh, 0, pc.data(), x);
      CellLocation loc;
      EXPECT_FALSE(evaluatePosition(mesh, 0, x, loc)) << cellTypeName(type) << " at " << pc[0] << " " << pc[1] << " " << pc[2];
      EXPECT_EQ(loc.cell, -1);
      EXPECT_LT(loc.margin, -0.01);
      if (std::isfinite(loc.margin) && pc[0] < 5)
      {
        EXPECT_NEAR(loc.margin, -0.05, 1e-9) << "the exact preimage was found";
      }
    }
  }
}

TEST(EvaluatePosition, ToleranceIsTheNamedConstant)
{
  const Mesh mesh = unitCube();
  const double justInside[3] = { 0.5, 0.5, -0.5 * kInsideTolerance };
  const double justOutside[3] = { 0.5, 0.5, -2 * kInsideTolerance };
  CellLocation loc;
  EXPECT_TRUE(evaluatePosition(mesh, 0, justInside, loc));
  EXPECT_FALSE(evaluatePosition(mesh, 0, justOutside, loc));
}

TEST(EvaluatePosition, TetsOfEitherOrientation)
{
  const Mesh positive = meshOf({ { 0, 0, 0 }, { 1, 0, 0 }, { 0, 1, 0 }, { 0, 0, 1 } });
  const Mesh negative = meshOf({ { 0, 0, 0 }, { 0, 1, 0 }, { 1, 0, 0 }, { 0, 0, 1 } });
  EXPECT_GT(cellVolume(positive, 0), 0);
  EXPECT_LT(cellVolume(negative, 0), 0);
  const double p[3] = { 0.2, 0.3, 0.1 };
  CellLocation a, b;
  ASSERT_TRUE(evaluatePosition(positive, 0, p, a));
  ASSERT_TRUE(evaluatePosition(negative, 0, p, b));
  EXPECT_NEAR(a.pcoords[0], 0.2, 1e-15);
  EXPECT_NEAR(a.pcoords[1], 0.3, 1e-15);
  EXPECT_NEAR(b.pcoords[0], 0.3, 1e-15); // r runs along edge 0-1, now the y axis
  EXPECT_NEAR(b.pcoords[1], 0.2, 1e-15);
  EXPECT_NEAR(a.margin, 0.1, 1e-15);
  EXPECT_NEAR(b.margin, 0.1, 1e-15);
}

TEST(EvaluatePosition, InvertedHexStillInverts)
{
  // Mirrored (negative Jacobian) hexes are located too: Newton does not care about the sign.
  const Mesh mesh = meshOf({ { 0, 0, 0 }, { 0, 1, 0 }, { 1, 1, 0 }, { 1, 0, 0 }, { 0, 0, 1 }, { 0, 1, 1 }, { 1, 1, 1 }, { 1, 0, 1 } });
  EXPECT_LT(cellVolume(mesh, 0), 0);
  EXPECT_LT(minCornerJacobian(mesh, 0), 0);
  const double p[3] = { 0.3, 0.6, 0.2 };
  CellLocation loc;
  ASSERT_TRUE(evaluatePosition(mesh, 0, p, loc));
  EXPECT_NEAR(loc.pcoords[0], 0.6, 1e-12);
  EXPECT_NEAR(loc.pcoords[1], 0.3, 1e-12);
  EXPECT_NEAR(loc.pcoords[2], 0.2, 1e-12);
}

TEST(EvaluatePosition, DegenerateCellsGiveFalseWithoutHanging)
{
  const auto start = std::chrono::steady_clock::now();
  const std::vector<Mesh> degenerate = {
    meshOf({ { 0, 0, 0 }, { 1, 0, 0 }, { 0, 1, 0 }, { 1, 1, 0 } }),                                  // flat tet
    meshOf({ { 0, 0, 0 }, { 1, 0, 0 }, { 1, 1, 0 }, { 0, 1, 0 }, { 0.5, 0.5, 0 } }),                  // apex in base
    meshOf({ { 0, 0, 0 }, { 0, 1, 0 }, { 1, 0, 0 }, { 0, 0, 0 }, { 0, 1, 0 }, { 1, 0, 0 } }),         // no height
    meshOf({ { 0, 0, 0 }, { 1, 0, 0 }, { 1, 1, 0 }, { 0, 1, 0 }, { 0, 0, 0 }, { 1, 0, 0 }, { 1, 1, 0 }, { 0, 1, 0 } }),
    meshOf({ { 1, 1, 1 }, { 1, 1, 1 }, { 1, 1, 1 }, { 1, 1, 1 }, { 1, 1, 1 }, { 1, 1, 1 }, { 1, 1, 1 }, { 1, 1, 1 } }),
    meshOf({ { 0, 0, 0 }, { 1, 0, 0 }, { 2, 0, 0 }, { 3, 0, 0 }, { 4, 0, 0 }, { 5, 0, 0 }, { 6, 0, 0 }, { 7, 0, 0 } }), // a line
  };
  for (const Mesh& mesh : degenerate)
    for (const auto& p : std::vector<std::array<double, 3>>{ { 0.5, 0.5, 0 }, { 0.3, 0.2, 0 }, { 1, 1, 1 }, { 2, 0, 0 } })
    {
      CellLocation loc;
      EXPECT_FALSE(evaluatePosition(mesh, 0, p.data(), loc)) << cellTypeName(mesh.cellType(0));
      EXPECT_EQ(loc.cell, -1);
    }
  // Nor does a NaN query point.
  const Mesh cube = unitCube();
  const double nanPoint[3] = { std::numeric_limits<double>::quiet_NaN(), 0.5, 0.5 };
  CellLocation loc;
  EXPECT_FALSE(evaluatePosition(cube, 0, nanPoint, loc));
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 1.0);
}

TEST(EvaluatePosition, PyramidApexAndItsNeighbourhood)
{
  const Mesh mesh = procedural::singleCell(CellType::Pyramid);
  const double* apex = mesh.points.data() + 3 * 4;
  CellLocation loc;
  ASSERT_TRUE(evaluatePosition(mesh, 0, apex, loc));
  EXPECT_EQ(loc.pcoords[2], 1.0);
  EXPECT_EQ(loc.weights[4], 1.0);
  // Very close to the apex r and s are ill-conditioned, but the point and its weights are not.
  for (double depth : { 1e-3, 1e-5, 1e-7 })
  {
    const double pc[3] = { 0.3, 0.6, 1 - depth };
    double x[3];
    evaluateLocation(mesh, 0, pc, x);
    ASSERT_TRUE(evaluatePosition(mesh, 0, x, loc)) << depth;
    EXPECT_NEAR(loc.pcoords[2], 1 - depth, 1e-12);
    double back[3];
    evaluateLocation(mesh, 0, loc.pcoords, back);
    for (int a = 0; a < 3; ++a)
      EXPECT_NEAR(back[a], x[a], 1e-13);
  }
}

TEST(EvaluatePosition, StronglyWarpedHexes)
{
  // Far from a parallelepiped: the top face is turned by 80 degrees and shrunk.
  const double c = std::cos(1.4), s = std::sin(1.4);
  Mesh mesh;
  const double base[4][2] = { { -1, -1 }, { 1, -1 }, { 1, 1 }, { -1, 1 } };
  for (int k = 0; k < 2; ++k)
    for (const auto& b : base)
    {
      const double scale = k == 0 ? 1.0 : 0.6;
      const double x = k == 0 ? b[0] : c * b[0] - s * b[1];
      const double y = k == 0 ? b[1] : s * b[0] + c * b[1];
      mesh.addPoint(scale * x, scale * y, k * 1.5);
    }
  mesh.addCell({ 0, 1, 2, 3, 4, 5, 6, 7 });
  ASSERT_GT(minCornerJacobian(mesh, 0), 0);
  std::vector<double> pcoords;
  const std::vector<double> points = procedural::pointsInCells(mesh, 1000, 0.0, 3, nullptr, &pcoords);
  for (std::size_t q = 0; q < pcoords.size() / 3; ++q)
  {
    CellLocation loc;
    ASSERT_TRUE(evaluatePosition(mesh, 0, &points[3 * q], loc));
    for (int a = 0; a < 3; ++a)
      EXPECT_NEAR(loc.pcoords[a], pcoords[3 * q + a], 1e-9);
  }
}

// ---- Volumes and edges ----

// Exact volume of a cell's parametric map: 2x2x2 Gauss of det(J) (exact for these polynomials).
double gaussVolume(const Mesh& mesh, std::size_t cell)
{
  const CellType type = mesh.cellType(cell);
  const double g[2] = { 0.5 - 0.5 / std::sqrt(3.0), 0.5 + 0.5 / std::sqrt(3.0) };
  double volume = 0;
  for (double r : g)
    for (double s : g)
      for (double t : g)
      {
        // Tets and wedges: collapse the cube onto the simplex (r, s) -> (r, s (1 - r)) with Jacobian (1 - r).
        double pc[3] = { r, s, t }, jacobian = 1;
        if (type == CellType::Tetra)
        {
          pc[0] = r;
          pc[1] = s * (1 - r);
          pc[2] = t * (1 - r) * (1 - s);
          jacobian = (1 - r) * (1 - r) * (1 - s);
        }
        else if (type == CellType::Wedge)
        {
          pc[1] = s * (1 - r);
          jacobian = 1 - r;
        }
        double d[3][8], col[3][3] = {};
        shapeDerivatives(type, pc, d);
        for (int i = 0; i < vertexCount(type); ++i)
          for (int a = 0; a < 3; ++a)
            for (int k = 0; k < 3; ++k)
              col[a][k] += d[a][i] * mesh.points[3 * mesh.cellPoints(cell)[i] + k];
        const double det = col[0][0] * (col[1][1] * col[2][2] - col[1][2] * col[2][1]) -
          col[0][1] * (col[1][0] * col[2][2] - col[1][2] * col[2][0]) +
          col[0][2] * (col[1][0] * col[2][1] - col[1][1] * col[2][0]);
        volume += det * jacobian / 8;
      }
  return volume;
}

TEST(CellVolume, MatchesTheParametricMapExactly)
{
  EXPECT_NEAR(cellVolume(unitCube(), 0), 1.0, 1e-15);
  EXPECT_NEAR(cellVolume(meshOf({ { 0, 0, 0 }, { 1, 0, 0 }, { 0, 1, 0 }, { 0, 0, 1 } }), 0), 1.0 / 6, 1e-15);
  const Mesh wedge = meshOf({ { 0, 0, 0 }, { 0, 1, 0 }, { 1, 0, 0 }, { 0, 0, 1 }, { 0, 1, 1 }, { 1, 0, 1 } });
  EXPECT_NEAR(cellVolume(wedge, 0), 0.5, 1e-15);
  EXPECT_NEAR(gaussVolume(wedge, 0), -0.5, 1e-15) << "VTK's valid wedge has a negative parametric Jacobian";
  for (CellType type : kAllTypes)
  {
    const Mesh mesh = procedural::singleCell(type);
    const double expected = type == CellType::Wedge ? -gaussVolume(mesh, 0) : gaussVolume(mesh, 0);
    EXPECT_NEAR(cellVolume(mesh, 0), expected, 1e-14) << cellTypeName(type);
    EXPECT_GT(cellVolume(mesh, 0), 0.15) << cellTypeName(type);
  }
  // Non-planar faces: still exact for the trilinear hex.
  const Mesh twisted = procedural::hexGrid(2, 2, 2, 1.0, 0.25, 4);
  for (std::size_t c = 0; c < twisted.cellCount(); ++c)
    EXPECT_NEAR(cellVolume(twisted, c), gaussVolume(twisted, c), 1e-14);
}

TEST(CellVolume, LongestEdgeAndCornerJacobians)
{
  EXPECT_DOUBLE_EQ(longestEdge(unitCube(), 0), 1.0);
  EXPECT_NEAR(minCornerJacobian(unitCube(), 0), 1.0, 1e-15);
  const Mesh tet = meshOf({ { 0, 0, 0 }, { 2, 0, 0 }, { 0, 1, 0 }, { 0, 0, 1 } });
  EXPECT_DOUBLE_EQ(longestEdge(tet, 0), std::sqrt(5.0));
  for (CellType type : kAllTypes)
    EXPECT_GT(minCornerJacobian(procedural::singleCell(type), 0), 0.25) << cellTypeName(type) << " (edges up to sqrt 2)";
}

// ---- ReferenceLocator ----

TEST(ReferenceLocator, RoundTripAndOutside)
{
  Mesh mesh = procedural::tetGrid(5, 0.2, 3);
  procedural::addPointField(mesh, [](double x, double y, double z) { return 2 * x - 3 * y + 0.5 * z + 1; });
  const ReferenceLocator locator(mesh);
  std::vector<std::int64_t> cells;
  std::vector<double> pcoords;
  const std::vector<double> points = procedural::pointsInCells(mesh, 2000, 0.01, 5, &cells, &pcoords);
  for (std::size_t q = 0; q < cells.size(); ++q)
  {
    const CellLocation loc = locator.locate(&points[3 * q]);
    ASSERT_EQ(loc.cell, cells[q]);
    for (int a = 0; a < 3; ++a)
      EXPECT_NEAR(loc.pcoords[a], pcoords[3 * q + a], 1e-9);
    const double* x = &points[3 * q];
    EXPECT_NEAR(locator.interpolate(loc), 2 * x[0] - 3 * x[1] + 0.5 * x[2] + 1, 1e-5) << "tets reproduce linear fields";
  }
  for (const auto& p : std::vector<std::array<double, 3>>{ { -0.01, 0.5, 0.5 }, { 0.5, 1.01, 0.5 }, { 3, 3, 3 }, { 0.5, 0.5, -1e-7 } })
  {
    const CellLocation loc = locator.locate(p.data());
    EXPECT_EQ(loc.cell, -1);
    EXPECT_EQ(locator.interpolate(loc), -std::numeric_limits<double>::infinity());
  }
  const double nanPoint[3] = { 0.5, std::numeric_limits<double>::quiet_NaN(), 0.5 };
  EXPECT_EQ(locator.locate(nanPoint).cell, -1);
}

TEST(ReferenceLocator, FloatBoxesCullNothingTheyShould)
{
  // The grid keeps its cell boxes in float, rounded outwards. Every point the reference finds cell by
  // cell is found through the grid too, at a scale where float rounds coarsely (1e7: an ulp of 1 against
  // cells of 0.2) and beyond float's range (1e39: infinite boxes), for each grid density.
  for (double scale : { 1.0, 1e7, 1e39 })
    for (double cellsPerBin : { 2.0, 8.0 })
    {
      Mesh mesh = procedural::tetGrid(5, 0.2, 3);
      for (double& v : mesh.points)
        v = v * (scale == 1e7 ? 1.0 : scale) + (scale == 1e7 ? 1e7 : 0.0);
      const ReferenceLocator locator(mesh, cellsPerBin);
      std::vector<std::int64_t> cells;
      const std::vector<double> points = procedural::pointsInCells(mesh, 500, 0.01, 7, &cells);
      for (std::size_t q = 0; q < cells.size(); ++q)
        ASSERT_EQ(locator.locate(&points[3 * q]).cell, cells[q]) << "scale " << scale << ", " << cellsPerBin << " cells a bin";
    }
}

TEST(ReferenceLocator, PrefersTheLargestMarginAndIsDeterministicOnSharedFaces)
{
  const Mesh mesh = procedural::hexGrid(2, 1, 1); // hexes 0 and 1 share the face x = 0.5
  const ReferenceLocator locator(mesh);
  const double onFace[3] = { 0.5, 0.3, 0.6 };
  const CellLocation first = locator.locate(onFace);
  ASSERT_GE(first.cell, 0);
  EXPECT_EQ(locator.locate(onFace).cell, first.cell);
  EXPECT_NEAR(first.margin, 0, 1e-12);
  // Within the tolerance of both cells, but deeper in cell 1.
  const double slightlyRight[3] = { 0.5 + 1e-11, 0.3, 0.6 };
  EXPECT_EQ(locator.locate(slightlyRight).cell, 1);
  const double slightlyLeft[3] = { 0.5 - 1e-11, 0.3, 0.6 };
  EXPECT_EQ(locator.locate(slightlyLeft).cell, 0);
  // A corner shared by all cells of a grid.
  const Mesh grid = procedural::tetGrid(2);
  const ReferenceLocator gridLocator(grid);
  const double centre[3] = { 0.5, 0.5, 0.5 };
  const CellLocation corner = gridLocator.locate(centre);
  EXPECT_GE(corner.cell, 0);
  EXPECT_EQ(gridLocator.locate(centre).cell, corner.cell);
}

TEST(ReferenceLocator, ThreadedBuildKeepsTheCellOrderOfOneThread)
{
  // Above 65,536 cells the grid is built in slices on threads. Its answer must still be that of scanning
  // every cell in ascending order (largest margin, ties to the first): on corners and faces many cells
  // tie, and only ascending bin lists give the first. Checked against that scan at corners, faces and
  // random points of 162,000 tets.
  const Mesh mesh = procedural::tetGrid(30, 0.2, 4);
  ASSERT_GT(mesh.cellCount(), 2u * 65536u);
  const ReferenceLocator locator(mesh);
  std::vector<double> points = procedural::pointsInCells(mesh, 10, 0.0, 8);
  for (std::size_t c = 0; c < mesh.cellCount(); c += mesh.cellCount() / 10)
  {
    const std::int64_t* ids = mesh.cellPoints(c);
    points.insert(points.end(), &mesh.points[3 * ids[0]], &mesh.points[3 * ids[0]] + 3); // a corner
    for (int a = 0; a < 3; ++a) // the centre of face (0, 1, 2)
      points.push_back((mesh.points[3 * ids[0] + a] + mesh.points[3 * ids[1] + a] + mesh.points[3 * ids[2] + a]) / 3);
  }
  for (std::size_t q = 0; q < points.size() / 3; ++q)
  {
    std::int64_t first = -1;
    double best = 0;
    for (std::size_t c = 0; c < mesh.cellCount(); ++c)
    {
      CellLocation candidate;
      if (evaluatePosition(mesh, c, &points[3 * q], candidate) && (first < 0 || candidate.margin > best))
        first = static_cast<std::int64_t>(c), best = candidate.margin;
    }
    EXPECT_EQ(locator.locate(&points[3 * q]).cell, first) << "point " << q;
  }
}

TEST(ReferenceLocator, InterpolatesPointAndCellScalars)
{
  Mesh mesh = procedural::hexGrid(3, 3, 3);
  const ReferenceLocator noScalars(mesh);
  const double p[3] = { 0.4, 0.5, 0.6 };
  EXPECT_TRUE(std::isnan(noScalars.interpolate(noScalars.locate(p))));

  procedural::addPointField(mesh, [](double x, double y, double z) { return x * y * z; });
  const ReferenceLocator points(mesh);
  EXPECT_NEAR(points.interpolate(points.locate(p)), 0.4 * 0.5 * 0.6, 1e-6) << "trilinear fields are exact on an axis-aligned grid";

  procedural::addCellField(mesh, [](double x, double y, double z) { return x + 10 * y + 100 * z; });
  const ReferenceLocator cells(mesh);
  const CellLocation loc = cells.locate(p);
  ASSERT_EQ(loc.cell, 1 + 3 * (1 + 3 * 1));
  EXPECT_NEAR(cells.interpolate(loc), 0.5 + 5 + 50, 1e-4) << "the cell centroid's value";
}

TEST(ReferenceLocator, BinsHoldAFewCells)
{
  const Mesh mesh = procedural::tetGrid(10);
  const ReferenceLocator locator(mesh);
  const int* resolution = locator.resolution();
  const double bins = static_cast<double>(resolution[0]) * resolution[1] * resolution[2];
  EXPECT_GT(bins, mesh.cellCount() / 4.0);
  EXPECT_LT(bins, mesh.cellCount() * 1.0);
}

TEST(ReferenceLocator, HundredThousandCellsAndQueries)
{
  const Mesh mesh = procedural::tetGrid(26, 0.2, 1); // 105,456 tets
  const auto start = std::chrono::steady_clock::now();
  const ReferenceLocator locator(mesh);
  std::vector<std::int64_t> cells;
  std::vector<double> inside = procedural::pointsInCells(mesh, 50000, 0.0, 2, &cells);
  const std::vector<double> box = procedural::randomPointsInBox(meshBounds(mesh), 50000, 3, 0.1);
  std::size_t found = 0;
  for (std::size_t q = 0; q < cells.size(); ++q)
    found += locator.locate(&inside[3 * q]).cell == cells[q];
  for (std::size_t q = 0; q < box.size() / 3; ++q)
    locator.locate(&box[3 * q]);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("build + 100k queries on %zu cells: %.3f s\n", mesh.cellCount(), seconds);
  // margin 0 samples may land exactly on a face, where a neighbour may win the tie.
  EXPECT_GT(found, cells.size() * 99 / 100);
  // The time is printed, not asserted (speed belongs in benchmarks; the bin count above bounds the work).
}

} // namespace

#include "StiffMeshes.h"

#include "Data/Procedural/ProceduralMeshes.h"
#include "KernelTestSupport.h"
#include "Kernels/CellTopology.h"
#include "Kernels/reference/CpuReference.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <random>
#include <sstream>
#include <stdexcept>

namespace rqv::stiff
{
namespace
{

constexpr double kInf = std::numeric_limits<double>::infinity();
// A non-finite point value decides the interpolated value where its weight exceeds this (weights nearer 0
// are float rounding: 0 * inf is NaN, a weight of -1e-8 turns +inf into -inf).
constexpr double kNonFiniteWeight = 1e-5;

using V = std::array<double, 3>;
V operator-(const V& a, const V& b) { return { a[0] - b[0], a[1] - b[1], a[2] - b[2] }; }
V operator+(const V& a, const V& b) { return { a[0] + b[0], a[1] + b[1], a[2] + b[2] }; }
V operator*(double s, const V& a) { return { s * a[0], s * a[1], s * a[2] }; }
double dot(const V& a, const V& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
V cross(const V& a, const V& b)
{
  return { a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0] };
}
double norm(const V& a) { return std::sqrt(dot(a, a)); }

V pointOf(const Mesh& m, std::int64_t id) { return { m.points[3 * id], m.points[3 * id + 1], m.points[3 * id + 2] }; }

class Rng
{
public:
  explicit Rng(unsigned seed) : engine_(seed) {}
  double uniform(double lo = 0, double hi = 1) { return std::uniform_real_distribution<double>(lo, hi)(engine_); }
  std::size_t index(std::size_t n) { return std::uniform_int_distribution<std::size_t>(0, n - 1)(engine_); }

private:
  std::mt19937_64 engine_;
};

void add(std::vector<double>& points, const V& p) { points.insert(points.end(), p.begin(), p.end()); }

V origin(const Mesh& m)
{
  const Bounds b = meshBounds(m);
  return { b.center(0), b.center(1), b.center(2) };
}

double largestRecentred(const Mesh& m)
{
  const V o = origin(m);
  double largest = 0;
  for (std::size_t i = 0; i < m.pointCount(); ++i)
    for (int a = 0; a < 3; ++a)
      largest = std::max(largest, std::abs(m.points[3 * i + a] - o[a]));
  return largest;
}

// A linear field over the mesh's box, values in about [-1, 1]: every cell type reproduces it exactly, so
// an interpolation error is a position error.
void addLinearField(Mesh& m)
{
  const Bounds b = meshBounds(m);
  const V o = origin(m);
  const double extent = std::max({ b.extent(0), b.extent(1), b.extent(2) });
  procedural::addPointField(m, [o, extent](double x, double y, double z) {
    return (1.0 * (x - o[0]) + 0.6 * (y - o[1]) + 0.3 * (z - o[2])) / (0.5 * extent);
  });
}

// ---- query points ----

std::vector<double> lattice(const V& lo, const V& hi, int steps)
{
  std::vector<double> points;
  for (int i = 0; i <= steps; ++i)
    for (int j = 0; j <= steps; ++j)
      for (int k = 0; k <= steps; ++k)
        add(points, { lo[0] + (hi[0] - lo[0]) * i / steps, lo[1] + (hi[1] - lo[1]) * j / steps,
                      lo[2] + (hi[2] - lo[2]) * k / steps });
  return points;
}

std::vector<double> boxLattice(const Mesh& m, int steps)
{
  const Bounds b = meshBounds(m);
  return lattice({ b.lo[0], b.lo[1], b.lo[2] }, { b.hi[0], b.hi[1], b.hi[2] }, steps);
}

// Vertices, points on edges (midpoint and a third) and on faces (centre and a random point: barycentric on
// triangles, bilinear on quads), each feature once, computed in double.
std::vector<double> featurePoints(const Mesh& m, unsigned seed)
{
  Rng rng(seed);
  std::vector<double> points;
  std::vector<bool> used(m.pointCount(), false);
  std::map<std::array<std::int64_t, 2>, int> edges;
  std::map<std::array<std::int64_t, 4>, int> faces;
  for (std::size_t c = 0; c < m.cellCount(); ++c)
  {
    const std::int64_t* ids = m.cellPoints(c);
    for (std::int64_t k = 0; k < m.cellSize(c); ++k)
      if (!used[ids[k]])
      {
        used[ids[k]] = true;
        add(points, pointOf(m, ids[k]));
      }
    const EdgeTable& et = edgeTable(m.cellType(c));
    for (int e = 0; e < et.edgeCount; ++e)
    {
      std::array<std::int64_t, 2> key{ ids[et.vertex[e][0]], ids[et.vertex[e][1]] };
      if (key[0] == key[1])
        continue;
      std::sort(key.begin(), key.end());
      if (!edges.emplace(key, 0).second)
        continue;
      const V a = pointOf(m, key[0]), b = pointOf(m, key[1]);
      add(points, 0.5 * (a + b));
      add(points, a + (1.0 / 3.0) * (b - a));
    }
    const FaceTable& ft = faceTable(m.cellType(c));
    for (int f = 0; f < ft.faceCount; ++f)
    {
      std::array<std::int64_t, 4> key{ -1, -1, -1, -1 };
      for (int k = 0; k < ft.faceSize[f]; ++k)
        key[k] = ids[ft.vertex[f][k]];
      const std::array<std::int64_t, 4> ordered = key;
      std::sort(key.begin(), key.begin() + ft.faceSize[f]);
      if (!faces.emplace(key, 0).second)
        continue;
      V centre{ 0, 0, 0 };
      for (int k = 0; k < ft.faceSize[f]; ++k)
        centre = centre + (1.0 / ft.faceSize[f]) * pointOf(m, ordered[k]);
      add(points, centre);
      if (ft.faceSize[f] == 3)
      {
        double u = rng.uniform(), v = rng.uniform();
        if (u + v > 1)
        {
          u = 1 - u;
          v = 1 - v;
        }
        const V a = pointOf(m, ordered[0]), b = pointOf(m, ordered[1]), d = pointOf(m, ordered[2]);
        add(points, a + u * (b - a) + v * (d - a));
      }
      else
      {
        const double u = rng.uniform(), v = rng.uniform();
        const V q0 = pointOf(m, ordered[0]), q1 = pointOf(m, ordered[1]), q2 = pointOf(m, ordered[2]),
                q3 = pointOf(m, ordered[3]);
        add(points, ((1 - u) * (1 - v)) * q0 + (u * (1 - v)) * q1 + (u * v) * q2 + ((1 - u) * v) * q3);
      }
    }
  }
  return points;
}

// Each point moved by `ulps` float ulps (of its recentred coordinate, the kernels' float) along one axis,
// both ways, the axis cycling over the points: "a few ulps either side" of every feature.
std::vector<double> ulpNeighbours(const Mesh& m, const std::vector<double>& points, int ulps)
{
  const V o = origin(m);
  std::vector<double> out;
  for (std::size_t i = 0; i < points.size() / 3; ++i)
  {
    const int axis = int(i % 3);
    for (float direction : { -std::numeric_limits<float>::infinity(), std::numeric_limits<float>::infinity() })
    {
      V p{ points[3 * i], points[3 * i + 1], points[3 * i + 2] };
      float x = static_cast<float>(p[axis] - o[axis]);
      for (int k = 0; k < ulps; ++k)
        x = std::nextafter(x, direction);
      p[axis] = o[axis] + double(x);
      add(out, p);
    }
  }
  return out;
}

// Boundary faces' centres pushed out along the outward normal (and in) by each distance, in units of the
// cell's longest edge.
std::vector<double> boundaryShell(const Mesh& m, std::initializer_list<double> distances)
{
  struct Face
  {
    std::size_t cell;
    int local;
    int count;
  };
  std::map<std::array<std::int64_t, 4>, Face> faces;
  for (std::size_t c = 0; c < m.cellCount(); ++c)
  {
    const FaceTable& ft = faceTable(m.cellType(c));
    for (int f = 0; f < ft.faceCount; ++f)
    {
      std::array<std::int64_t, 4> key{ -1, -1, -1, -1 };
      for (int k = 0; k < ft.faceSize[f]; ++k)
        key[k] = m.cellPoints(c)[ft.vertex[f][k]];
      std::sort(key.begin(), key.begin() + ft.faceSize[f]);
      auto [it, inserted] = faces.try_emplace(key, Face{ c, f, 0 });
      ++it->second.count;
    }
  }
  std::vector<double> out;
  for (const auto& [key, face] : faces)
  {
    if (face.count != 1)
      continue;
    const std::int64_t* ids = m.cellPoints(face.cell);
    const FaceTable& ft = faceTable(m.cellType(face.cell));
    const int size = ft.faceSize[face.local];
    V centre{ 0, 0, 0 }, cellCentre{ 0, 0, 0 };
    for (int k = 0; k < size; ++k)
      centre = centre + (1.0 / size) * pointOf(m, ids[ft.vertex[face.local][k]]);
    for (std::int64_t k = 0; k < m.cellSize(face.cell); ++k)
      cellCentre = cellCentre + (1.0 / double(m.cellSize(face.cell))) * pointOf(m, ids[k]);
    const V a = pointOf(m, ids[ft.vertex[face.local][0]]), b = pointOf(m, ids[ft.vertex[face.local][1]]),
            c = pointOf(m, ids[ft.vertex[face.local][2]]), d = pointOf(m, ids[ft.vertex[face.local][size - 1]]);
    V n = size == 3 ? cross(b - a, c - a) : cross(c - a, d - b);
    if (!(norm(n) > 0))
      continue;
    n = (1.0 / norm(n)) * n;
    if (dot(n, centre - cellCentre) < 0)
      n = -1.0 * n;
    const double length = reference::longestEdge(m, face.cell);
    for (double distance : distances)
    {
      add(out, centre + (distance * length) * n);
      add(out, centre + (-distance * length) * n);
    }
  }
  return out;
}

void append(std::vector<double>& to, const std::vector<double>& from) { to.insert(to.end(), from.begin(), from.end()); }

// The usual mix: features exactly and a few ulps either side, the boundary shell, random points inside
// cells and around the mesh.
std::vector<double> standardQueries(const Mesh& m, unsigned seed, std::size_t inside = 400, std::size_t around = 300)
{
  std::vector<double> points = featurePoints(m, seed);
  const std::vector<double> features = points;
  append(points, ulpNeighbours(m, features, 1));
  append(points, ulpNeighbours(m, features, 4));
  append(points, boundaryShell(m, { 1e-6, 1e-3 }));
  append(points, procedural::pointsInCells(m, inside, 0.0, seed + 1));
  append(points, procedural::randomPointsInBox(meshBounds(m), around, seed + 2, 0.1));
  return points;
}

// Keeps at most `limit` points, evenly strided, so that a large case stays quick.
std::vector<double> thin(const std::vector<double>& points, std::size_t limit)
{
  const std::size_t n = points.size() / 3;
  if (n <= limit)
    return points;
  std::vector<double> out;
  for (std::size_t k = 0; k < limit; ++k)
  {
    const std::size_t i = k * n / limit;
    out.insert(out.end(), &points[3 * i], &points[3 * i] + 3);
  }
  return out;
}

// ---- meshes ----

// n^3 cubes of [0,1]^3, each cut into six pyramids with their apex at the cube's centre.
Mesh pyramidCubes(int n, double apexHeight = 0.5)
{
  Mesh m;
  auto id = [n](int i, int j, int k) { return std::int64_t(i + (n + 1) * (j + (n + 1) * k)); };
  for (int k = 0; k <= n; ++k)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i)
        m.addPoint(double(i) / n, double(j) / n, double(k) / n);
  const FaceTable& hex = faceTable(CellType::Hexahedron);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
      {
        const std::int64_t c[8] = { id(i, j, k), id(i + 1, j, k), id(i + 1, j + 1, k), id(i, j + 1, k),
          id(i, j, k + 1), id(i + 1, j, k + 1), id(i + 1, j + 1, k + 1), id(i, j + 1, k + 1) };
        const std::int64_t apex = std::int64_t(m.addPoint((i + 0.5) / n, (j + 0.5) / n, (k + apexHeight) / n));
        for (int f = 0; f < 6; ++f)
        {
          // The cube's outward face (a, b, c, d) is the pyramid's face {0, 3, 2, 1}: base d, c, b, a.
          const std::int64_t* v = c;
          m.addCell({ v[hex.vertex[f][3]], v[hex.vertex[f][2]], v[hex.vertex[f][1]], v[hex.vertex[f][0]], apex });
        }
      }
  return m;
}

// Reverses a cell's orientation by a reflection of its point order.
void invertCell(Mesh& m, std::size_t cell)
{
  std::int64_t* ids = m.connectivity.data() + m.cellOffsets[cell];
  switch (m.cellType(cell))
  {
    case CellType::Tetra: std::swap(ids[1], ids[2]); break;
    case CellType::Pyramid: std::swap(ids[1], ids[3]); break;
    case CellType::Wedge:
      std::swap(ids[1], ids[2]);
      std::swap(ids[4], ids[5]);
      break;
    case CellType::Hexahedron:
      for (int k = 0; k < 4; ++k)
        std::swap(ids[k], ids[k + 4]);
      break;
  }
}

// The sandwich of a sliver: the quad a b c d (a, c at z = 0; b, d lifted by eps) is cut along a-c above
// and b-d below; the sliver a b c d fills the gap. Volume / longest edge^3 is eps / 8.5.
Mesh sliverSandwich(double eps)
{
  Mesh m;
  const auto a = std::int64_t(m.addPoint(0, 0, 0)), b = std::int64_t(m.addPoint(1, 0, eps)),
             c = std::int64_t(m.addPoint(1, 1, 0)), d = std::int64_t(m.addPoint(0, 1, eps));
  const auto top = std::int64_t(m.addPoint(0.5, 0.5, 0.7)), bottom = std::int64_t(m.addPoint(0.5, 0.5, -0.7));
  auto tet = [&](std::int64_t p, std::int64_t q, std::int64_t r, std::int64_t s) {
    m.addCell({ p, q, r, s });
    if (reference::cellVolume(m, m.cellCount() - 1) < 0)
      std::swap(m.connectivity[m.connectivity.size() - 3], m.connectivity[m.connectivity.size() - 2]);
  };
  // At the quad's centre the b-d diagonal lies eps above the a-c one: caps on b-d above, on a-c below.
  tet(a, b, d, top);
  tet(b, c, d, top);
  tet(a, b, c, bottom);
  tet(a, c, d, bottom);
  tet(a, b, c, d); // the sliver
  return m;
}

// Tet grid scaled per axis: needles (thin across x, y) or pancakes (thin along z).
Mesh scaled(Mesh m, double sx, double sy, double sz)
{
  for (std::size_t i = 0; i < m.pointCount(); ++i)
  {
    m.points[3 * i] *= sx;
    m.points[3 * i + 1] *= sy;
    m.points[3 * i + 2] *= sz;
  }
  return m;
}

Mesh offsetAndScale(Mesh m, double scale, double offset)
{
  for (double& x : m.points)
    x = offset + scale * x;
  return m;
}

// A hex grid whose interior horizontal levels are shifted up and down alternately (checkerboard) by
// delta times the spacing: each interior horizontal quad has warp sqrt(2) delta; vertical faces stay planar.
Mesh checkerHexes(int n, double warp)
{
  const double delta = warp / std::sqrt(2.0);
  Mesh m = procedural::hexGrid(n, n, n);
  for (std::size_t p = 0; p < m.pointCount(); ++p)
  {
    const int i = int(std::lround(m.points[3 * p] * n)), j = int(std::lround(m.points[3 * p + 1] * n));
    const int k = int(std::lround(m.points[3 * p + 2] * n));
    if (k > 0 && k < n)
      m.points[3 * p + 2] += ((i + j) % 2 == 0 ? delta : -delta) / n;
  }
  return m;
}

// Reservoir-style pinch-out: a 4 x 3 x 2 hex grid whose middle level collapses onto the bottom on the pillars
// x = 0 and x = 1/4, by repeating the bottom point's id: the first column of the lower layer has zero
// thickness (no volume), the second is wedge-shaped (two vertical edges collapsed).
Mesh pinchedHexes()
{
  const int nx = 4, ny = 3, nz = 2;
  Mesh m = procedural::hexGrid(nx, ny, nz);
  auto id = [&](int i, int j, int k) { return std::int64_t(i + (nx + 1) * (j + (ny + 1) * k)); };
  for (std::int64_t& v : m.connectivity)
    for (int j = 0; j <= ny; ++j)
      for (int i = 0; i <= 1; ++i)
        if (v == id(i, j, 1))
          v = id(i, j, 0);
  return m;
}

// Hexes collapsed into pyramids: a 2 x 2 block of hexes whose top faces carry four hexes with their four
// top corners on one apex (ids repeated), as in reservoir grids.
Mesh hexPyramidFan()
{
  Mesh m = procedural::hexGrid(2, 2, 1);
  for (std::size_t p = 0; p < m.pointCount(); ++p)
    m.points[3 * p + 2] *= 0.5;
  const auto apex = std::int64_t(m.addPoint(0.5, 0.5, 1.0));
  auto id = [](int i, int j, int k) { return std::int64_t(i + 3 * (j + 3 * k)); };
  for (int j = 0; j < 2; ++j)
    for (int i = 0; i < 2; ++i)
      m.addCell({ id(i, j, 1), id(i + 1, j, 1), id(i + 1, j + 1, 1), id(i, j + 1, 1), apex, apex, apex, apex });
  return m;
}

// Hexes collapsed into wedges beside real wedges: one hex with points 3 = 2 and 7 = 6 (a wedge over the
// triangle 0 1 2) next to a VTK wedge sharing its triangles' side quad.
Mesh hexWedgeNeighbours()
{
  Mesh m;
  for (int k = 0; k <= 1; ++k)
  {
    m.addPoint(0, 0, k);  // 0 / 5
    m.addPoint(1, 0, k);  // 1 / 6
    m.addPoint(1, 1, k);  // 2 / 7
    m.addPoint(0, 1, k);  // 3 / 8
    m.addPoint(2, 0.5, k); // 4 / 9
  }
  // The hex (0, 1, 2, 2 | 5, 6, 7, 7) is a wedge over the triangle 0 1 2, the hex (0, 2, 3, 3 | 5, 7, 8, 8) one
  // over 0 2 3; a VTK wedge over 1 2 4 shares the quad 1 2 7 6 with the first.
  m.addCell({ 0, 1, 2, 2, 5, 6, 7, 7 });
  m.addCell({ 0, 2, 3, 3, 5, 7, 8, 8 });
  m.addCell({ 1, 2, 4, 6, 7, 9 });
  for (std::size_t c = 0; c < m.cellCount(); ++c)
    if (reference::cellVolume(m, c) < 0)
      invertCell(m, c);
  return m;
}

// A hex grid 2 x 2 x 2 whose centre point is pulled towards the corner (0, 0, 0) until the cell there
// has a corner Jacobian of about `corner` (relative): a nearly degenerate, nearly concave corner.
Mesh nearlyDegenerateCorner(double corner)
{
  Mesh base = procedural::hexGrid(2, 2, 2);
  const std::int64_t centre = 1 + 3 * (1 + 3 * 1);
  double lo = 0, hi = 0.5;
  for (int iteration = 0; iteration < 60; ++iteration)
  {
    const double d = 0.5 * (lo + hi);
    Mesh m = base;
    for (int a = 0; a < 3; ++a)
      m.points[3 * centre + a] = 0.5 - d;
    double worst = kInf;
    for (std::size_t c = 0; c < m.cellCount(); ++c)
      worst = std::min(worst, reference::minCornerJacobian(m, c));
    (worst > corner ? lo : hi) = d;
  }
  for (int a = 0; a < 3; ++a)
    base.points[3 * centre + a] = 0.5 - lo;
  return base;
}

// Tensor hex grid graded geometrically from `smallest` to 1 along every axis: edge ratios up to 1 / smallest.
Mesh gradedHexes(int n, double smallest)
{
  std::vector<double> x(n + 1, 0.0);
  const double ratio = std::pow(1.0 / smallest, 1.0 / (n - 1));
  for (int i = 0; i < n; ++i)
    x[i + 1] = x[i] + smallest * std::pow(ratio, i);
  Mesh m;
  for (int k = 0; k <= n; ++k)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i)
        m.addPoint(x[i], x[j], x[k]);
  auto id = [n](int i, int j, int k) { return std::int64_t(i + (n + 1) * (j + (n + 1) * k)); };
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        m.addCell({ id(i, j, k), id(i + 1, j, k), id(i + 1, j + 1, k), id(i, j + 1, k), id(i, j, k + 1),
          id(i + 1, j, k + 1), id(i + 1, j + 1, k + 1), id(i, j + 1, k + 1) });
  return m;
}

// 12^3 hexes of [0,1]^3 and one more hex on the face x = 1 of a corner column, stretched to `ratio` times the
// spacing along x: one long edge, and a bounding box almost all outside the mesh.
Mesh oneLongCell(double ratio)
{
  const int n = 12;
  Mesh m = procedural::hexGrid(n, n, n);
  auto id = [n](int i, int j, int k) { return std::int64_t(i + (n + 1) * (j + (n + 1) * k)); };
  const double far = 1 + ratio / n, y0 = double(n - 1) / n, z0 = double(n - 1) / n;
  const auto a = std::int64_t(m.addPoint(far, y0, z0)), b = std::int64_t(m.addPoint(far, 1, z0)),
             c = std::int64_t(m.addPoint(far, y0, 1)), d = std::int64_t(m.addPoint(far, 1, 1));
  m.addCell({ id(n, n - 1, n - 1), a, b, id(n, n, n - 1), id(n, n - 1, n), c, d, id(n, n, n) });
  return m;
}

// Every cell with its own copy of its points (blocks written separately): nothing shares a point id.
Mesh unwelded(const Mesh& in)
{
  Mesh m;
  for (std::size_t c = 0; c < in.cellCount(); ++c)
  {
    std::vector<std::int64_t> ids;
    for (std::int64_t k = 0; k < in.cellSize(c); ++k)
    {
      const V p = pointOf(in, in.cellPoints(c)[k]);
      ids.push_back(std::int64_t(m.addPoint(p[0], p[1], p[2])));
    }
    m.addCell(ids.data(), ids.size());
  }
  return m;
}

// A hex grid cut at x = 1/2 into two blocks; the right block's interface points are copies moved by
// `gap` (relative to the spacing) in x: a crack no weld closes.
Mesh crackedHexes(int n, double gap)
{
  Mesh m = procedural::hexGrid(n, n, n);
  std::map<std::int64_t, std::int64_t> copies;
  for (std::size_t c = 0; c < m.cellCount(); ++c)
  {
    double cx = 0;
    for (int k = 0; k < 8; ++k)
      cx += m.points[3 * m.cellPoints(c)[k]] / 8;
    if (cx < 0.5)
      continue;
    for (int k = 0; k < 8; ++k)
    {
      std::int64_t& v = m.connectivity[m.cellOffsets[c] + k];
      if (std::abs(m.points[3 * v] - 0.5) > 1e-12)
        continue;
      auto it = copies.find(v);
      if (it == copies.end())
      {
        const V p = pointOf(m, v);
        it = copies.emplace(v, std::int64_t(m.addPoint(p[0] + gap / n, p[1], p[2]))).first;
      }
      v = it->second;
    }
  }
  return m;
}

// Hanging nodes: one coarse hex on [0,1]^3 beside 2 x 2 x 2 fine hexes on [1,2] x [0,1]^2; the coarse
// cell's face x = 1 meets four fine faces (points at its edge midpoints and centre hang).
Mesh hangingNodes()
{
  Mesh m;
  auto fine = [&](int i, int j, int k) { return std::int64_t(i + 3 * (j + 3 * k)); };
  for (int k = 0; k <= 2; ++k)
    for (int j = 0; j <= 2; ++j)
      for (int i = 0; i <= 2; ++i)
        m.addPoint(1 + 0.5 * i, 0.5 * j, 0.5 * k);
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 2; ++i)
        m.addCell({ fine(i, j, k), fine(i + 1, j, k), fine(i + 1, j + 1, k), fine(i, j + 1, k), fine(i, j, k + 1),
          fine(i + 1, j, k + 1), fine(i + 1, j + 1, k + 1), fine(i, j + 1, k + 1) });
  const auto a = std::int64_t(m.addPoint(0, 0, 0)), b = std::int64_t(m.addPoint(0, 1, 0)),
             c = std::int64_t(m.addPoint(0, 0, 1)), d = std::int64_t(m.addPoint(0, 1, 1));
  m.addCell({ a, fine(0, 0, 0), fine(0, 2, 0), b, c, fine(0, 0, 2), fine(0, 2, 2), d });
  return m;
}

// As hangingNodes, the fine block shifted by half the coarse face: its faces cover half of that face and
// stick out of it, an interface no stitching can share.
Mesh partialInterface()
{
  Mesh m;
  auto fine = [](int i, int j, int k) { return std::int64_t(i + 3 * (j + 3 * k)); };
  for (int k = 0; k <= 2; ++k)
    for (int j = 0; j <= 2; ++j)
      for (int i = 0; i <= 2; ++i)
        m.addPoint(1 + 0.5 * i, 0.5 + 0.5 * j, 0.5 * k);
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 2; ++i)
        m.addCell({ fine(i, j, k), fine(i + 1, j, k), fine(i + 1, j + 1, k), fine(i, j + 1, k), fine(i, j, k + 1),
          fine(i + 1, j, k + 1), fine(i + 1, j + 1, k + 1), fine(i, j + 1, k + 1) });
  std::int64_t c[8];
  for (int k = 0; k < 8; ++k)
    c[k] = std::int64_t(m.addPoint((k & 3) == 1 || (k & 3) == 2 ? 1 : 0, (k & 3) >= 2 ? 1 : 0, k >= 4 ? 1 : 0));
  m.addCell(c, 8);
  return m;
}

// Three tets on one face: two of them overlap (a face shared by more than two cells).
Mesh overSharedFace()
{
  Mesh m;
  m.addPoint(0, 0, 0);
  m.addPoint(1, 0, 0);
  m.addPoint(0, 1, 0);
  m.addPoint(0.3, 0.3, 1);
  m.addPoint(0.3, 0.3, -1);
  m.addPoint(0.2, 0.2, 0.6);
  m.addCell({ 0, 1, 2, 3 });
  m.addCell({ 0, 2, 1, 4 });
  m.addCell({ 0, 1, 2, 5 });
  return m;
}

// A nearly flat triangle (its third point `height` from the opposite edge) and a thin layer, as wedges.
Mesh degenerateWedges(double height, double layer)
{
  Mesh m;
  const double xy[5][2] = { { 0, 0 }, { 1, 0 }, { 1, 1 }, { 0, 1 }, { 0.5, height } };
  const double zs[3] = { 0, layer, 1 };
  for (double z : zs)
    for (const auto& p : xy)
      m.addPoint(p[0], p[1], z);
  const int triangles[4][3] = { { 0, 1, 4 }, { 1, 2, 4 }, { 2, 3, 4 }, { 3, 0, 4 } };
  for (int level = 0; level < 2; ++level)
    for (const auto& t : triangles)
    {
      m.addCell({ t[0] + 5 * level, t[1] + 5 * level, t[2] + 5 * level, t[0] + 5 * (level + 1),
        t[1] + 5 * (level + 1), t[2] + 5 * (level + 1) });
      if (reference::cellVolume(m, m.cellCount() - 1) < 0)
        invertCell(m, m.cellCount() - 1);
    }
  return m;
}

// ---- the case table ----

struct CaseDef
{
  const char* name;
  const char* what;
  std::function<void(StiffCase&)> make;
};

void standard(StiffCase& c, Mesh mesh, unsigned seed, std::size_t limit = 6000)
{
  c.mesh = std::move(mesh);
  if (c.mesh.association == ScalarAssociation::None)
    addLinearField(c.mesh);
  c.points = thin(standardQueries(c.mesh, seed), limit);
}

void latticeCase(StiffCase& c, Mesh mesh, int steps, Rays rays)
{
  c.mesh = std::move(mesh);
  addLinearField(c.mesh);
  c.points = boxLattice(c.mesh, steps);
  append(c.points, ulpNeighbours(c.mesh, c.points, 1));
  c.rays = rays;
}

const std::vector<CaseDef>& caseTable()
{
  namespace p = procedural;
  static const std::vector<CaseDef> table = {
    { "tets_features", "Kuhn tets 4^3: every vertex, edge and face point of a 1/16 lattice, +-1 ulp; boundary shell",
      [](StiffCase& c) {
        latticeCase(c, p::tetGrid(4), 16, Rays::Default);
        append(c.points, boundaryShell(c.mesh, { 1e-6, 1e-3 }));
      } },
    { "pyramids_features", "2^3 cubes of 6 pyramids (apex shared by 6): 1/16 lattice, +-1 ulp; shell",
      [](StiffCase& c) {
        latticeCase(c, pyramidCubes(2), 16, Rays::Default);
        append(c.points, boundaryShell(c.mesh, { 1e-6, 1e-3 }));
      } },
    { "wedges_features", "wedge layers 4 x 4 x 4: 1/16 lattice, +-1 ulp; shell",
      [](StiffCase& c) {
        latticeCase(c, p::wedgeLayers(4, 4), 16, Rays::Default);
        append(c.points, boundaryShell(c.mesh, { 1e-6, 1e-3 }));
      } },
    { "hexes_features", "hexes 4^3: 1/16 lattice, +-1 ulp; shell",
      [](StiffCase& c) {
        latticeCase(c, p::hexGrid(4, 4, 4), 16, Rays::Default);
        append(c.points, boundaryShell(c.mesh, { 1e-6, 1e-3 }));
      } },
    { "mixed_features", "all four types (mixedMesh 4): vertices, edges, faces exactly and +-1, 4 ulps",
      [](StiffCase& c) { standard(c, p::mixedMesh(4), 3); } },
    { "jittered_tets_features", "jittered tets: shared faces, edges, vertices in double, +-1, 4 ulps",
      [](StiffCase& c) { standard(c, p::tetGrid(4, 0.2, 5), 5); } },
    { "jittered_hexes_features", "jittered, twisted hexes: points on bilinear faces, edges, vertices",
      [](StiffCase& c) { standard(c, p::hexGrid(4, 4, 4, 0.6, 0.15, 7), 7); } },
    { "grazing_hexes_x", "hexes 6^3, 1/12 lattice, face methods' first ray +x",
      [](StiffCase& c) { latticeCase(c, p::hexGrid(6, 6, 6), 12, Rays::AxisX); } },
    { "grazing_mixed_z", "mixedMesh 6, 1/12 lattice, face methods' first ray +z",
      [](StiffCase& c) { latticeCase(c, p::mixedMesh(6), 12, Rays::AxisZ); } },
    { "grazing_tets_diagonal", "Kuhn tets 6^3 (diagonal edges along (1,1,1)), 1/12 lattice, first ray (1,1,1)",
      [](StiffCase& c) { latticeCase(c, p::tetGrid(6), 12, Rays::Diagonal); } },
    { "sliver_1e-3", "a sliver tet (volume/edge^3 1e-3) between two tet pairs",
      [](StiffCase& c) { standard(c, sliverSandwich(8.5e-3), 11); } },
    { "sliver_1e-6", "a sliver tet (volume/edge^3 1e-6)", [](StiffCase& c) { standard(c, sliverSandwich(8.5e-6), 12); } },
    { "sliver_1e-9", "a sliver tet (volume/edge^3 1e-9: below float's resolution)",
      [](StiffCase& c) { standard(c, sliverSandwich(8.5e-9), 13); } },
    { "needles_1e-9", "Kuhn tets 3^3 squeezed across x and y to 8e-5: needles, volume/edge^3 1e-9",
      [](StiffCase& c) { standard(c, scaled(p::tetGrid(3), 8e-5, 8e-5, 1), 14); } },
    { "pancakes_1e-9", "Kuhn tets 3^3 squashed along z to 1.7e-8: volume/edge^3 1e-9",
      [](StiffCase& c) { standard(c, scaled(p::tetGrid(3), 1, 1, 1.7e-8), 15); } },
    { "flat_pyramids_1e-4", "a cube of 6 pyramids, apex 1e-4 above the bottom face",
      [](StiffCase& c) { standard(c, pyramidCubes(1, 1e-4), 16); } },
    { "flat_pyramids_1e-7", "a cube of 6 pyramids, apex 1e-7 above the bottom face",
      [](StiffCase& c) { standard(c, pyramidCubes(1, 1e-7), 17); } },
    { "degenerate_wedges", "wedges over a triangle of height 1e-5 and a layer 1e-5 thick",
      [](StiffCase& c) { standard(c, degenerateWedges(1e-5, 1e-5), 18); } },
    { "inverted_cells", "mixedMesh 4 with every cell inverted (negative orientation)",
      [](StiffCase& c) {
        Mesh m = p::mixedMesh(4);
        for (std::size_t k = 0; k < m.cellCount(); ++k)
          invertCell(m, k);
        standard(c, std::move(m), 19);
      } },
    { "mixed_orientations", "mixedMesh 4, every other cell inverted",
      [](StiffCase& c) {
        Mesh m = p::mixedMesh(4);
        for (std::size_t k = 0; k < m.cellCount(); k += 2)
          invertCell(m, k);
        standard(c, std::move(m), 20);
      } },
    { "twisted_hexes_0.3", "hexes 3^3 whose interior quads have warp 0.3 (checkerboard)",
      [](StiffCase& c) {
        standard(c, checkerHexes(3, 0.3), 21);
        append(c.points, p::randomPointsInBox(meshBounds(c.mesh), 1500, 22, 0.0));
      } },
    { "nearly_planar_1e-7", "hexes 3^3 whose interior quads have warp 1e-7 (treated as planar)",
      [](StiffCase& c) { standard(c, checkerHexes(3, 1e-7), 23); } },
    { "nearly_planar_1e-5", "hexes 3^3 whose interior quads have warp 1e-5 (flat bounding tetrahedra)",
      [](StiffCase& c) { standard(c, checkerHexes(3, 1e-5), 24); } },
    { "pinched_hexes", "pinch-out: hexes collapsed by repeated ids into zero-thickness cells and wedges",
      [](StiffCase& c) { standard(c, pinchedHexes(), 25); } },
    { "hexes_as_pyramids", "hexes collapsed by repeated ids into pyramids (four top corners on one apex)",
      [](StiffCase& c) { standard(c, hexPyramidFan(), 26); } },
    { "hexes_as_wedges", "hexes collapsed into wedges (3 = 2, 7 = 6) beside a VTK wedge",
      [](StiffCase& c) { standard(c, hexWedgeNeighbours(), 27); } },
    { "offset_1e6", "mixedMesh 4 of cells 1e-2, offset by 1e6", [](StiffCase& c) {
       standard(c, offsetAndScale(p::mixedMesh(4), 4e-2, 1e6), 28);
     } },
    { "offset_1e7", "mixedMesh 4 of cells 1e-2, offset by 1e7", [](StiffCase& c) {
       standard(c, offsetAndScale(p::mixedMesh(4), 4e-2, 1e7), 29);
     } },
    { "tiny_1e-6", "mixedMesh 4 scaled to a size of 1e-6", [](StiffCase& c) {
       standard(c, offsetAndScale(p::mixedMesh(4), 1e-6, 0), 30);
     } },
    { "edge_ratio_1e4", "hexes graded from 1e-4 to 1 (12^3): edge ratio 1e4", [](StiffCase& c) {
       standard(c, gradedHexes(12, 1e-4), 31);
     } },
    { "one_long_cell", "hexes 12^3 and one hex 1e4 spacings long: one long edge, a box almost all outside",
      [](StiffCase& c) {
        standard(c, oneLongCell(1e4), 44);
        append(c.points, p::randomPointsInBox(meshBounds(c.mesh), 1000, 45, 0.0));
      } },
    { "newton_degenerate_corner", "hexes 2^3 with a corner Jacobian of 1e-3 (nearly concave)",
      [](StiffCase& c) {
        standard(c, nearlyDegenerateCorner(1e-3), 32);
        // Dense around the squeezed corner: where Newton from the centre stalls or diverges.
        const std::int64_t centre = 1 + 3 * (1 + 3 * 1);
        const V q = pointOf(c.mesh, centre);
        std::vector<double> near = p::randomPointsInBox(Bounds{ { q[0] - 0.05, q[1] - 0.05, q[2] - 0.05 },
                                                          { q[0] + 0.05, q[1] + 0.05, q[2] + 0.05 } },
          1500, 33);
        append(c.points, near);
      } },
    { "nan_inf_scalars", "mixedMesh 4, point scalars with NaN, +inf and -inf at three points",
      [](StiffCase& c) {
        Mesh m = p::mixedMesh(4);
        addLinearField(m);
        m.scalars[0] = std::numeric_limits<float>::quiet_NaN();
        m.scalars[31] = std::numeric_limits<float>::infinity();
        m.scalars[62] = -std::numeric_limits<float>::infinity();
        standard(c, std::move(m), 34);
      } },
    { "nan_inf_cell_scalars", "mixedMesh 4, cell scalars with NaN, +inf and -inf",
      [](StiffCase& c) {
        Mesh m = p::mixedMesh(4);
        p::addCellField(m, p::smoothField);
        for (std::size_t k = 0; k < m.cellCount(); k += 7)
          m.scalars[k] = k % 3 == 0 ? std::numeric_limits<float>::quiet_NaN()
            : k % 3 == 1            ? std::numeric_limits<float>::infinity()
                                    : -std::numeric_limits<float>::infinity();
        standard(c, std::move(m), 35);
      } },
    { "duplicate_points", "mixedMesh 4 with every cell's points its own copies (nothing shares an id)",
      [](StiffCase& c) { standard(c, unwelded(p::mixedMesh(4)), 36); } },
    { "cracked_1e-7", "hexes 4^3 in two blocks, interface copies 1e-7 apart (a crack no weld closes)",
      [](StiffCase& c) { standard(c, crackedHexes(4, 1e-7), 37); } },
    { "hanging_nodes", "one coarse hex beside 2^3 fine hexes: a non-conforming interface",
      [](StiffCase& c) {
        standard(c, hangingNodes(), 38);
        append(c.points, lattice({ 0, 0, 0 }, { 2, 1, 1 }, 16));
      } },
    { "partial_interface", "a coarse hex beside 2^3 fine ones shifted by half its face: an interface that does not tile",
      [](StiffCase& c) {
        standard(c, partialInterface(), 46);
        append(c.points, lattice({ 0, 0, 0 }, { 2, 1.5, 1 }, 16));
      } },
    { "over_shared_face", "three tets on one face (two overlap)", [](StiffCase& c) {
       standard(c, overSharedFace(), 39);
       c.faceSharingError = "is shared by 3 cells";
     } },
    { "empty_mesh", "no cells", [](StiffCase& c) {
       c.mesh = Mesh();
       c.points = { 0, 0, 0 };
       c.meshError = "empty";
     } },
    { "single_tetra", "one tet", [](StiffCase& c) { standard(c, p::singleCell(CellType::Tetra), 40); } },
    { "single_pyramid", "one pyramid", [](StiffCase& c) { standard(c, p::singleCell(CellType::Pyramid), 41); } },
    { "single_wedge", "one wedge", [](StiffCase& c) { standard(c, p::singleCell(CellType::Wedge), 42); } },
    { "single_hexahedron", "one hexahedron",
      [](StiffCase& c) { standard(c, p::singleCell(CellType::Hexahedron), 43); } },
  };
  return table;
}

// ---- judging ----

// Distance from p to the triangle (a, b, c) (Ericson, Real-Time Collision Detection, 5.1.5).
double pointTriangleDistance(const V& p, const V& a, const V& b, const V& c)
{
  const V ab = b - a, ac = c - a, ap = p - a;
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0)
    return norm(ap);
  const V bp = p - b;
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3)
    return norm(bp);
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0)
    return norm(p - (a + (d1 / (d1 - d3)) * ab));
  const V cp = p - c;
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6)
    return norm(cp);
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0)
    return norm(p - (a + (d2 / (d2 - d6)) * ac));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return norm(p - (b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b)));
  const double denom = va + vb + vc;
  if (!(std::abs(denom) > 0))
    return std::min({ norm(ap), norm(bp), norm(cp) });
  const double v = vb / denom, w = vc / denom;
  return norm(p - (a + v * ab + w * ac));
}

// Distance from p to the cell's boundary (quads as four triangles around their centre).
double distanceToCellSurface(const Mesh& m, std::size_t cell, const V& p)
{
  const FaceTable& ft = faceTable(m.cellType(cell));
  const std::int64_t* ids = m.cellPoints(cell);
  double best = kInf;
  for (int f = 0; f < ft.faceCount; ++f)
  {
    const int size = ft.faceSize[f];
    if (size == 3)
    {
      best = std::min(best, pointTriangleDistance(p, pointOf(m, ids[ft.vertex[f][0]]), pointOf(m, ids[ft.vertex[f][1]]),
                              pointOf(m, ids[ft.vertex[f][2]])));
      continue;
    }
    V centre{ 0, 0, 0 };
    for (int k = 0; k < 4; ++k)
      centre = centre + 0.25 * pointOf(m, ids[ft.vertex[f][k]]);
    for (int k = 0; k < 4; ++k)
      best = std::min(best, pointTriangleDistance(p, pointOf(m, ids[ft.vertex[f][k]]),
                              pointOf(m, ids[ft.vertex[f][(k + 1) % 4]]), centre));
  }
  return best;
}

double floatUlp(double x)
{
  const float f = static_cast<float>(std::abs(x));
  return double(std::nextafter(f, std::numeric_limits<float>::infinity())) - double(f);
}

} // namespace

const char* raysName(Rays rays)
{
  switch (rays)
  {
    case Rays::Default: return "default";
    case Rays::AxisX: return "+x";
    case Rays::AxisZ: return "+z";
    case Rays::Diagonal: return "(1,1,1)";
  }
  return "?";
}

const std::vector<std::string>& stiffCaseNames()
{
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const CaseDef& d : caseTable())
      n.push_back(d.name);
    return n;
  }();
  return names;
}

StiffCase makeStiffCase(const std::string& name)
{
  for (const CaseDef& d : caseTable())
    if (name == d.name)
    {
      StiffCase c;
      c.name = d.name;
      c.what = d.what;
      d.make(c);
      classify(c);
      return c;
    }
  throw std::invalid_argument("no stiff case named " + name);
}

void classify(StiffCase& c)
{
  c.expected.assign(c.count(), ExpectedQuery{});
  if (c.mesh.cellCount() == 0)
    return;
  // The reference works on the mesh and points recentred on the box centre (exact in double for points near
  // the mesh): at an offset of 1e7 its Newton residual would otherwise carry 1e7's rounding.
  const V o = origin(c.mesh);
  Mesh m = c.mesh;
  for (std::size_t i = 0; i < m.pointCount(); ++i)
    for (int a = 0; a < 3; ++a)
      m.points[3 * i + a] -= o[a];
  std::vector<double> points = c.points;
  for (std::size_t i = 0; i < c.count(); ++i)
    for (int a = 0; a < 3; ++a)
      points[3 * i + a] -= o[a];
  c.positionFloor = kFloatUlps * std::ldexp(largestRecentred(m), -23);
  struct CellInfo
  {
    double lo[3], hi[3], length, spread, maxAbs;
  };
  std::vector<CellInfo> info(m.cellCount());
  for (std::size_t k = 0; k < m.cellCount(); ++k)
  {
    CellInfo& ci = info[k];
    ci.length = reference::longestEdge(m, k);
    const double grow = 2 * (kCellTolerance * ci.length + c.positionFloor);
    const std::int64_t* ids = m.cellPoints(k);
    double vlo = kInf, vhi = -kInf;
    ci.maxAbs = 0;
    for (int a = 0; a < 3; ++a)
    {
      ci.lo[a] = kInf;
      ci.hi[a] = -kInf;
    }
    for (std::int64_t j = 0; j < m.cellSize(k); ++j)
    {
      const V p = pointOf(m, ids[j]);
      for (int a = 0; a < 3; ++a)
      {
        ci.lo[a] = std::min(ci.lo[a], p[a] - grow);
        ci.hi[a] = std::max(ci.hi[a], p[a] + grow);
      }
      if (m.association == ScalarAssociation::Points && std::isfinite(m.scalars[ids[j]]))
      {
        vlo = std::min(vlo, double(m.scalars[ids[j]]));
        vhi = std::max(vhi, double(m.scalars[ids[j]]));
        ci.maxAbs = std::max(ci.maxAbs, std::abs(double(m.scalars[ids[j]])));
      }
    }
    ci.spread = vhi > vlo ? vhi - vlo : 0.0;
  }
  const std::vector<bool> near = testing::inBoundingTetrahedra(m, points);
  for (std::size_t q = 0; q < c.count(); ++q)
  {
    const V p{ points[3 * q], points[3 * q + 1], points[3 * q + 2] };
    ExpectedQuery& e = c.expected[q];
    e.nearNonPlanarQuad = near[q];
    bool inside = false;
    for (std::size_t k = 0; k < m.cellCount(); ++k)
    {
      const CellInfo& ci = info[k];
      if (p[0] < ci.lo[0] || p[1] < ci.lo[1] || p[2] < ci.lo[2] || p[0] > ci.hi[0] || p[1] > ci.hi[1] || p[2] > ci.hi[2])
        continue;
      reference::CellLocation where;
      reference::evaluatePosition(m, k, p.data(), where);
      inside = inside || where.margin >= -kInsideMargin;
      const double allowance = kCellTolerance * ci.length + c.positionFloor;
      const bool right = where.margin >= -kCellTolerance || distanceToCellSurface(m, k, p) <= allowance;
      if (!right)
        continue;
      Candidate cand{ std::int64_t(k), 0.0, ci.spread, kInf };
      if (m.association == ScalarAssociation::Cells)
      {
        cand.value = m.scalars[k];
        cand.tolerance = 0;
      }
      else if (m.association == ScalarAssociation::Points && std::isfinite(where.margin))
      {
        // A value's float rounding, and the position's float floor carried through the cell's gradient.
        cand.tolerance = ci.spread * (kScalarTolerance + c.positionFloor / std::max(ci.length, 1e-300)) +
          2 * kFloatUlps * floatUlp(ci.maxAbs);
        // The finite points' part, and what the non-finite ones add where their weight is clearly positive.
        double finite = 0;
        bool nan = false, plus = false, minus = false, ambiguous = false;
        const std::int64_t* ids = m.cellPoints(k);
        for (std::int64_t j = 0; j < m.cellSize(k); ++j)
        {
          const double s = m.scalars[ids[j]], w = where.weights[j];
          if (std::isfinite(s))
            finite += w * s;
          else if (w > kNonFiniteWeight)
            (std::isnan(s) ? nan : s > 0 ? plus : minus) = true;
          else
            ambiguous = true;
        }
        cand.value = finite;
        if (nan || (plus && minus))
          cand.value = std::numeric_limits<double>::quiet_NaN();
        else if (plus || minus)
          cand.value = plus ? kInf : -kInf;
        // A non-finite point of weight ~0: any non-finite value is as right as the value without it.
        if (ambiguous)
          cand.tolerance = -cand.tolerance;
      }
      e.cells.push_back(cand);
    }
    e.kind = inside ? Kind::Inside : e.cells.empty() ? Kind::Outside : Kind::Band;
  }
}

Score score(const StiffCase& c, const std::vector<std::int64_t>& cells, const std::vector<float>* values,
  bool skipNearNonPlanar)
{
  Score s;
  for (std::size_t q = 0; q < c.count(); ++q)
  {
    const ExpectedQuery& e = c.expected[q];
    if (skipNearNonPlanar && e.nearNonPlanarQuad)
    {
      ++s.excluded;
      continue;
    }
    ++s.queries;
    const std::int64_t got = cells[q];
    const Candidate* match = nullptr;
    for (const Candidate& cand : e.cells)
      if (cand.cell == got)
        match = &cand;
    bool wrong = false;
    const char* why = "";
    if (got < 0 && e.kind == Kind::Inside)
    {
      wrong = true;
      ++s.wrongInside;
      why = "-1 inside the mesh";
    }
    else if (got >= 0 && e.kind == Kind::Outside)
    {
      wrong = true;
      ++s.wrongOutside;
      why = "a cell outside the mesh";
    }
    else if (got >= 0 && !match)
    {
      wrong = true;
      ++s.wrongCell;
      why = "a cell that does not hold the point";
    }
    if (wrong)
    {
      ++s.wrong;
      if (s.firstFailure.empty())
      {
        std::ostringstream o;
        o.precision(17);
        o << "query " << q << " (" << c.points[3 * q] << ", " << c.points[3 * q + 1] << ", " << c.points[3 * q + 2]
          << "): " << why << " (got " << got << ", right:";
        for (const Candidate& cand : e.cells)
          o << " " << cand.cell;
        o << ")";
        s.firstFailure = o.str();
      }
      continue;
    }
    if (!values || !match)
      continue;
    const double v = (*values)[q], expected = match->value;
    // Band: -1 or a right cell, for values as for cells. The value kernel decides the point apart from the
    // cell kernel, and at a few ulps from a face the two may round either way (NVIDIA's compiled kernels
    // did, where lavapipe's agreed); -inf is then that kernel's -1.
    if (e.kind == Kind::Band && v == -kInf)
      continue;
    double error = 0;
    bool ok = true;
    // Non-finite data: where a NaN or inf point has a clearly positive weight the value is NaN or that inf;
    // where its weight is ~0 (a negative tolerance says so) a non-finite value is as right as the finite part.
    if (std::isinf(match->tolerance))
      ok = true; // the reference could not invert this cell at the point: nothing to compare with
    else if (match->tolerance < 0 && !std::isfinite(v))
      ok = true;
    else if (std::isnan(expected) || std::isnan(v))
      ok = std::isnan(expected) && std::isnan(v);
    else if (std::isinf(expected) || std::isinf(v))
      ok = v == expected;
    else
    {
      error = std::abs(v - expected);
      ok = error <= std::abs(match->tolerance);
      error = match->spread > 0 ? error / match->spread : error / std::max(1.0, std::abs(expected));
    }
    if (!ok)
    {
      error = std::isfinite(error) && error > 0 ? error : kInf;
      ++s.scalarFailures;
      if (s.firstFailure.empty())
      {
        std::ostringstream o;
        o.precision(9);
        o << "query " << q << " (" << c.points[3 * q] << ", " << c.points[3 * q + 1] << ", " << c.points[3 * q + 2]
          << ") in cell " << got << ": value " << v << ", reference " << expected << " +- " << match->tolerance;
        s.firstFailure = o.str();
      }
    }
    s.worstScalar = std::max(s.worstScalar, error);
  }
  return s;
}

namespace
{

template <typename T>
void writeBigEndian(std::ofstream& out, T value)
{
  unsigned char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  std::reverse(bytes, bytes + sizeof(T));
  out.write(reinterpret_cast<const char*>(bytes), sizeof(T));
}

} // namespace

void writeCase(const StiffCase& c, const std::string& directory)
{
  {
    std::ofstream out(directory + "/" + c.name + ".vtk", std::ios::binary);
    out << "# vtk DataFile Version 3.0\n" << c.name << "\nBINARY\nDATASET UNSTRUCTURED_GRID\n";
    out << "POINTS " << c.mesh.pointCount() << " double\n";
    for (double x : c.mesh.points)
      writeBigEndian(out, x);
    out << "\nCELLS " << c.mesh.cellCount() << " " << c.mesh.cellCount() + c.mesh.connectivity.size() << "\n";
    for (std::size_t k = 0; k < c.mesh.cellCount(); ++k)
    {
      writeBigEndian(out, std::int32_t(c.mesh.cellSize(k)));
      for (std::int64_t j = 0; j < c.mesh.cellSize(k); ++j)
        writeBigEndian(out, std::int32_t(c.mesh.cellPoints(k)[j]));
    }
    out << "\nCELL_TYPES " << c.mesh.cellCount() << "\n";
    for (std::size_t k = 0; k < c.mesh.cellCount(); ++k)
    {
      const CellType t = c.mesh.cellType(k);
      writeBigEndian(out, std::int32_t(t == CellType::Tetra ? 10 : t == CellType::Pyramid ? 14 : t == CellType::Wedge ? 13 : 12));
    }
    out << "\n";
    if (c.mesh.association != ScalarAssociation::None)
    {
      out << (c.mesh.association == ScalarAssociation::Points ? "POINT_DATA " : "CELL_DATA ") << c.mesh.scalars.size()
          << "\nSCALARS field float 1\nLOOKUP_TABLE default\n";
      for (float v : c.mesh.scalars)
        writeBigEndian(out, v);
      out << "\n";
    }
  }
  std::FILE* f = std::fopen((directory + "/" + c.name + ".txt").c_str(), "w");
  if (!f)
    throw std::runtime_error("cannot write " + directory + "/" + c.name + ".txt");
  std::fprintf(f, "name %s\nwhat %s\nrays %s\nmeshError %s\nfaceSharingError %s\nqueries %zu\n", c.name.c_str(),
    c.what.c_str(), raysName(c.rays), c.meshError.empty() ? "-" : c.meshError.c_str(),
    c.faceSharingError.empty() ? "-" : c.faceSharingError.c_str(), c.count());
  for (std::size_t q = 0; q < c.count(); ++q)
  {
    const ExpectedQuery& e = c.expected[q];
    std::fprintf(f, "%.17g %.17g %.17g %d %d %zu", c.points[3 * q], c.points[3 * q + 1], c.points[3 * q + 2], int(e.kind),
      int(e.nearNonPlanarQuad), e.cells.size());
    for (const Candidate& cand : e.cells)
      std::fprintf(f, " %lld %.17g %.17g %.17g", static_cast<long long>(cand.cell), cand.value, cand.tolerance, cand.spread);
    std::fprintf(f, "\n");
  }
  std::fclose(f);
}

} // namespace rqv::stiff

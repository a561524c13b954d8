#include "Data/Procedural/ProceduralMeshes.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <unordered_map>

namespace rqv::procedural
{
namespace
{

constexpr double kPi = 3.14159265358979323846;

// Jitter above this can invert a Kuhn tet or a hex corner (the exact worst case turns negative
// near 0.29); at 0.25 the worst corner keeps 1/8 of its volume.
constexpr double kMaxJitter = 0.25;

// Deterministic everywhere: mt19937_64's sequence is fixed by the standard, and the mapping to
// doubles is ours (std::uniform_real_distribution's is not specified).
class Random
{
public:
  explicit Random(unsigned seed)
    : engine_(seed)
  {
  }
  double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; } // [0, 1)
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  std::size_t index(std::size_t count)
  {
    return std::min(count - 1, static_cast<std::size_t>(uniform() * static_cast<double>(count)));
  }
  // Uniform in the unit ball, by rejection.
  void inBall(double v[3])
  {
    do
    {
      for (int a = 0; a < 3; ++a)
        v[a] = uniform(-1, 1);
    } while (v[0] * v[0] + v[1] * v[1] + v[2] * v[2] > 1);
  }

private:
  std::mt19937_64 engine_;
};

void require(bool condition, const std::string& message)
{
  if (!condition)
    throw std::invalid_argument(message);
}

void requireJitter(const char* who, double jitter)
{
  require(jitter >= 0 && jitter <= kMaxJitter,
    std::string(who) + ": jitter must be in [0, 0.25] so that no cell inverts");
}

// Id of grid point (i, j, k) in an (nx+1) x (ny+1) x (nz+1) lattice numbered x fastest.
struct Lattice
{
  int nx, ny, nz;
  std::int64_t id(int i, int j, int k) const
  {
    return i + static_cast<std::int64_t>(nx + 1) * (j + static_cast<std::int64_t>(ny + 1) * k);
  }
  bool interior(int i, int j, int k) const { return i > 0 && i < nx && j > 0 && j < ny && k > 0 && k < nz; }
};

// Unit-grid lattice points on [0,1]^3, interior ones moved by up to jitter * spacing (per axis).
void addLatticePoints(Mesh& mesh, const Lattice& lattice, double jitter, unsigned seed)
{
  Random random(seed);
  const double h[3] = { 1.0 / lattice.nx, 1.0 / lattice.ny, 1.0 / lattice.nz };
  for (int k = 0; k <= lattice.nz; ++k)
    for (int j = 0; j <= lattice.ny; ++j)
      for (int i = 0; i <= lattice.nx; ++i)
      {
        double x[3] = { i * h[0], j * h[1], k * h[2] };
        if (jitter > 0 && lattice.interior(i, j, k))
        {
          double v[3];
          random.inBall(v);
          for (int a = 0; a < 3; ++a)
            x[a] += jitter * h[a] * v[a];
        }
        mesh.addPoint(x[0], x[1], x[2]);
      }
}

// The 8 corner ids of lattice cube (i, j, k) in VTK hexahedron order.
std::array<std::int64_t, 8> cubeCorners(const Lattice& lattice, int i, int j, int k)
{
  return { lattice.id(i, j, k), lattice.id(i + 1, j, k), lattice.id(i + 1, j + 1, k), lattice.id(i, j + 1, k),
    lattice.id(i, j, k + 1), lattice.id(i + 1, j, k + 1), lattice.id(i + 1, j + 1, k + 1),
    lattice.id(i, j + 1, k + 1) };
}

// A VTK wedge over the triangle (a, b, c), given counter-clockwise seen from above, between the
// bottom ids and the top ids: VTK's valid wedge winds 0,1,2 clockwise seen from 3,4,5.
void addWedgeOverTriangle(Mesh& mesh, const std::int64_t bottom[3], const std::int64_t top[3])
{
  mesh.addCell({ bottom[0], bottom[2], bottom[1], top[0], top[2], top[1] });
}

// A pyramid on `outwardFace` (a cube face wound outwards) with apex inside; optionally cut into two
// tets along the face diagonal through its smallest point id, which the neighbour computes the same.
void addFacePyramid(Mesh& mesh, const std::int64_t outwardFace[4], std::int64_t apex, bool asTets)
{
  // Reversed, the face winds counter-clockwise seen from the apex, as a positive VTK pyramid's base.
  const std::int64_t base[4] = { outwardFace[3], outwardFace[2], outwardFace[1], outwardFace[0] };
  if (!asTets)
  {
    mesh.addCell({ base[0], base[1], base[2], base[3], apex });
    return;
  }
  const int m = static_cast<int>(std::min_element(base, base + 4) - base);
  const std::int64_t a = base[m], b = base[(m + 1) % 4], c = base[(m + 2) % 4], d = base[(m + 3) % 4];
  mesh.addCell({ a, b, c, apex });
  mesh.addCell({ a, c, d, apex });
}

double triangleArea(const double* a, const double* b, const double* c)
{
  const double u[3] = { b[0] - a[0], b[1] - a[1], b[2] - a[2] };
  const double v[3] = { c[0] - a[0], c[1] - a[1], c[2] - a[2] };
  const double n[3] = { u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0] };
  return 0.5 * std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
}

struct FaceKeyHash
{
  std::size_t operator()(const std::array<std::int64_t, 4>& key) const
  {
    std::uint64_t h = 0x9E3779B97F4A7C15ull;
    for (std::int64_t id : key)
    {
      h ^= static_cast<std::uint64_t>(id) + 0x9E3779B97F4A7C15ull + (h << 6) + (h >> 2);
      h *= 0xBF58476D1CE4E5B9ull;
    }
    return static_cast<std::size_t>(h ^ (h >> 31));
  }
};

struct FaceRecord
{
  int uses = 0;
  int size = 0;
  std::array<std::int64_t, 4> firstWinding{}; // ids as the first cell listed them
  bool sameWinding = false;
};

// Whether `winding` runs the same way round as `reference` (both the same face).
bool sameDirection(const std::array<std::int64_t, 4>& reference, const std::array<std::int64_t, 4>& winding, int size)
{
  const int start = static_cast<int>(std::find(winding.begin(), winding.begin() + size, reference[0]) - winding.begin());
  return winding[(start + 1) % size] == reference[1];
}

} // namespace

// ---- Meshes ----

Mesh singleCell(CellType type)
{
  Mesh mesh;
  switch (type)
  {
    case CellType::Tetra:
      mesh.addPoint(0.02, -0.01, 0.0);
      mesh.addPoint(1.05, 0.03, -0.02);
      mesh.addPoint(0.04, 0.97, 0.03);
      mesh.addPoint(-0.03, 0.02, 1.02);
      mesh.addCell({ 0, 1, 2, 3 });
      break;
    case CellType::Pyramid:
      mesh.addPoint(0.0, 0.02, 0.01);
      mesh.addPoint(1.03, -0.02, 0.0);
      mesh.addPoint(0.98, 1.01, 0.05);
      mesh.addPoint(-0.02, 0.96, -0.03);
      mesh.addPoint(0.45, 0.55, 0.92);
      mesh.addCell({ 0, 1, 2, 3, 4 });
      break;
    case CellType::Wedge:
      // Triangle (0,0) (1,0) (0,1) wound clockwise seen from the top, as VTK's valid wedge.
      mesh.addPoint(0.01, 0.0, 0.02);
      mesh.addPoint(-0.02, 1.02, 0.0);
      mesh.addPoint(0.97, 0.03, -0.01);
      mesh.addPoint(0.03, -0.02, 1.01);
      mesh.addPoint(0.02, 0.95, 1.04);
      mesh.addPoint(1.04, 0.01, 0.97);
      mesh.addCell({ 0, 1, 2, 3, 4, 5 });
      break;
    case CellType::Hexahedron:
      mesh.addPoint(0.01, -0.02, 0.0);
      mesh.addPoint(1.02, 0.01, 0.03);
      mesh.addPoint(0.98, 1.03, -0.02);
      mesh.addPoint(-0.03, 0.99, 0.01);
      mesh.addPoint(0.02, 0.03, 1.01);
      mesh.addPoint(1.01, -0.02, 0.96);
      mesh.addPoint(1.04, 0.97, 1.02);
      mesh.addPoint(0.0, 1.01, 0.99);
      mesh.addCell({ 0, 1, 2, 3, 4, 5, 6, 7 });
      break;
  }
  require(mesh.cellCount() == 1, "singleCell: unsupported cell type");
  return mesh;
}

Mesh tetGrid(int n, double jitter, unsigned seed)
{
  require(n >= 1, "tetGrid: n must be at least 1");
  requireJitter("tetGrid", jitter);
  const Lattice lattice{ n, n, n };
  Mesh mesh;
  addLatticePoints(mesh, lattice, jitter, seed);
  // Each tet walks from the cube's lowest corner to its highest along the axes in some order.
  static const int axisOrders[6][3] = { { 0, 1, 2 }, { 0, 2, 1 }, { 1, 0, 2 }, { 1, 2, 0 }, { 2, 0, 1 }, { 2, 1, 0 } };
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        for (const auto& order : axisOrders)
        {
          int offset[3] = { 0, 0, 0 };
          std::int64_t ids[4];
          int path[4][3];
          for (int v = 0; v < 4; ++v)
          {
            if (v > 0)
              offset[order[v - 1]] = 1;
            std::copy(offset, offset + 3, path[v]);
            ids[v] = lattice.id(i + offset[0], j + offset[1], k + offset[2]);
          }
          // Odd axis orders give a negative tet: swap two vertices.
          const int* a = path[1];
          const int* b = path[2];
          const int det = a[0] * (b[1] - b[2]) - a[1] * (b[0] - b[2]) + a[2] * (b[0] - b[1]); // c = (1,1,1)
          if (det < 0)
            std::swap(ids[1], ids[2]);
          mesh.addCell(ids, 4);
        }
  return mesh;
}

Mesh hexGrid(int nx, int ny, int nz, double twist, double jitter, unsigned seed)
{
  require(nx >= 1 && ny >= 1 && nz >= 1, "hexGrid: every resolution must be at least 1");
  require(std::abs(twist) <= 1, "hexGrid: twist must be in [-1, 1] to keep every corner positive");
  requireJitter("hexGrid", jitter);
  const Lattice lattice{ nx, ny, nz };
  Mesh mesh;
  addLatticePoints(mesh, lattice, jitter, seed);
  if (twist != 0)
    for (std::size_t p = 0; p < mesh.pointCount(); ++p)
    {
      double* x = mesh.points.data() + 3 * p;
      // The lift vanishes on the whole boundary of the unit cube; the turn and the bulge depend on
      // height only, so each level stays a rigid, scaled copy (positive Jacobian by construction).
      const double z = x[2] + 0.03 * twist * std::sin(kPi * x[0]) * std::sin(kPi * x[1]) * std::sin(kPi * x[2]);
      const double angle = twist * z;
      const double scale = 1 + 0.1 * twist * std::sin(kPi * z);
      const double dx = x[0] - 0.5, dy = x[1] - 0.5;
      x[0] = 0.5 + scale * (std::cos(angle) * dx - std::sin(angle) * dy);
      x[1] = 0.5 + scale * (std::sin(angle) * dx + std::cos(angle) * dy);
      x[2] = z;
    }
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        mesh.addCell(cubeCorners(lattice, i, j, k).data(), 8);
  return mesh;
}

Mesh mixedMesh(int n)
{
  require(n >= 4, "mixedMesh: n must be at least 4 to hold every region");
  enum class Kind { Hex, Wedge, Pyramid, Tet };
  const int pyramidLayer = n / 2;
  auto kindOf = [&](int i, int j) {
    if (i < pyramidLayer)
      return i < pyramidLayer - 1 && j < n / 2 ? Kind::Wedge : Kind::Hex;
    return i == pyramidLayer ? Kind::Pyramid : Kind::Tet;
  };
  const Lattice lattice{ n, n, n };
  Mesh mesh;
  addLatticePoints(mesh, lattice, 0.0, 0);
  const double h = 1.0 / n;
  // Hex faces (VTK order, outward) and the neighbour cube each one faces.
  const reference::FaceTable& hexFaces = reference::faceTable(CellType::Hexahedron);
  static const int faceNeighbour[6][3] = { { -1, 0, 0 }, { 1, 0, 0 }, { 0, -1, 0 }, { 0, 1, 0 }, { 0, 0, -1 }, { 0, 0, 1 } };
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
      {
        const auto c = cubeCorners(lattice, i, j, k);
        const Kind kind = kindOf(i, j);
        if (kind == Kind::Hex)
        {
          mesh.addCell(c.data(), 8);
          continue;
        }
        if (kind == Kind::Wedge)
        {
          // Cut by the vertical plane through corners 0 and 2 (same in every cube of the column).
          const std::int64_t bottomA[3] = { c[0], c[1], c[2] }, topA[3] = { c[4], c[5], c[6] };
          const std::int64_t bottomB[3] = { c[0], c[2], c[3] }, topB[3] = { c[4], c[6], c[7] };
          addWedgeOverTriangle(mesh, bottomA, topA);
          addWedgeOverTriangle(mesh, bottomB, topB);
          continue;
        }
        const auto apex = static_cast<std::int64_t>(mesh.addPoint((i + 0.5) * h, (j + 0.5) * h, (k + 0.5) * h));
        for (int f = 0; f < 6; ++f)
        {
          const int ni = i + faceNeighbour[f][0];
          const bool facesTets = ni >= 0 && ni < n && j + faceNeighbour[f][1] >= 0 && j + faceNeighbour[f][1] < n &&
            k + faceNeighbour[f][2] >= 0 && k + faceNeighbour[f][2] < n && kindOf(ni, j + faceNeighbour[f][1]) == Kind::Tet;
          const std::int64_t face[4] = { c[hexFaces.vertex[f][0]], c[hexFaces.vertex[f][1]], c[hexFaces.vertex[f][2]],
            c[hexFaces.vertex[f][3]] };
          addFacePyramid(mesh, face, apex, kind == Kind::Tet || facesTets);
        }
      }
  return mesh;
}

Mesh wedgeLayers(int n, int layers, double unevenness, unsigned seed)
{
  require(n >= 1 && layers >= 1, "wedgeLayers: n and layers must be at least 1");
  require(unevenness >= 0 && unevenness <= 1, "wedgeLayers: unevenness must be in [0, 1]");
  Random random(seed);
  Mesh mesh;
  const double h = 1.0 / n;
  auto id = [&](int i, int j, int level) {
    return i + static_cast<std::int64_t>(n + 1) * (j + static_cast<std::int64_t>(n + 1) * level);
  };
  for (int level = 0; level <= layers; ++level)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i)
      {
        const double x = i * h, y = j * h;
        const double bump = std::pow(std::sin(kPi * x) * std::sin(kPi * y), 2);
        const double floor = 0.25 * unevenness * bump;
        double sigma = static_cast<double>(level) / layers;
        double shift[2] = { 0, 0 };
        if (level > 0 && level < layers && unevenness > 0)
        {
          sigma += 0.3 * unevenness / layers * random.uniform(-1, 1);
          // Vertical columns would keep every side quad planar, so interior columns lean a little.
          if (i > 0 && i < n && j > 0 && j < n)
          {
            do
            {
              shift[0] = random.uniform(-1, 1);
              shift[1] = random.uniform(-1, 1);
            } while (shift[0] * shift[0] + shift[1] * shift[1] > 1);
            // Bounded by the layer depth too, or thin layers would tip over.
            const double lean = 0.1 * unevenness * std::min(h, 1.0 / layers);
            shift[0] *= lean;
            shift[1] *= lean;
          }
        }
        mesh.addPoint(x + shift[0], y + shift[1], floor + (1 - floor) * sigma);
      }
  for (int level = 0; level < layers; ++level)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
      {
        const std::int64_t bottomA[3] = { id(i, j, level), id(i + 1, j, level), id(i + 1, j + 1, level) };
        const std::int64_t topA[3] = { id(i, j, level + 1), id(i + 1, j, level + 1), id(i + 1, j + 1, level + 1) };
        const std::int64_t bottomB[3] = { id(i, j, level), id(i + 1, j + 1, level), id(i, j + 1, level) };
        const std::int64_t topB[3] = { id(i, j, level + 1), id(i + 1, j + 1, level + 1), id(i, j + 1, level + 1) };
        addWedgeOverTriangle(mesh, bottomA, topA);
        addWedgeOverTriangle(mesh, bottomB, topB);
      }
  return mesh;
}

Mesh namedMesh(const std::string& kind, int n)
{
  if (kind == "tets")
    return tetGrid(n, 0.2, 1);
  if (kind == "hexes")
    return hexGrid(n, n, n, 0.0, 0.2, 1);
  if (kind == "twisted")
    return hexGrid(n, n, n, 0.6, 0.1, 1);
  if (kind == "mixed")
    return mixedMesh(n);
  if (kind == "wedges")
    return wedgeLayers(n, std::max(1, n / 2), 0.6, 1);
  throw std::invalid_argument("unknown mesh " + kind + " (tets, hexes, twisted, mixed, wedges)");
}

// ---- Fields ----

void addPointField(Mesh& mesh, double (*f)(double, double, double))
{
  addPointField(mesh, ScalarFunction(f));
}

void addPointField(Mesh& mesh, const ScalarFunction& f)
{
  mesh.scalars.resize(mesh.pointCount());
  for (std::size_t p = 0; p < mesh.pointCount(); ++p)
  {
    const double* x = mesh.points.data() + 3 * p;
    mesh.scalars[p] = static_cast<float>(f(x[0], x[1], x[2]));
  }
  mesh.association = ScalarAssociation::Points;
}

void addCellField(Mesh& mesh, double (*f)(double, double, double))
{
  addCellField(mesh, ScalarFunction(f));
}

void addCellField(Mesh& mesh, const ScalarFunction& f)
{
  mesh.scalars.resize(mesh.cellCount());
  for (std::size_t c = 0; c < mesh.cellCount(); ++c)
  {
    double centroid[3] = { 0, 0, 0 };
    const std::int64_t* ids = mesh.cellPoints(c);
    const std::int64_t size = mesh.cellSize(c);
    for (std::int64_t i = 0; i < size; ++i)
      for (int a = 0; a < 3; ++a)
        centroid[a] += mesh.points[3 * ids[i] + a] / static_cast<double>(size);
    mesh.scalars[c] = static_cast<float>(f(centroid[0], centroid[1], centroid[2]));
  }
  mesh.association = ScalarAssociation::Cells;
}

double smoothField(double x, double y, double z)
{
  auto blob = [&](double cx, double cy, double cz, double sigma) {
    const double d2 = (x - cx) * (x - cx) + (y - cy) * (y - cy) + (z - cz) * (z - cz);
    return std::exp(-d2 / (2 * sigma * sigma));
  };
  // Weights sum to 1 and every term lies in [0, 1].
  return 0.35 * blob(0.3, 0.35, 0.4, 0.18) + 0.3 * blob(0.7, 0.65, 0.6, 0.15) + 0.2 * blob(0.5, 0.5, 0.85, 0.1) +
    0.15 * (0.5 + 0.5 * std::sin(2 * kPi * (x + 0.5 * y + 0.25 * z)));
}

// ---- Query points ----

std::vector<double> pointsInCells(const Mesh& mesh, std::size_t count, double margin, unsigned seed,
  std::vector<std::int64_t>* cells, std::vector<double>* pcoords)
{
  require(margin >= 0 && margin < 0.25, "pointsInCells: margin must be in [0, 0.25)");
  require(mesh.cellCount() > 0 || count == 0, "pointsInCells: the mesh has no cells");
  Random random(seed);
  std::vector<double> points(3 * count);
  if (cells)
    cells->assign(count, -1);
  if (pcoords)
    pcoords->assign(3 * count, 0.0);
  for (std::size_t q = 0; q < count; ++q)
  {
    const std::size_t cell = random.index(mesh.cellCount());
    double pc[3];
    switch (mesh.cellType(cell))
    {
      case CellType::Tetra:
      {
        // Uniform barycentrics from sorted uniforms, then shrunk towards the centre by the margin.
        double u[3] = { random.uniform(), random.uniform(), random.uniform() };
        std::sort(u, u + 3);
        const double bary[3] = { u[0], u[1] - u[0], u[2] - u[1] };
        for (int a = 0; a < 3; ++a)
          pc[a] = margin + (1 - 4 * margin) * bary[a];
        break;
      }
      case CellType::Wedge:
      {
        double u = random.uniform(), v = random.uniform();
        if (u + v > 1)
        {
          u = 1 - u;
          v = 1 - v;
        }
        pc[0] = margin + (1 - 3 * margin) * u;
        pc[1] = margin + (1 - 3 * margin) * v;
        pc[2] = margin + (1 - 2 * margin) * random.uniform();
        break;
      }
      case CellType::Pyramid:
      case CellType::Hexahedron:
        for (double& value : pc)
          value = margin + (1 - 2 * margin) * random.uniform();
        break;
    }
    reference::evaluateLocation(mesh, cell, pc, points.data() + 3 * q);
    if (cells)
      (*cells)[q] = static_cast<std::int64_t>(cell);
    if (pcoords)
      std::copy(pc, pc + 3, pcoords->data() + 3 * q);
  }
  return points;
}

std::vector<double> cellCentres(const Mesh& mesh)
{
  std::vector<double> points(3 * mesh.cellCount());
  for (std::size_t c = 0; c < mesh.cellCount(); ++c)
  {
    double pc[3];
    reference::parametricCenter(mesh.cellType(c), pc);
    reference::evaluateLocation(mesh, c, pc, points.data() + 3 * c);
  }
  return points;
}

std::vector<double> randomPointsInBox(const Bounds& bounds, std::size_t count, unsigned seed, double grow)
{
  Random random(seed);
  std::vector<double> points(3 * count);
  for (std::size_t q = 0; q < count; ++q)
    for (int a = 0; a < 3; ++a)
    {
      const double margin = grow * bounds.extent(a);
      points[3 * q + a] = random.uniform(bounds.lo[a] - margin, bounds.hi[a] + margin);
    }
  return points;
}

// ---- Checks ----

FaceStats faceStats(const Mesh& mesh, double planarTolerance)
{
  std::unordered_map<std::array<std::int64_t, 4>, FaceRecord, FaceKeyHash> faces;
  faces.reserve(4 * mesh.cellCount());
  for (std::size_t c = 0; c < mesh.cellCount(); ++c)
  {
    const reference::FaceTable& table = reference::faceTable(mesh.cellType(c));
    const std::int64_t* ids = mesh.cellPoints(c);
    for (int f = 0; f < table.faceCount; ++f)
    {
      const int size = table.faceSize[f];
      std::array<std::int64_t, 4> winding = { -1, -1, -1, -1 };
      for (int v = 0; v < size; ++v)
        winding[v] = ids[table.vertex[f][v]];
      // Insertion sort of the 3 or 4 ids (std::sort trips a false GCC 12 -Warray-bounds here).
      std::array<std::int64_t, 4> key = winding;
      for (int i = 1; i < size; ++i)
        for (int k = i; k > 0 && key[k - 1] > key[k]; --k)
          std::swap(key[k - 1], key[k]);
      FaceRecord& record = faces[key];
      if (record.uses == 0)
      {
        record.size = size;
        record.firstWinding = winding;
      }
      else if (record.uses == 1)
        record.sameWinding = sameDirection(record.firstWinding, winding, size);
      ++record.uses;
    }
  }

  FaceStats stats;
  auto point = [&](std::int64_t id) { return mesh.points.data() + 3 * id; };
  for (const auto& entry : faces)
  {
    const FaceRecord& record = entry.second;
    const auto& w = record.firstWinding;
    if (record.uses == 1)
      ++stats.boundary;
    else if (record.uses == 2)
      ++stats.interior;
    else
      ++stats.overShared;
    if (record.uses == 2 && record.sameWinding)
      ++stats.sameWinding;
    if (record.size == 3)
    {
      if (record.uses == 1)
        stats.boundaryArea += triangleArea(point(w[0]), point(w[1]), point(w[2]));
      continue;
    }
    const double* p[4] = { point(w[0]), point(w[1]), point(w[2]), point(w[3]) };
    double centre[3];
    for (int a = 0; a < 3; ++a)
      centre[a] = 0.25 * (p[0][a] + p[1][a] + p[2][a] + p[3][a]);
    if (record.uses == 1)
      for (int e = 0; e < 4; ++e)
        stats.boundaryArea += triangleArea(p[e], p[(e + 1) % 4], centre);
    // Warp: distance between the diagonals' lines over their mean length.
    double d1[3], d2[3], side[3];
    for (int a = 0; a < 3; ++a)
    {
      d1[a] = p[2][a] - p[0][a];
      d2[a] = p[3][a] - p[1][a];
      side[a] = p[1][a] - p[0][a];
    }
    const double normal[3] = { d1[1] * d2[2] - d1[2] * d2[1], d1[2] * d2[0] - d1[0] * d2[2], d1[0] * d2[1] - d1[1] * d2[0] };
    const double normalLength = std::sqrt(normal[0] * normal[0] + normal[1] * normal[1] + normal[2] * normal[2]);
    const double meanDiagonal =
      0.5 * (std::sqrt(d1[0] * d1[0] + d1[1] * d1[1] + d1[2] * d1[2]) + std::sqrt(d2[0] * d2[0] + d2[1] * d2[1] + d2[2] * d2[2]));
    if (normalLength > 0 && meanDiagonal > 0)
    {
      const double gap = std::abs(side[0] * normal[0] + side[1] * normal[1] + side[2] * normal[2]) / normalLength;
      if (gap / meanDiagonal > planarTolerance)
        ++stats.nonPlanarQuads;
    }
  }
  return stats;
}

} // namespace rqv::procedural

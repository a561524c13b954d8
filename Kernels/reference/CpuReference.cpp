#include "Kernels/reference/CpuReference.h"

#include <glm/glm.hpp>
#include <glm/gtc/type_ptr.hpp>

#include "Kernels/ParallelRanges.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <thread>

namespace rqv::reference
{
namespace
{

// A Jacobian this small (relative to longestEdge^3) makes a Newton step meaningless. Tiny on purpose:
// near a pyramid's apex the Jacobian legitimately shrinks like (1 - t)^2.
constexpr double kSingularJacobian = 1e-20;
// A Newton iterate this far outside the unit domain has diverged.
constexpr double kDivergedPcoord = 1e3;
// Restarts begin this far from a corner towards the parametric centre (a corner itself may be
// singular, e.g. the pyramid's apex).
constexpr double kRestartPull = 0.2;

constexpr double kEpsilon = std::numeric_limits<double>::epsilon();

int vertexCount(CellType type) { return static_cast<int>(type); }

const double* pointOf(const Mesh& mesh, std::int64_t id) { return mesh.points.data() + 3 * id; }

// The determinant of the rows a, b, c: their triple product.
double det3(const double a[3], const double b[3], const double c[3])
{
  return glm::dot(glm::make_vec3(a), glm::cross(glm::make_vec3(b), glm::make_vec3(c)));
}

// Signed volume * 6 of the tet (a, b, c, d).
double tetDet(const double a[3], const double b[3], const double c[3], const double d[3])
{
  const glm::dvec3 origin = glm::make_vec3(a);
  return glm::dot(glm::make_vec3(b) - origin, glm::cross(glm::make_vec3(c) - origin, glm::make_vec3(d) - origin));
}

double distance(const double a[3], const double b[3])
{
  return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
}

double longestEdgeOf(CellType type, const double pts[8][3])
{
  const EdgeTable& edges = edgeTable(type);
  double longest = 0; // squared: one square root, not one an edge (the same result: sqrt is monotone)
  for (int e = 0; e < edges.edgeCount; ++e)
  {
    const double* a = pts[edges.vertex[e][0]];
    const double* b = pts[edges.vertex[e][1]];
    longest = std::max(longest, (a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
  }
  return std::sqrt(longest);
}

double volumeOf(CellType type, const double pts[8][3])
{
  const int n = vertexCount(type);
  double centre[3] = { 0, 0, 0 };
  for (int i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a)
      centre[a] += pts[i][a] / n;
  const FaceTable& faces = faceTable(type);
  double sixVolume = 0;
  for (int f = 0; f < faces.faceCount; ++f)
  {
    const int* v = faces.vertex[f];
    if (faces.faceSize[f] == 3)
    {
      sixVolume += tetDet(centre, pts[v[0]], pts[v[1]], pts[v[2]]);
      continue;
    }
    double faceCentre[3];
    for (int a = 0; a < 3; ++a)
      faceCentre[a] = 0.25 * (pts[v[0]][a] + pts[v[1]][a] + pts[v[2]][a] + pts[v[3]][a]);
    for (int e = 0; e < 4; ++e)
      sixVolume += tetDet(centre, pts[v[e]], pts[v[(e + 1) % 4]], faceCentre);
  }
  return sixVolume / 6;
}

struct NewtonResult
{
  bool converged = false;
  double pcoords[3] = { 0, 0, 0 };
};

// Solves x(pcoords) = p by Newton–Raphson from `start`.
NewtonResult newton(CellType type, const double pts[8][3], const double p[3], const double start[3],
  double cellScale)
{
  NewtonResult result;
  double pc[3] = { start[0], start[1], start[2] };
  const double pMax = std::max({ std::abs(p[0]), std::abs(p[1]), std::abs(p[2]) });
  // Below this the residual is rounding noise: further steps cannot improve pcoords.
  const double residualFloor = 16 * kEpsilon * (pMax + cellScale);
  // Against the corners' edge products, not the longest edge cubed: a needle of a graded mesh (two sides a
  // millionth of the third) has a sound Jacobian far below that cube.
  const double singular = kSingularJacobian * cornerEdgeProduct(type, pts);
  for (int iteration = 0; iteration < kMaxNewtonIterations; ++iteration)
  {
    double step[3], residual = 0;
    if (!newtonStep(type, pts, p, pc, singular, step, &residual))
      return result;
    for (int a = 0; a < 3; ++a)
    {
      pc[a] -= step[a];
      if (!(std::abs(pc[a]) <= kDivergedPcoord))
        return result;
    }
    const double stepSize = std::max({ std::abs(step[0]), std::abs(step[1]), std::abs(step[2]) });
    if (stepSize < kNewtonTolerance || residual <= residualFloor)
    {
      result.converged = true;
      std::copy(pc, pc + 3, result.pcoords);
      return result;
    }
  }
  return result;
}

void finish(CellType type, std::size_t cell, CellLocation& out)
{
  shapeFunctions(type, out.pcoords, out.weights);
  out.margin = parametricMargin(type, out.pcoords);
  out.cell = out.margin >= -kInsideTolerance ? static_cast<std::int64_t>(cell) : -1;
}

} // namespace

bool newtonStep(CellType type, const double pts[8][3], const double p[3], const double pcoords[3], double singular,
  double step[3], double* residual)
{
  const int n = vertexCount(type);
  double w[8], d[3][8];
  shapeFunctions(type, pcoords, w);
  shapeDerivatives(type, pcoords, d);
  double f[3] = { -p[0], -p[1], -p[2] };
  double col[3][3] = { { 0, 0, 0 }, { 0, 0, 0 }, { 0, 0, 0 } }; // col[a] = dx/dpcoord_a
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k)
    {
      f[k] += w[i] * pts[i][k];
      for (int a = 0; a < 3; ++a)
        col[a][k] += d[a][i] * pts[i][k];
    }
  if (residual)
    *residual = std::max({ std::abs(f[0]), std::abs(f[1]), std::abs(f[2]) });
  const double det = det3(col[0], col[1], col[2]);
  if (!(std::abs(det) > singular)) // also catches NaN
    return false;
  // Cramer's rule for J * step = f.
  step[0] = det3(f, col[1], col[2]) / det;
  step[1] = det3(col[0], f, col[2]) / det;
  step[2] = det3(col[0], col[1], f) / det;
  return true;
}

void gatherPoints(const Mesh& mesh, std::size_t cell, double pts[8][3])
{
  const std::int64_t* ids = mesh.cellPoints(cell);
  const int n = static_cast<int>(mesh.cellSize(cell));
  for (int i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a)
      pts[i][a] = pointOf(mesh, ids[i])[a];
}

// ---- Parametric conventions ----

void shapeFunctions(CellType type, const double pc[3], double w[8])
{
  const double r = pc[0], s = pc[1], t = pc[2];
  switch (type)
  {
    case CellType::Tetra:
      w[0] = 1 - r - s - t;
      w[1] = r;
      w[2] = s;
      w[3] = t;
      return;
    case CellType::Pyramid: // VTK 9.2: a hexahedron whose top face collapses onto the apex
      w[0] = (1 - r) * (1 - s) * (1 - t);
      w[1] = r * (1 - s) * (1 - t);
      w[2] = r * s * (1 - t);
      w[3] = (1 - r) * s * (1 - t);
      w[4] = t;
      return;
    case CellType::Wedge:
      w[0] = (1 - r - s) * (1 - t);
      w[1] = r * (1 - t);
      w[2] = s * (1 - t);
      w[3] = (1 - r - s) * t;
      w[4] = r * t;
      w[5] = s * t;
      return;
    case CellType::Hexahedron:
      w[0] = (1 - r) * (1 - s) * (1 - t);
      w[1] = r * (1 - s) * (1 - t);
      w[2] = r * s * (1 - t);
      w[3] = (1 - r) * s * (1 - t);
      w[4] = (1 - r) * (1 - s) * t;
      w[5] = r * (1 - s) * t;
      w[6] = r * s * t;
      w[7] = (1 - r) * s * t;
      return;
  }
  throw std::invalid_argument("shapeFunctions: unsupported cell type");
}

void shapeDerivatives(CellType type, const double pc[3], double d[3][8])
{
  const double r = pc[0], s = pc[1], t = pc[2];
  switch (type)
  {
    case CellType::Tetra:
    {
      const double dr[4] = { -1, 1, 0, 0 }, ds[4] = { -1, 0, 1, 0 }, dt[4] = { -1, 0, 0, 1 };
      for (int i = 0; i < 4; ++i)
      {
        d[0][i] = dr[i];
        d[1][i] = ds[i];
        d[2][i] = dt[i];
      }
      return;
    }
    case CellType::Pyramid:
    {
      const double dr[5] = { -(1 - s) * (1 - t), (1 - s) * (1 - t), s * (1 - t), -s * (1 - t), 0 };
      const double ds[5] = { -(1 - r) * (1 - t), -r * (1 - t), r * (1 - t), (1 - r) * (1 - t), 0 };
      const double dt[5] = { -(1 - r) * (1 - s), -r * (1 - s), -r * s, -(1 - r) * s, 1 };
      for (int i = 0; i < 5; ++i)
      {
        d[0][i] = dr[i];
        d[1][i] = ds[i];
        d[2][i] = dt[i];
      }
      return;
    }
    case CellType::Wedge:
    {
      const double dr[6] = { -(1 - t), 1 - t, 0, -t, t, 0 };
      const double ds[6] = { -(1 - t), 0, 1 - t, -t, 0, t };
      const double dt[6] = { -(1 - r - s), -r, -s, 1 - r - s, r, s };
      for (int i = 0; i < 6; ++i)
      {
        d[0][i] = dr[i];
        d[1][i] = ds[i];
        d[2][i] = dt[i];
      }
      return;
    }
    case CellType::Hexahedron:
    {
      const double rm = 1 - r, sm = 1 - s, tm = 1 - t;
      const double dr[8] = { -sm * tm, sm * tm, s * tm, -s * tm, -sm * t, sm * t, s * t, -s * t };
      const double ds[8] = { -rm * tm, -r * tm, r * tm, rm * tm, -rm * t, -r * t, r * t, rm * t };
      const double dt[8] = { -rm * sm, -r * sm, -r * s, -rm * s, rm * sm, r * sm, r * s, rm * s };
      for (int i = 0; i < 8; ++i)
      {
        d[0][i] = dr[i];
        d[1][i] = ds[i];
        d[2][i] = dt[i];
      }
      return;
    }
  }
  throw std::invalid_argument("shapeDerivatives: unsupported cell type");
}

void parametricCenter(CellType type, double pc[3])
{
  switch (type)
  {
    case CellType::Tetra: pc[0] = pc[1] = pc[2] = 0.25; return;
    case CellType::Pyramid: pc[0] = pc[1] = 0.4; pc[2] = 0.2; return;
    case CellType::Wedge: pc[0] = pc[1] = 1.0 / 3.0; pc[2] = 0.5; return;
    case CellType::Hexahedron: pc[0] = pc[1] = pc[2] = 0.5; return;
  }
  throw std::invalid_argument("parametricCenter: unsupported cell type");
}

void parametricVertex(CellType type, int vertex, double pc[3])
{
  static const double tet[4][3] = { { 0, 0, 0 }, { 1, 0, 0 }, { 0, 1, 0 }, { 0, 0, 1 } };
  static const double pyramid[5][3] = { { 0, 0, 0 }, { 1, 0, 0 }, { 1, 1, 0 }, { 0, 1, 0 }, { 0, 0, 1 } };
  static const double wedge[6][3] = { { 0, 0, 0 }, { 1, 0, 0 }, { 0, 1, 0 }, { 0, 0, 1 }, { 1, 0, 1 },
    { 0, 1, 1 } };
  static const double hex[8][3] = { { 0, 0, 0 }, { 1, 0, 0 }, { 1, 1, 0 }, { 0, 1, 0 }, { 0, 0, 1 },
    { 1, 0, 1 }, { 1, 1, 1 }, { 0, 1, 1 } };
  if (vertex < 0 || vertex >= vertexCount(type))
    throw std::invalid_argument("parametricVertex: vertex out of range");
  const double* v = type == CellType::Tetra ? tet[vertex]
    : type == CellType::Pyramid             ? pyramid[vertex]
    : type == CellType::Wedge               ? wedge[vertex]
                                            : hex[vertex];
  std::copy(v, v + 3, pc);
}

double parametricMargin(CellType type, const double pc[3])
{
  const double r = pc[0], s = pc[1], t = pc[2];
  switch (type)
  {
    case CellType::Tetra: return std::min({ r, s, t, 1 - r - s - t });
    case CellType::Wedge: return std::min({ r, s, 1 - r - s, t, 1 - t });
    case CellType::Pyramid:
    case CellType::Hexahedron: return std::min({ r, 1 - r, s, 1 - s, t, 1 - t });
  }
  throw std::invalid_argument("parametricMargin: unsupported cell type");
}

// ---- One cell ----

void evaluateLocation(const Mesh& mesh, std::size_t cell, const double pcoords[3], double x[3], double weights[8])
{
  const CellType type = mesh.cellType(cell);
  double w[8];
  shapeFunctions(type, pcoords, w);
  const std::int64_t* ids = mesh.cellPoints(cell);
  x[0] = x[1] = x[2] = 0;
  for (int i = 0; i < vertexCount(type); ++i)
    for (int a = 0; a < 3; ++a)
      x[a] += w[i] * pointOf(mesh, ids[i])[a];
  if (weights)
    std::copy(w, w + 8, weights);
}

namespace
{
bool isDegenerate(CellType type, const double pts[8][3], double* volume)
{
  const double v = volumeOf(type, pts);
  if (volume)
    *volume = v;
  return !(6 * std::abs(v) > kDegenerateVolume * cornerEdgeProduct(type, pts)); // 6 V: a tet's determinant
}
} // namespace

bool isDegenerate(const Mesh& mesh, std::size_t cell, double* volume)
{
  double pts[8][3];
  gatherPoints(mesh, cell, pts);
  return isDegenerate(mesh.cellType(cell), pts, volume);
}

bool evaluatePosition(const Mesh& mesh, std::size_t cell, const double p[3], CellLocation& out)
{
  out = CellLocation{};
  double pts[8][3]; // gathered once for the degenerate-cell rule and the solve
  gatherPoints(mesh, cell, pts);
  const CellType type = mesh.cellType(cell);
  if (isDegenerate(type, pts, nullptr))
    return false;
  return evaluateSoundPosition(type, pts, cell, p, out, nullptr);
}

bool evaluateSoundPosition(const Mesh& mesh, std::size_t cell, const double p[3], CellLocation& out, const double* guess)
{
  double pts[8][3];
  gatherPoints(mesh, cell, pts);
  return evaluateSoundPosition(mesh.cellType(cell), pts, cell, p, out, guess);
}

bool evaluateSoundPosition(CellType type, const double pts[8][3], std::size_t cell, const double p[3],
  CellLocation& out, const double* guess)
{
  out = CellLocation{};
  const double scale = longestEdgeOf(type, pts);

  if (type == CellType::Tetra)
  {
    // Barycentric: p - p0 = r (p1 - p0) + s (p2 - p0) + t (p3 - p0); either orientation.
    static const int axes[3] = { 1, 2, 3 };
    solveInFrame([&](int i) { return pts[i]; }, axes, p, out.pcoords);
    if (!std::isfinite(out.pcoords[0] + out.pcoords[1] + out.pcoords[2]))
    {
      out = CellLocation{};
      return false;
    }
    finish(type, cell, out);
    return out.cell >= 0;
  }

  if (type == CellType::Pyramid && distance(p, pts[4]) <= kInsideTolerance * scale)
  {
    // At the apex r and s are undefined (the Jacobian vanishes); VTK answers (0, 0, 1) too.
    out.pcoords[0] = out.pcoords[1] = 0;
    out.pcoords[2] = 1;
    finish(type, cell, out);
    return true;
  }

  double start[3];
  parametricCenter(type, start);
  NewtonResult solved;
  if (guess)
    solved = newton(type, pts, p, guess, scale);
  if (!solved.converged)
    solved = newton(type, pts, p, start, scale);
  for (int corner = 0; !solved.converged && corner < vertexCount(type); ++corner)
  {
    double centre[3], vertex[3];
    parametricCenter(type, centre);
    parametricVertex(type, corner, vertex);
    for (int a = 0; a < 3; ++a)
      start[a] = vertex[a] + kRestartPull * (centre[a] - vertex[a]);
    solved = newton(type, pts, p, start, scale);
  }
  if (!solved.converged)
    return false;
  std::copy(solved.pcoords, solved.pcoords + 3, out.pcoords);
  finish(type, cell, out);
  return out.cell >= 0;
}

double cellVolume(const Mesh& mesh, std::size_t cell)
{
  double pts[8][3];
  gatherPoints(mesh, cell, pts);
  return volumeOf(mesh.cellType(cell), pts);
}

double longestEdge(const Mesh& mesh, std::size_t cell)
{
  double pts[8][3];
  gatherPoints(mesh, cell, pts);
  return longestEdgeOf(mesh.cellType(cell), pts);
}

double minCornerJacobian(const Mesh& mesh, std::size_t cell)
{
  const CellType type = mesh.cellType(cell);
  double pts[8][3];
  gatherPoints(mesh, cell, pts);
  const double scale = longestEdgeOf(type, pts);
  if (!(scale > 0))
    return 0;
  int cornerCount = 0;
  const int(*corners)[3] = cornerEdges(type, cornerCount);
  double smallest = std::numeric_limits<double>::infinity();
  for (int c = 0; c < cornerCount; ++c)
    smallest = std::min(smallest, tetDet(pts[c], pts[corners[c][0]], pts[corners[c][1]], pts[corners[c][2]]));
  return smallest / (scale * scale * scale);
}

// ---- Whole mesh ----

ReferenceLocator::ReferenceLocator(const Mesh& mesh, double cellsPerBin)
  : mesh_(mesh)
{
  mesh_.validate();
  const std::size_t cellCount = mesh_.cellCount();
  if (cellCount > std::numeric_limits<std::uint32_t>::max())
    throw InvalidMesh("ReferenceLocator: too many cells");

  // Boxes grown by the inside tolerance (in world units) so that points the parametric test accepts
  // are never culled first; kept in float, rounded outwards (half the bytes; the cull stays conservative).
  cellBoxes_.resize(6 * cellCount);
  for (int a = 0; a < 3; ++a)
  {
    bounds_.lo[a] = std::numeric_limits<double>::infinity();
    bounds_.hi[a] = -std::numeric_limits<double>::infinity();
  }
  auto down = [](double v) {
    float f = static_cast<float>(v);
    return double(f) > v ? std::nextafter(f, -std::numeric_limits<float>::infinity()) : f;
  };
  auto up = [](double v) {
    float f = static_cast<float>(v);
    return double(f) < v ? std::nextafter(f, std::numeric_limits<float>::infinity()) : f;
  };
  // Slices of cells on threads of their own (the boxes, then the bin lists): ascending cell ranges, so
  // that the lists come out in ascending order as they would on one thread.
  const unsigned slices = static_cast<unsigned>(std::clamp<std::size_t>(cellCount / 65536, 1, std::max(1u, std::thread::hardware_concurrency())));
  std::vector<Bounds> sliceBounds(slices, bounds_);
  parallelRanges(cellCount, slices, [&](unsigned t, std::size_t begin, std::size_t end) {
    Bounds& bounds = sliceBounds[t];
    for (std::size_t c = begin; c < end; ++c)
    {
      double box[6];
      const std::int64_t* ids = mesh_.cellPoints(c);
      for (int a = 0; a < 3; ++a)
        box[a] = box[3 + a] = pointOf(mesh_, ids[0])[a];
      for (std::int64_t i = 1; i < mesh_.cellSize(c); ++i)
        for (int a = 0; a < 3; ++a)
        {
          box[a] = std::min(box[a], pointOf(mesh_, ids[i])[a]);
          box[3 + a] = std::max(box[3 + a], pointOf(mesh_, ids[i])[a]);
        }
      double size = 0, magnitude = 0;
      for (int a = 0; a < 3; ++a)
      {
        size = std::max(size, box[3 + a] - box[a]);
        magnitude = std::max({ magnitude, std::abs(box[a]), std::abs(box[3 + a]) });
      }
      const double slack = 4 * kInsideTolerance * size + 16 * kEpsilon * magnitude;
      float* stored = cellBoxes_.data() + 6 * c;
      for (int a = 0; a < 3; ++a)
      {
        stored[a] = down(box[a] - slack);
        stored[3 + a] = up(box[3 + a] + slack);
        // (Beyond float's range a box is infinite, which still culls nothing it should not; the bounds
        // stay finite.)
        bounds.lo[a] = std::min(bounds.lo[a], std::isfinite(stored[a]) ? double(stored[a]) : box[a] - slack);
        bounds.hi[a] = std::max(bounds.hi[a], std::isfinite(stored[3 + a]) ? double(stored[3 + a]) : box[3 + a] + slack);
      }
    }
  });
  for (const Bounds& b : sliceBounds)
    for (int a = 0; a < 3; ++a)
    {
      bounds_.lo[a] = std::min(bounds_.lo[a], b.lo[a]);
      bounds_.hi[a] = std::max(bounds_.hi[a], b.hi[a]);
    }

  // About cellsPerBin cells per bin, bins as close to cubes as the bounds allow.
  const double targetBins = std::max(1.0, static_cast<double>(cellCount) / std::max(cellsPerBin, 1e-3));
  double extent[3];
  binGrid(bounds_, targetBins, resolution_, extent);
  for (int a = 0; a < 3; ++a)
  {
    binSize_[a] = std::max(bounds_.extent(a), std::numeric_limits<double>::min()) / resolution_[a];
  }

  // Compressed bin lists: count, prefix-sum, fill (cells land in ascending order).
  const std::size_t binCount = static_cast<std::size_t>(resolution_[0]) * resolution_[1] * resolution_[2];
  binStart_.assign(binCount + 1, 0);
  auto binRange = [&](std::size_t c, int lo[3], int hi[3]) {
    const float* box = cellBoxes_.data() + 6 * c;
    for (int a = 0; a < 3; ++a)
    {
      lo[a] = binCoordinate(box[a], a);
      hi[a] = binCoordinate(box[3 + a], a);
    }
  };
  auto binIndex = [&](int i, int j, int k) {
    return static_cast<std::size_t>(i) + static_cast<std::size_t>(resolution_[0]) * (j + static_cast<std::size_t>(resolution_[1]) * k);
  };
  // A count per slice and bin, then each slice's cursor starts where the slices before it end in that bin.
  std::vector<std::vector<std::uint64_t>> cursor(slices, std::vector<std::uint64_t>(binCount, 0));
  auto forEachBin = [&](std::size_t c, auto&& f) {
    int lo[3], hi[3];
    binRange(c, lo, hi);
    for (int k = lo[2]; k <= hi[2]; ++k)
      for (int j = lo[1]; j <= hi[1]; ++j)
        for (int i = lo[0]; i <= hi[0]; ++i)
          f(binIndex(i, j, k));
  };
  parallelRanges(cellCount, slices, [&](unsigned t, std::size_t begin, std::size_t end) {
    std::vector<std::uint64_t>& count = cursor[t];
    for (std::size_t c = begin; c < end; ++c)
      forEachBin(c, [&](std::size_t bin) { ++count[bin]; });
  });
  std::uint64_t running = 0;
  for (std::size_t bin = 0; bin < binCount; ++bin)
  {
    binStart_[bin] = running;
    for (unsigned t = 0; t < slices; ++t)
    {
      const std::uint64_t n = cursor[t][bin];
      cursor[t][bin] = running;
      running += n;
    }
  }
  binStart_[binCount] = running;
  binCells_.resize(running);
  parallelRanges(cellCount, slices, [&](unsigned t, std::size_t begin, std::size_t end) {
    std::vector<std::uint64_t>& next = cursor[t];
    for (std::size_t c = begin; c < end; ++c)
      forEachBin(c, [&](std::size_t bin) { binCells_[next[bin]++] = static_cast<std::uint32_t>(c); });
  });
}

int ReferenceLocator::binCoordinate(double value, int axis) const
{
  // Clamped as a double first: a cast of an out-of-range double to int is undefined.
  const double index = std::floor((value - bounds_.lo[axis]) / binSize_[axis]);
  return static_cast<int>(std::clamp(index, 0.0, static_cast<double>(resolution_[axis] - 1)));
}

std::size_t ReferenceLocator::binOf(const double p[3]) const
{
  int index[3];
  for (int a = 0; a < 3; ++a)
    index[a] = binCoordinate(p[a], a);
  return static_cast<std::size_t>(index[0]) +
    static_cast<std::size_t>(resolution_[0]) * (index[1] + static_cast<std::size_t>(resolution_[1]) * index[2]);
}

CellLocation ReferenceLocator::locate(const double p[3]) const
{
  CellLocation best;
  for (int a = 0; a < 3; ++a)
    if (!(p[a] >= bounds_.lo[a] && p[a] <= bounds_.hi[a])) // also rejects NaN
      return best;
  const std::size_t bin = binOf(p);
  for (std::uint64_t i = binStart_[bin]; i < binStart_[bin + 1]; ++i)
  {
    const std::uint32_t c = binCells_[i];
    const float* box = cellBoxes_.data() + 6 * static_cast<std::size_t>(c);
    if (p[0] < box[0] || p[1] < box[1] || p[2] < box[2] || p[0] > box[3] || p[1] > box[4] || p[2] > box[5])
      continue;
    CellLocation candidate;
    if (evaluatePosition(mesh_, c, p, candidate) && (best.cell < 0 || candidate.margin > best.margin))
      best = candidate;
  }
  return best;
}

double interpolateScalars(const Mesh& mesh, const CellLocation& loc)
{
  if (loc.cell < 0)
    return -std::numeric_limits<double>::infinity();
  const auto cell = static_cast<std::size_t>(loc.cell);
  switch (mesh.association)
  {
    case ScalarAssociation::Cells: return mesh.scalars[cell];
    case ScalarAssociation::Points:
    {
      const std::int64_t* ids = mesh.cellPoints(cell);
      double value = 0;
      for (std::int64_t i = 0; i < mesh.cellSize(cell); ++i)
        value += loc.weights[i] * mesh.scalars[static_cast<std::size_t>(ids[i])];
      return value;
    }
    case ScalarAssociation::None: break;
  }
  return std::numeric_limits<double>::quiet_NaN();
}

double ReferenceLocator::interpolate(const CellLocation& loc) const
{
  return interpolateScalars(mesh_, loc);
}

} // namespace rqv::reference

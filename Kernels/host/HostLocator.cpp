#include "Kernels/host/HostLocator.h"

#include "Kernels/CellTopology.h"
#include "Kernels/Morton.h"
#include "Kernels/ParallelRanges.h"
#include "Kernels/Prefetch.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <thread>

namespace rqv
{

namespace
{

constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
constexpr int kFaceSlots = 6;
// The walk's guess at the way out where a cell's limit is too large to decide it (strongly warped faces):
// this far beyond a face's own plane (in units of the face's size), the point is taken to be outside; the
// walk's last test checks the guess.
constexpr double kClearExit = 0.05;

// A face's plane: a quad's through its vertex mean, normal to its diagonals; a triangle's through its
// centroid. |n| is twice the face's area either way.
void facePlane(const FaceTable& table, int f, const double pts[8][3], double n[3], double centre[3])
{
  const double* v[4];
  const int size = table.faceSize[f];
  for (int i = 0; i < size; ++i)
    v[i] = pts[table.vertex[f][i]];
  double a[3], b[3];
  for (int k = 0; k < 3; ++k)
  {
    a[k] = size == 4 ? v[2][k] - v[0][k] : v[1][k] - v[0][k];
    b[k] = size == 4 ? v[3][k] - v[1][k] : v[2][k] - v[0][k];
    centre[k] = size == 4 ? 0.25 * (v[0][k] + v[1][k] + v[2][k] + v[3][k]) : (v[0][k] + v[1][k] + v[2][k]) / 3.0;
  }
  n[0] = a[1] * b[2] - a[2] * b[1];
  n[1] = a[2] * b[0] - a[0] * b[2];
  n[2] = a[0] * b[1] - a[1] * b[0];
}

// Below this many points a batch is not worth a thread.
constexpr std::size_t kPointsPerThread = 4096;

double det3(const double* a, const double* b, const double* c)
{
  return a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) + a[2] * (b[0] * c[1] - b[1] * c[0]);
}

// p in the frame of vertex 0 and the edges to vertices axes[0..2] (Cramer's rule): a tet's exact
// parametric coordinates, another cell's affine estimate of them. Non-finite where the frame is flat.
template <class Vertices>
void solveInFrame(const Vertices& vertex, const int axes[3], const double p[3], double pcoords[3])
{
  const double* origin = vertex(0);
  double e[3][3], q[3];
  for (int k = 0; k < 3; ++k)
    for (int a = 0; a < 3; ++a)
      e[k][a] = vertex(axes[k])[a] - origin[a];
  for (int a = 0; a < 3; ++a)
    q[a] = p[a] - origin[a];
  const double det = det3(e[0], e[1], e[2]);
  pcoords[0] = det3(q, e[1], e[2]) / det;
  pcoords[1] = det3(e[0], q, e[2]) / det;
  pcoords[2] = det3(e[0], e[1], q) / det;
}

void solveInFrame(const double pts[8][3], const int axes[3], const double p[3], double pcoords[3])
{
  solveInFrame([&](int i) { return pts[i]; }, axes, p, pcoords);
}

void solveInFrame(const Mesh& mesh, std::size_t cell, const int axes[3], const double p[3], double pcoords[3])
{
  const std::int64_t* ids = mesh.cellPoints(cell);
  solveInFrame([&](int i) { return &mesh.points[3 * ids[i]]; }, axes, p, pcoords);
}

// The parametric axes of a cell's affine frame: the edges from vertex 0 to these vertices (VTK's order).
const int* frameAxes(CellType type)
{
  static const int tet[3] = { 1, 2, 3 }, wedge[3] = { 1, 2, 3 }, hex[3] = { 1, 3, 4 };
  return type == CellType::Hexahedron || type == CellType::Pyramid ? hex : type == CellType::Wedge ? wedge : tet;
}

// Whether a hex's or wedge's map from parametric coordinates is affine, so that its frame solve
// (solveInFrame) is its exact inverse and Newton has nothing to add. The map's non-affine terms are the
// differences below (a hex: the twist of its faces and of the whole cell; a wedge: top triangle against
// bottom); they move the solve's answer by at most about their size times the frame's inverse, bounded by
// L^2 / |det| (L the longest frame edge). Affine when that is below 1e-13 in parametric coordinates, a
// tenth of Newton's own step tolerance (1e-12) and far inside the inside test's 1e-9.
bool isAffine(const Mesh& mesh, std::size_t cell)
{
  const CellType type = mesh.cellType(cell);
  if (type != CellType::Hexahedron && type != CellType::Wedge)
    return false;
  const std::int64_t* ids = mesh.cellPoints(cell);
  auto x = [&](int i, int a) { return mesh.points[3 * ids[i] + a]; };
  double twist = 0, frame[3][3], longest = 0;
  const int* axes = frameAxes(type);
  for (int a = 0; a < 3; ++a)
  {
    for (int k = 0; k < 3; ++k)
      frame[k][a] = x(axes[k], a) - x(0, a);
    if (type == CellType::Hexahedron)
    {
      const double terms[4] = { x(0, a) - x(1, a) + x(2, a) - x(3, a), x(0, a) - x(1, a) + x(5, a) - x(4, a),
        x(0, a) - x(3, a) + x(7, a) - x(4, a), -x(0, a) + x(1, a) - x(2, a) + x(3, a) + x(4, a) - x(5, a) + x(6, a) - x(7, a) };
      for (double t : terms)
        twist = std::max(twist, std::abs(t));
    }
    else
      twist = std::max({ twist, std::abs(x(4, a) - x(3, a) - x(1, a) + x(0, a)), std::abs(x(5, a) - x(3, a) - x(2, a) + x(0, a)) });
  }
  for (int k = 0; k < 3; ++k)
    longest = std::max(longest, frame[k][0] * frame[k][0] + frame[k][1] * frame[k][1] + frame[k][2] * frame[k][2]);
  const double det = std::abs(det3(frame[0], frame[1], frame[2]));
  return det > 0 && twist * longest <= 1e-13 * det; // longest is L^2 already
}

// A face's point ids, ascending, padded with the largest id: equal keys are the same face.
std::array<std::int64_t, 4> faceKey(const Mesh& mesh, std::size_t cell, int face)
{
  const FaceTable& table = faceTable(mesh.cellType(cell));
  const std::int64_t* ids = mesh.cellPoints(cell);
  std::array<std::int64_t, 4> key = { std::numeric_limits<std::int64_t>::max(), std::numeric_limits<std::int64_t>::max(),
    std::numeric_limits<std::int64_t>::max(), std::numeric_limits<std::int64_t>::max() };
  for (int i = 0; i < table.faceSize[face]; ++i)
    key[i] = ids[table.vertex[face][i]];
  std::sort(key.begin(), key.begin() + table.faceSize[face]);
  return key;
}

} // namespace

int parametricConstraints(CellType type, const double pc[3], double c[6])
{
  const double r = pc[0], s = pc[1], t = pc[2];
  switch (type)
  {
    case CellType::Tetra:
      c[0] = r, c[1] = s, c[2] = t, c[3] = 1 - r - s - t;
      return 4;
    case CellType::Wedge:
      c[0] = r, c[1] = s, c[2] = 1 - r - s, c[3] = t, c[4] = 1 - t;
      return 5;
    case CellType::Pyramid:
    case CellType::Hexahedron:
      c[0] = r, c[1] = 1 - r, c[2] = s, c[3] = 1 - s, c[4] = t, c[5] = 1 - t;
      return 6;
  }
  return 0;
}

int constraintFace(CellType type, int constraint)
{
  // Read off VTK's face lists (CellTopology.cpp) and parametric vertices; TestHostLocator checks them.
  static const int tet[4] = { 2, 0, 3, 1 };
  static const int wedge[5] = { 4, 2, 3, 0, 1 };
  static const int pyramid[6] = { 4, 2, 1, 3, 0, -1 };
  static const int hex[6] = { 0, 1, 2, 3, 4, 5 };
  switch (type)
  {
    case CellType::Tetra: return tet[constraint];
    case CellType::Wedge: return wedge[constraint];
    case CellType::Pyramid: return pyramid[constraint];
    case CellType::Hexahedron: return hex[constraint];
  }
  return -1;
}

// The tet step record's neighbour slot of each tet face: constraintFace's inverse, derived from it so
// that the two cannot disagree.
const std::array<int, 4> kTetFaceSlot = [] {
  std::array<int, 4> slot{};
  for (int k = 0; k < 4; ++k)
    slot[std::size_t(constraintFace(CellType::Tetra, k))] = k;
  return slot;
}();

Mesh HostLocator::reordered(const Mesh& mesh, double origin[3], std::vector<std::uint32_t>& originalCell)
{
  mesh.validate();
  const Bounds b = meshBounds(mesh);
  // Its double coordinates relative to the box centre; 1e100: a cubed distance still fits.
  checkRepresentable(mesh, b, 53, 1e100, "the host's double");
  const std::size_t cellCount = mesh.cellCount();
  if (cellCount > std::numeric_limits<std::uint32_t>::max())
    throw InvalidMesh("HostLocator: too many cells");
  double scale[3];
  for (int a = 0; a < 3; ++a)
  {
    origin[a] = b.center(a);
    scale[a] = b.extent(a) > 0 ? 1.0 / b.extent(a) : 0.0;
  }
  // Cells sorted by the Morton code of their vertex mean.
  std::vector<std::uint32_t> codes(cellCount), codeScratch, orderScratch;
  originalCell.resize(cellCount);
  for (std::size_t c = 0; c < cellCount; ++c)
  {
    const std::int64_t* ids = mesh.cellPoints(c);
    const int size = mesh.cellSize(c);
    double mean[3] = { 0, 0, 0 };
    for (int i = 0; i < size; ++i)
      for (int a = 0; a < 3; ++a)
        mean[a] += mesh.points[3 * ids[i] + a];
    codes[c] = mortonCode30((mean[0] / size - b.lo[0]) * scale[0], (mean[1] / size - b.lo[1]) * scale[1],
      (mean[2] / size - b.lo[2]) * scale[2]);
    originalCell[c] = static_cast<std::uint32_t>(c);
  }
  radixSortByCode30(codes, originalCell, codeScratch, orderScratch);

  // Points numbered as the sorted cells first use them (then any no cell uses), so that a cell's points
  // lie near its record too. Each cell keeps its own vertex order: parametric coordinates are unchanged.
  Mesh copy;
  copy.cellOffsets.resize(cellCount + 1);
  copy.connectivity.resize(mesh.connectivity.size());
  copy.points.resize(mesh.points.size());
  const std::size_t pointCount = mesh.pointCount();
  std::vector<std::int64_t> localPoint(pointCount, -1);
  std::int64_t nextPoint = 0, offset = 0;
  auto takePoint = [&](std::int64_t id) {
    if (localPoint[id] < 0)
    {
      localPoint[id] = nextPoint;
      for (int a = 0; a < 3; ++a)
        copy.points[3 * nextPoint + a] = mesh.points[3 * id + a] - origin[a];
      ++nextPoint;
    }
    return localPoint[id];
  };
  for (std::size_t c = 0; c < cellCount; ++c)
  {
    const std::size_t from = originalCell[c];
    copy.cellOffsets[c] = offset;
    const std::int64_t* ids = mesh.cellPoints(from);
    for (int i = 0; i < mesh.cellSize(from); ++i)
      copy.connectivity[offset++] = takePoint(ids[i]);
  }
  copy.cellOffsets[cellCount] = offset;
  for (std::size_t id = 0; id < pointCount; ++id)
    takePoint(std::int64_t(id));
  return copy;
}

HostLocator::HostLocator(const Mesh& mesh, unsigned threadCount)
  : mesh_(reordered(mesh, origin_, originalCell_))
  , grid_(mesh_, kFallbackCellsPerBin)
{
  localCell_.resize(originalCell_.size());
  for (std::size_t c = 0; c < originalCell_.size(); ++c)
    localCell_[originalCell_[c]] = static_cast<std::uint32_t>(c);
  threads_ = threadCount ? threadCount : std::max(1u, std::thread::hardware_concurrency());
  const std::size_t cellCount = mesh_.cellCount();
  const std::size_t pointCount = mesh_.pointCount();

  flags_.assign(cellCount, 0);
  parallelRanges(cellCount, threads_, [&](unsigned, std::size_t begin, std::size_t end) {
    for (std::size_t c = begin; c < end; ++c)
    {
      double volume = 0;
      const bool degenerate = reference::isDegenerate(mesh_, c, &volume);
      flags_[c] = static_cast<std::uint8_t>((degenerate ? kDegenerate : 0) | (volume < 0 ? kInverted : 0) |
        (!degenerate && isAffine(mesh_, c) ? kAffine : 0));
    }
  });

  // Face neighbours: every face filed under its smallest point id (found once for both filing passes,
  // 24 bytes a cell while it lasts), then matched within each point's (short) list. Linear in the mesh,
  // where one global sort of all faces would not be.
  if (pointCount > std::numeric_limits<std::uint32_t>::max())
    throw InvalidMesh("HostLocator: too many points");
  std::vector<std::uint64_t> start(pointCount + 1, 0);
  std::vector<std::uint32_t> faceOwner(kFaceSlots * cellCount);
  parallelRanges(cellCount, threads_, [&](unsigned, std::size_t begin, std::size_t end) {
    for (std::size_t c = begin; c < end; ++c)
    {
      const FaceTable& table = faceTable(mesh_.cellType(c));
      const std::int64_t* ids = mesh_.cellPoints(c);
      for (int f = 0; f < table.faceCount; ++f)
      {
        std::int64_t smallest = ids[table.vertex[f][0]];
        for (int i = 1; i < table.faceSize[f]; ++i)
          smallest = std::min(smallest, ids[table.vertex[f][i]]);
        faceOwner[kFaceSlots * c + f] = static_cast<std::uint32_t>(smallest);
      }
    }
  });
  for (std::size_t c = 0; c < cellCount; ++c)
    for (int f = 0; f < faceTable(mesh_.cellType(c)).faceCount; ++f)
      ++start[faceOwner[kFaceSlots * c + f] + 1];
  for (std::size_t i = 0; i < pointCount; ++i)
    start[i + 1] += start[i];
  std::vector<std::uint64_t> faces(start[pointCount]); // cell * kFaceSlots + face
  {
    std::vector<std::uint64_t> cursor(start.begin(), start.end() - 1);
    for (std::size_t c = 0; c < cellCount; ++c)
      for (int f = 0; f < faceTable(mesh_.cellType(c)).faceCount; ++f)
        faces[cursor[faceOwner[kFaceSlots * c + f]]++] = c * kFaceSlots + f;
  }
  faceOwner = {};
  neighbours_.assign(kFaceSlots * cellCount, kNone);
  parallelRanges(pointCount, threads_, [&](unsigned, std::size_t begin, std::size_t end) {
    std::vector<std::pair<std::array<std::int64_t, 4>, std::uint64_t>> list;
    for (std::size_t point = begin; point < end; ++point)
    {
      list.clear();
      for (std::uint64_t i = start[point]; i < start[point + 1]; ++i)
        list.emplace_back(faceKey(mesh_, faces[i] / kFaceSlots, int(faces[i] % kFaceSlots)), faces[i]);
      std::sort(list.begin(), list.end());
      for (std::size_t i = 0; i < list.size();)
      {
        std::size_t j = i + 1;
        while (j < list.size() && list[j].first == list[i].first)
          ++j;
        if (j - i == 2) // exactly two cells: a shared face; one (boundary) or more (non-manifold): none
        {
          neighbours_[list[i].second] = static_cast<std::uint32_t>(list[i + 1].second / kFaceSlots);
          neighbours_[list[i + 1].second] = static_cast<std::uint32_t>(list[i].second / kFaceSlots);
        }
        i = j;
      }
    }
  });
  // The step a mesh walks by: all or mostly tets, the tet records, with the other cells' face planes in
  // the same 128 bytes (on a mixed mesh of mostly tets 1.5 to 1.9x faster queries than the exact test in
  // every cell, and the planes of its other cells 1.15 to 1.8x more); mostly other cells, the float face
  // planes alone (hexes 1.45x, wedges 1.3x faster random queries than the exact test).
  std::size_t tets = 0;
  for (std::size_t c = 0; c < cellCount; ++c)
    tets += mesh_.cellType(c) == CellType::Tetra ? 1 : 0;
  allTets_ = tets == cellCount;
  if (2 * tets > cellCount)
    buildTetSteps();
  else
    buildFacePlanes();
  buildSeeds();
}

void HostLocator::buildTetSteps()
{
  const std::size_t cellCount = mesh_.cellCount();
  tetSteps_.resize(cellCount);
  parallelRanges(cellCount, threads_, [&](unsigned, std::size_t begin, std::size_t end) {
    for (std::size_t c = begin; c < end; ++c)
    {
      if (mesh_.cellType(c) != CellType::Tetra)
      {
        // The cell's face planes and neighbours in face order; the exact test where the planes cannot tell.
        planesOf(c, tetSteps_[c].other);
        continue;
      }
      TetStep& step = tetSteps_[c].tet;
      flags_[c] |= kTetStep;
      const std::int64_t* ids = mesh_.cellPoints(c);
      double e[3][3];
      for (int a = 0; a < 3; ++a)
        step.origin[a] = mesh_.points[3 * ids[0] + a];
      for (int k = 0; k < 3; ++k)
        for (int a = 0; a < 3; ++a)
          e[k][a] = mesh_.points[3 * ids[k + 1] + a] - step.origin[a];
      // The inverse of the edge matrix: its rows are the other two edges' cross products over the volume.
      const double det = det3(e[0], e[1], e[2]);
      for (int row = 0; row < 3; ++row)
      {
        const double* u = e[(row + 1) % 3];
        const double* w = e[(row + 2) % 3];
        step.inverse[3 * row + 0] = (u[1] * w[2] - u[2] * w[1]) / det;
        step.inverse[3 * row + 1] = (u[2] * w[0] - u[0] * w[2]) / det;
        step.inverse[3 * row + 2] = (u[0] * w[1] - u[1] * w[0]) / det;
      }
      if (flags_[c] & kDegenerate) // no direction: the walk hands the point to the grid
        std::fill(step.inverse, step.inverse + 9, std::numeric_limits<double>::quiet_NaN());
      for (int k = 0; k < 4; ++k)
        step.neighbour[k] = neighbours_[kFaceSlots * c + constraintFace(CellType::Tetra, k)];
      step.neighbour[4] = step.neighbour[5] = kNone;
      step.unused = 0;
      step.meshCell = originalCell_[c];
    }
  });
  neighbours_ = {};
}

void HostLocator::buildFacePlanes()
{
  const std::size_t cellCount = mesh_.cellCount();
  facePlanes_.resize(cellCount);
  parallelRanges(cellCount, threads_, [&](unsigned, std::size_t begin, std::size_t end) {
    for (std::size_t c = begin; c < end; ++c)
      planesOf(c, facePlanes_[c]);
  });
  neighbours_ = {};
}

void HostLocator::planesOf(std::size_t c, FacePlanes& planes) const
{
  for (int f = 0; f < 6; ++f)
  {
    planes.normal[f][0] = planes.normal[f][1] = planes.normal[f][2] = 0.0f;
    planes.offset[f] = std::numeric_limits<float>::infinity();
    planes.neighbour[f] = neighbours_[kFaceSlots * c + f];
  }
  planes.limit = -std::numeric_limits<float>::infinity();
  planes.meshCell = originalCell_[c];
  if (flags_[c] & kDegenerate)
    return;
  const CellType type = mesh_.cellType(c);
  double pts[8][3];
  reference::gatherPoints(mesh_, c, pts);
  const FaceTable& table = faceTable(type);
  const int corners = static_cast<int>(type); // a cell type is its corner count (Mesh.h)
  double extent = 0, centre[3] = { 0, 0, 0 }; // the vertex mean: the map at the parametric centre
  for (int i = 0; i < corners; ++i)
    for (int a = 0; a < 3; ++a)
    {
      extent = std::max(extent, std::abs(pts[i][a])); // bounds every point in the cell
      centre[a] += pts[i][a] / corners;
    }
  // How far the walk's float plane test can stray from the exact value for a point in the cell: the
  // point's conversion, the products and sums, the stored normal and offset, each at most 2^-24 of
  // |normal| |p| or |offset|, and |p| <= extent in the cell; 16 of that is ample.
  auto rounding = [&](int f) {
    const float* normal = planes.normal[f];
    return 16 * std::ldexp(1.0, -24) *
      ((std::abs(normal[0]) + std::abs(normal[1]) + std::abs(normal[2])) * extent + std::abs(double(planes.offset[f])));
  };
  auto along = [&](int f, const double x[3]) { // x along the stored normal, exactly
    const float* normal = planes.normal[f];
    return double(normal[0]) * x[0] + double(normal[1]) * x[1] + double(normal[2]) * x[2];
  };
  auto height = [&](int f, const double x[3]) { return along(f, x) - double(planes.offset[f]); };
  const double orientation = (flags_[c] & kInverted) ? -1.0 : 1.0;
  bool allFaces = true;
  for (int f = 0; f < table.faceCount; ++f)
  {
    double n[3], faceCentre[3];
    facePlane(table, f, pts, n, faceCentre);
    const double length = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (!(length > 0))
    {
      allFaces = false;
      continue; // no plane: it bounds nothing (offset +inf)
    }
    const double scale = orientation / (length * std::sqrt(length));
    for (int a = 0; a < 3; ++a)
      planes.normal[f][a] = static_cast<float>(n[a] * scale);
    // The plane moved inwards until the face's corners are all at least the rounding above it: the plane
    // test is bilinear on a bilinear face (affine on a triangle), so the whole face then is, however warped.
    double lowest = std::numeric_limits<double>::infinity();
    for (int i = 0; i < table.faceSize[f]; ++i)
      lowest = std::min(lowest, along(f, pts[table.vertex[f][i]]));
    planes.offset[f] = static_cast<float>(lowest);
    for (int tries = 0; tries < 64; ++tries) // (the rounding grows with the offset: a few steps down suffice)
    {
      bool above = true;
      for (int i = 0; above && i < table.faceSize[f]; ++i)
        above = height(f, pts[table.vertex[f][i]]) >= rounding(f);
      if (above)
        break;
      planes.offset[f] = std::nextafter(planes.offset[f] - float(rounding(f)), -std::numeric_limits<float>::infinity());
    }
  }
  // Outside: the cell lies in its corners' convex hull (every linear cell's shape functions are >= 0 and
  // sum to 1), so a point in it is nowhere higher on a plane than the highest corner, and the float test not
  // higher than that plus its rounding. Above `limit` on a face, the point is outside.
  double limit = 0;
  bool anyFace = false;
  for (int f = 0; f < table.faceCount; ++f)
  {
    if (!std::isfinite(planes.offset[f]))
      continue;
    anyFace = true;
    for (int i = 0; i < corners; ++i)
      limit = std::max(limit, height(f, pts[i]) + rounding(f));
  }
  if (!anyFace)
    return; // -inf: no shortcut either way
  // Inside: a point the float test puts below 0 on every plane is below the rounding exactly. That region
  // is convex, hence connected, and meets no face (each is at least the rounding above its plane), so it
  // lies wholly inside or wholly outside the cell (the image of the parametric cell under a map whose
  // Jacobian does not vanish, here taken from its corners, has its boundary in the faces' images). Where it
  // holds the cell's centre, checked here with room for the rounding, it lies inside.
  bool inside = allFaces && (type == CellType::Hexahedron || type == CellType::Wedge) && !(flags_[c] & kInverted) &&
    reference::minCornerJacobian(mesh_, c) > 0;
  for (int f = 0; inside && f < table.faceCount; ++f)
    inside = height(f, centre) < -rounding(f);
  // Rounded up: the float limit is then at least the proven one.
  float stored = static_cast<float>(limit);
  if (double(stored) < limit)
    stored = std::nextafter(stored, std::numeric_limits<float>::infinity());
  planes.limit = inside ? stored : -stored;
}

std::size_t HostLocator::affineCellCount() const
{
  return static_cast<std::size_t>(std::count_if(flags_.begin(), flags_.end(), [](std::uint8_t f) { return (f & kAffine) != 0; }));
}

std::size_t HostLocator::steppedTetCount() const
{
  std::size_t count = 0;
  for (std::size_t c = 0; c < tetSteps_.size(); ++c)
    count += (flags_[c] & kTetStep) && tetSteps_[c].tet.inverse[0] == tetSteps_[c].tet.inverse[0] ? 1 : 0;
  return count;
}

std::uint32_t HostLocator::neighbourOf(std::size_t localCell, int face) const
{
  if (walkedAsTet(localCell))
    return tetSteps_[localCell].tet.neighbour[kTetFaceSlot[std::size_t(face)]];
  return planesRecord(localCell).neighbour[face];
}

void HostLocator::buildSeeds()
{
  // Four bins a cell over the mesh's box; each bin keeps the cell that holds its centre (kNone: none). With
  // the walks interleaved, each step saved pays for its 8 bytes a cell: on 1 M tets four bins walk 1.71
  // cells a random point against two's 1.87, 1.07 to 1.09x the pre-sorted rate; wedges 1.10x. Eight were
  // faster still on tets but not on wedges, for 16 bytes a cell more and a quarter more preparation.
  constexpr double kBinsPerCell = 4;
  const Bounds b = meshBounds(mesh_);
  double extent[3], largest = 0;
  for (int a = 0; a < 3; ++a)
    largest = std::max(largest, b.extent(a));
  if (!(largest > 0))
    largest = 1; // every point coincides: one bin, of any size
  for (int a = 0; a < 3; ++a)
    extent[a] = std::max(b.extent(a), 1e-6 * largest);
  seedEdge_ = std::cbrt(extent[0] * extent[1] * extent[2] / (kBinsPerCell * double(std::max<std::size_t>(1, mesh_.cellCount()))));
  std::size_t bins = 1;
  for (int a = 0; a < 3; ++a)
  {
    seedResolution_[a] = static_cast<int>(std::clamp(std::ceil(extent[a] / seedEdge_), 1.0, 1024.0));
    seedLo_[a] = b.lo[a];
    seedScale_[a] = seedResolution_[a] / extent[a];
    bins *= std::size_t(seedResolution_[a]);
  }
  std::vector<double> centres(3 * bins);
  for (std::size_t i = 0; i < bins; ++i)
  {
    const std::size_t index[3] = { i % seedResolution_[0], (i / seedResolution_[0]) % seedResolution_[1],
      i / (std::size_t(seedResolution_[0]) * seedResolution_[1]) };
    for (int a = 0; a < 3; ++a)
      centres[3 * i + a] = seedLo_[a] + (double(index[a]) + 0.5) / seedScale_[a] + origin_[a];
  }
  std::vector<std::int64_t> cells(bins);
  locate(centres.data(), bins, cells.data(), nullptr, true); // row order: each walk starts one bin away
  seeds_.resize(bins);
  for (std::size_t i = 0; i < bins; ++i)
    seeds_[i] = cells[i] < 0 ? kNone : localCell_[cells[i]];
}

std::size_t HostLocator::seedBin(const double p[3]) const
{
  std::size_t index[3];
  for (int a = 0; a < 3; ++a)
  {
    const double u = (p[a] - seedLo_[a]) * seedScale_[a];
    index[a] = u > 0 ? std::min(static_cast<std::size_t>(u), std::size_t(seedResolution_[a] - 1)) : 0;
  }
  return index[0] + std::size_t(seedResolution_[0]) * (index[1] + std::size_t(seedResolution_[1]) * index[2]);
}

std::int64_t HostLocator::neighbour(std::size_t cell, int face) const
{
  const std::uint32_t n = neighbourOf(localCell_[cell], face);
  return n == kNone ? -1 : static_cast<std::int64_t>(originalCell_[n]);
}

std::size_t HostLocator::memoryBytes() const
{
  return (mesh_.points.size() + mesh_.cellOffsets.size() + mesh_.connectivity.size()) * 8 +
    (neighbours_.size() + seeds_.size() + originalCell_.size() + localCell_.size()) * sizeof(std::uint32_t) + flags_.size() + tetSteps_.size() * sizeof(CellStep) + facePlanes_.size() * sizeof(FacePlanes) + grid_.memoryBytes();
}

bool HostLocator::test(std::size_t cell, const double p[3], reference::CellLocation& where, int& exitFace) const
{
  exitFace = -1;
  if (flags_[cell] & kDegenerate)
    return false;
  const CellType type = mesh_.cellType(cell);
  const bool solvedInFrame = type == CellType::Tetra || (flags_[cell] & kAffine);
  if (solvedInFrame)
  {
    // A tet: the reference's barycentric solve, without its per-call volume check (done once, above). An
    // affine hex or wedge: the same solve in its frame is the exact inverse (isAffine), no Newton.
    solveInFrame(mesh_, cell, frameAxes(type), p, where.pcoords);
    if (!std::isfinite(where.pcoords[0] + where.pcoords[1] + where.pcoords[2]))
      return false;
  }
  else
  {
    double pts[8][3]; // gathered once for the affine start and Newton
    reference::gatherPoints(mesh_, cell, pts);
    double guess[3];
    const bool guessed = affineGuess(type, pts, p, guess);
    if (reference::evaluateSoundPosition(type, pts, cell, p, where, guessed ? guess : nullptr))
      return true;
    if (!std::isfinite(where.margin)) // Newton failed: no direction
      return false;
  }

  double constraints[6];
  const int n = parametricConstraints(type, where.pcoords, constraints);
  int worst = -1;
  double margin = std::numeric_limits<double>::infinity();
  for (int k = 0; k < n; ++k)
    if (constraints[k] < margin) // NaN never is: no direction
      margin = constraints[k], worst = k;
  if (solvedInFrame && margin >= -reference::kInsideTolerance)
  {
    where.cell = static_cast<std::int64_t>(cell);
    where.margin = margin;
    return true;
  }
  // Leave by the most violated constraint's face; beyond the pyramid's apex, by the next most violated.
  if (worst >= 0 && constraintFace(type, worst) < 0)
  {
    worst = -1;
    margin = 0;
    for (int k = 0; k < n; ++k)
      if (constraintFace(type, k) >= 0 && constraints[k] < margin)
        margin = constraints[k], worst = k;
  }
  if (worst >= 0)
    exitFace = constraintFace(type, worst);
  return false;
}

bool HostLocator::affineGuess(CellType type, const double pts[8][3], const double p[3], double pcoords[3])
{
  // The cell's map taken as affine from vertex 0 along its three parametric axes (hex, pyramid: vertices
  // 1, 3, 4; wedge: 1, 2, 3): exact for parallelepipeds, where Newton then converges in one step, and
  // close for mildly distorted cells.
  const int axes[3] = { 1, type == CellType::Wedge ? 2 : 3, type == CellType::Wedge ? 3 : 4 };
  solveInFrame(pts, axes, p, pcoords);
  for (int a = 0; a < 3; ++a)
    if (!(pcoords[a] > -1 && pcoords[a] < 2)) // far off (or NaN): the centre is the better start
      return false;
  return true;
}

inline HostLocator::PlaneVerdict HostLocator::planeTest(const FacePlanes& planes, const float q[3], float threshold)
{
  PlaneVerdict verdict{ -1, planes.limit > 0 };
  float farthest = threshold;
  for (int f = 0; f < 6; ++f)
  {
    const float beyond = planes.normal[f][0] * q[0] + planes.normal[f][1] * q[1] + planes.normal[f][2] * q[2] - planes.offset[f];
    if (beyond > farthest)
      farthest = beyond, verdict.exitFace = f;
    verdict.inside = verdict.inside && beyond < 0;
  }
  return verdict;
}

bool HostLocator::outsideByPlanes(std::size_t cell, const double xyz[3]) const
{
  const std::size_t local = localCell_[cell];
  if (walkedAsTet(local))
    return false; // a tet's step decides exactly, without planes
  const FacePlanes& planes = planesRecord(local);
  const float q[3] = { float(xyz[0] - origin_[0]), float(xyz[1] - origin_[1]), float(xyz[2] - origin_[2]) };
  return planeTest(planes, q, std::abs(planes.limit)).exitFace >= 0;
}

HostLocator::Step HostLocator::walkStep(std::int64_t& current, const double p[3], reference::CellLocation& where,
  bool parametric, HostLocatorStatistics& statistics) const
{
  ++statistics.walkSteps;
  if (walkedAsTet(std::size_t(current)))
  {
    // The whole step from the tet's record, in double.
    const TetStep& s = tetSteps_[std::size_t(current)].tet;
    const double d[3] = { p[0] - s.origin[0], p[1] - s.origin[1], p[2] - s.origin[2] };
    double b[4];
    for (int k = 0; k < 3; ++k)
      b[k] = s.inverse[3 * k] * d[0] + s.inverse[3 * k + 1] * d[1] + s.inverse[3 * k + 2] * d[2];
    b[3] = 1.0 - b[0] - b[1] - b[2];
    if (!(b[3] == b[3])) // a degenerate tet: no direction
      return Step::Lost;
    int worst = 0;
    for (int k = 1; k < 4; ++k)
      if (b[k] < b[worst])
        worst = k;
    if (b[worst] >= -reference::kInsideTolerance)
    {
      for (int a = 0; a < 3; ++a)
        where.pcoords[a] = b[a];
      ++statistics.walked;
      return Step::Found;
    }
    return stepTo(current, s.neighbour[worst]);
  }
  {
    // The float planes: plainly beyond a face, leave by it without gathering the cell's points. Above the
    // record's limit the point is outside (FacePlanes); where the limit is large (strongly warped faces)
    // a guess decides instead, which the walk's last test checks: kClearExit beyond the face's own plane,
    // which lies up to half the limit above the stored one (a face's corners span at most the limit).
    // (Guessing from the stored plane alone left cells that held the point: 1.4x the steps on jittered hexes.)
    const FacePlanes& planes = planesRecord(std::size_t(current));
    const float q[3] = { float(p[0]), float(p[1]), float(p[2]) };
    const float limit = std::abs(planes.limit);
    const PlaneVerdict verdict = planeTest(planes, q, std::min(limit, float(kClearExit) + 0.5f * limit));
    if (verdict.exitFace >= 0)
      return stepTo(current, planes.neighbour[verdict.exitFace]);
    if (verdict.inside && !parametric)
    {
      // In the cell beyond doubt (planesOf), and only its id was asked for: no Newton.
      ++statistics.walked;
      ++statistics.insideByPlanes;
      return Step::Found;
    }
  }
  return Step::Exact;
}

HostLocator::Step HostLocator::exactStep(std::int64_t& current, const double p[3], reference::CellLocation& where,
  HostLocatorStatistics& statistics) const
{
  int exit = -1;
  if (test(std::size_t(current), p, where, exit))
  {
    ++statistics.walked;
    return Step::Found;
  }
  return stepTo(current, exit < 0 ? kNone : neighbourOf(std::size_t(current), exit));
}

HostLocator::Step HostLocator::stepTo(std::int64_t& current, std::uint32_t next)
{
  current = next == kNone ? -1 : std::int64_t(next);
  return next == kNone ? Step::Lost : Step::Moved;
}

void HostLocator::locateSequence(const double* xyz, std::size_t count, std::int64_t* cells, double* pcoords,
  HostLocatorStatistics& total, WalkStart& start) const
{
  // Counted here and added once: the threads' totals share a cache line, which every step's count would
  // otherwise pass between the cores.
  HostLocatorStatistics statistics;
  // A walk only pays while points are near each other: beyond a few bins the grid is quicker.
  const double* bin = grid_.binSize();
  const double jump = 4 * std::max({ bin[0], bin[1], bin[2] });
  // Each point's seed bin first; a point's seed is prefetched 16 points before its walk begins.
  std::vector<std::uint32_t> bins(seeds_.empty() ? 0 : count);
  for (std::size_t i = 0; i < bins.size(); ++i)
  {
    const double q[3] = { xyz[3 * i] - origin_[0], xyz[3 * i + 1] - origin_[1], xyz[3 * i + 2] - origin_[2] };
    bins[i] = static_cast<std::uint32_t>(seedBin(q));
  }
  // The record every step reads (128 bytes either kind; every cell has one). A record is nearly always a
  // cache miss (the walks' cells are near each other in memory, not next to each other), so several walks
  // take turns, a step each, and each step prefetches the record its walk reads next: the misses of
  // kLanes walks overlap instead of stalling one after another. Without seeds (while they are being
  // built) each walk starts from the last one's cell, so one walk runs at a time.
  const char* records = !tetSteps_.empty() ? reinterpret_cast<const char*>(tetSteps_.data())
                                           : reinterpret_cast<const char*>(facePlanes_.data());
  const std::size_t recordBytes = !tetSteps_.empty() ? sizeof(CellStep) : sizeof(FacePlanes);
  auto prefetchRecord = [&](std::int64_t cell) {
    prefetchLine(records + recordBytes * std::size_t(cell));
    prefetchLine(records + recordBytes * std::size_t(cell) + 64);
  };
  struct Lane
  {
    std::size_t index;
    std::int64_t current;
    int steps;
    int gather; // 0: the next turn steps; 1 to 3: the exact test's reads are being fetched
    double p[3];
    reference::CellLocation where;
    WalkStart last;
  };
  const int laneCount = bins.empty() ? 1 : kLanes;
  Lane lanes[kLanes];
  for (Lane& lane : lanes)
    lane.last = start;
  auto finish = [&](Lane& lane, std::int64_t found) {
    const std::size_t i = lane.index;
    // The mesh's id from the record the walk's last step read (in cache), not from originalCell_ (a miss).
    std::uint32_t meshCell = 0;
    if (found >= 0)
      std::memcpy(&meshCell, records + recordBytes * std::size_t(found) + offsetof(FacePlanes, meshCell), sizeof meshCell);
    cells[i] = found >= 0 ? std::int64_t(meshCell) : -1;
    if (pcoords)
      for (int a = 0; a < 3; ++a)
        pcoords[3 * i + a] = found >= 0 ? lane.where.pcoords[a] : 0.0;
    if (found >= 0)
    {
      lane.last.cell = found;
      for (int a = 0; a < 3; ++a) // (std::copy here was a call to memmove a point)
        lane.last.point[a] = lane.p[a];
      start = lane.last;
    }
  };
  auto fromGrid = [&](Lane& lane) { // where no walk can take the point: the reference's grid
    ++statistics.gridLookups;
    lane.where = grid_.locate(lane.p);
    finish(lane, lane.where.cell);
  };
  // Gives a lane the next point whose walk has a start; points without one are answered here. False when
  // no points are left.
  std::size_t next = 0;
  auto begin = [&](Lane& lane) {
    while (next < count)
    {
      const std::size_t i = next++;
      if (!bins.empty() && i + 16 < count)
        prefetchLine(&seeds_[bins[i + 16]]);
      lane.index = i;
      lane.where = reference::CellLocation{};
      for (int a = 0; a < 3; ++a)
        lane.p[a] = xyz[3 * i + a] - origin_[a];
      const double* p = lane.p;
      if (!(std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2])))
      {
        finish(lane, -1);
        continue;
      }
      std::int64_t current = lane.last.cell;
      const double fromLast = current < 0 ? HUGE_VAL
        : std::max({ std::abs(p[0] - lane.last.point[0]), std::abs(p[1] - lane.last.point[1]), std::abs(p[2] - lane.last.point[2]) });
      // Start from the lane's last cell found if it is nearer than the seed grid's bin centre, else from the seed.
      const std::uint32_t seed = bins.empty() || fromLast < 0.5 * seedEdge_ ? kNone : seeds_[bins[i]];
      if (seed != kNone)
        current = static_cast<std::int64_t>(seed);
      else if (fromLast > jump)
        current = -1;
      if (current < 0)
      {
        fromGrid(lane);
        continue;
      }
      lane.current = current;
      lane.steps = 0;
      lane.gather = 0;
      prefetchRecord(current);
      return true;
    }
    return false;
  };
  int live = 0;
  while (live < laneCount && begin(lanes[live]))
    ++live;
  while (live > 0)
    for (int k = 0; k < live;)
    {
      Lane& lane = lanes[k];
      Step step;
      if (lane.gather == 0)
        step = walkStep(lane.current, lane.p, lane.where, pcoords != nullptr, statistics);
      else if (lane.gather < 3)
      {
        // The exact test reads the cell's points through its offset and point ids: three dependent misses,
        // each prefetched a turn ahead (the offset when the planes could not tell, then the ids, then the
        // points), so that they too overlap the other walks' steps.
        const std::int64_t* ids = mesh_.cellPoints(std::size_t(lane.current));
        if (lane.gather == 1)
        {
          prefetchLine(ids);
          prefetchLine(ids + 7);
        }
        else
          for (int i = 0; i < mesh_.cellSize(std::size_t(lane.current)); ++i)
            prefetchLine(&mesh_.points[3 * std::size_t(ids[i])]);
        ++lane.gather;
        ++k;
        continue;
      }
      else
      {
        lane.gather = 0;
        step = exactStep(lane.current, lane.p, lane.where, statistics);
      }
      if (step == Step::Exact)
      {
        prefetchLine(&mesh_.cellOffsets[std::size_t(lane.current)]);
        lane.gather = 1;
        ++k;
        continue;
      }
      if (step == Step::Moved && ++lane.steps < kMaxWalkSteps)
      {
        prefetchRecord(lane.current);
        ++k;
        continue;
      }
      if (step == Step::Found)
        finish(lane, lane.current);
      else
        fromGrid(lane);
      if (begin(lane))
        ++k;
      else
        lanes[k] = lanes[--live]; // retired: the last live lane takes its place
    }
  statistics.points = count;
  total.add(statistics);
}

void HostLocator::locate(const double* xyz, std::size_t count, std::int64_t* cells, double* pcoords, bool spatialOrder)
{
  const unsigned threads = static_cast<unsigned>(std::min<std::size_t>(threads_, std::max<std::size_t>(1, count / kPointsPerThread)));
  // Buckets along the Morton curve over the grid's bounds (Kernels/Morton.h, mortonBucketOrder).
  std::vector<std::uint32_t> order;
  if (!spatialOrder && count >= kPointsPerThread && count <= std::numeric_limits<std::uint32_t>::max())
  {
    const Bounds& b = grid_.bounds();
    double lo[3], scale[3];
    for (int a = 0; a < 3; ++a)
    {
      lo[a] = origin_[a] + b.lo[a];
      scale[a] = b.extent(a) > 0 ? 1.0 / b.extent(a) : 0.0;
    }
    std::vector<std::uint32_t> buckets;
    std::vector<std::vector<std::uint32_t>> counts;
    order.resize(count);
    mortonBucketOrder(xyz, count, lo, scale, mortonBucketBits(count), order.data(), nullptr, buckets, counts, threads);
  }
  std::vector<HostLocatorStatistics> perThread(threads);
  parallelRanges(count, threads, [&](unsigned t, std::size_t begin, std::size_t end) {
    WalkStart start;
    if (order.empty())
    {
      locateSequence(xyz + 3 * begin, end - begin, cells + begin, pcoords ? pcoords + 3 * begin : nullptr, perThread[t], start);
      return;
    }
    // In sorted order through blocks small enough for L2: gathering the points first and scattering the
    // answers after keeps those random accesses out of the walk, where each would stall it.
    constexpr std::size_t kBlock = 2048;
    std::vector<double> blockPoints(3 * kBlock), blockPcoords(pcoords ? 3 * kBlock : 0);
    std::vector<std::int64_t> blockCells(kBlock);
    for (std::size_t first = begin; first < end; first += kBlock)
    {
      const std::size_t n = std::min(kBlock, end - first);
      const std::uint32_t* ids = order.data() + first;
      // Reads and writes at random: each fetched 16 points ahead, so that several are in flight.
      constexpr std::size_t kAhead = 16;
      for (std::size_t k = 0; k < n; ++k)
      {
        if (k + kAhead < n)
          prefetchLine(xyz + 3 * std::size_t(ids[k + kAhead]));
        for (int a = 0; a < 3; ++a)
          blockPoints[3 * k + a] = xyz[3 * std::size_t(ids[k]) + a];
      }
      locateSequence(blockPoints.data(), n, blockCells.data(), pcoords ? blockPcoords.data() : nullptr, perThread[t], start);
      for (std::size_t k = 0; k < n; ++k)
      {
        if (k + kAhead < n)
          prefetchLine(cells + ids[k + kAhead]);
        cells[ids[k]] = blockCells[k];
      }
      if (pcoords)
        for (std::size_t k = 0; k < n; ++k)
        {
          if (k + kAhead < n)
            prefetchLine(pcoords + 3 * std::size_t(ids[k + kAhead]));
          for (int a = 0; a < 3; ++a)
            pcoords[3 * std::size_t(ids[k]) + a] = blockPcoords[3 * k + a];
        }
    }
  });
  statistics_ = HostLocatorStatistics{};
  statistics_.sorted = !order.empty();
  for (const HostLocatorStatistics& s : perThread)
    statistics_.add(s);
}

} // namespace rqv

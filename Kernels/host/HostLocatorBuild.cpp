// HostLocator's construction: the cells renumbered along a Morton curve, their flags, face neighbours,
// walk records (tet steps or float face planes) and seed bins. The walk itself is in HostLocator.cpp.
#include "Kernels/host/HostLocator.h"

#include "Kernels/CellTopology.h"
#include "Kernels/Morton.h"
#include "Kernels/ParallelRanges.h"
#include "Kernels/host/HostLocatorMath.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <thread>

namespace rqv
{

using namespace host;

namespace
{

// A face's plane: a quad's through its vertex mean, normal to its diagonals; a triangle's through its
// centroid. |n| is twice the face's area either way.
void facePlane(const FaceTable& table, int f, const double pts[8][3], glm::dvec3& n, glm::dvec3& centre)
{
  glm::dvec3 v[4];
  const int size = table.faceSize[f];
  for (int i = 0; i < size; ++i)
    v[i] = point(pts[table.vertex[f][i]]);
  if (size == 4)
  {
    n = glm::cross(v[2] - v[0], v[3] - v[1]);
    centre = 0.25 * (v[0] + v[1] + v[2] + v[3]);
  }
  else
  {
    n = glm::cross(v[1] - v[0], v[2] - v[0]);
    centre = (v[0] + v[1] + v[2]) / 3.0;
  }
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
  double twist = 0, longest = 0;
  const int* axes = frameAxes(type);
  glm::dvec3 frame[3];
  for (int k = 0; k < 3; ++k)
    frame[k] = point(&mesh.points[3 * ids[axes[k]]]) - point(&mesh.points[3 * ids[0]]);
  for (int a = 0; a < 3; ++a)
  {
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
    longest = std::max(longest, glm::dot(frame[k], frame[k]));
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

Mesh HostLocator::reordered(const Mesh& mesh, double origin[3], std::vector<std::uint32_t>& originalCell,
  std::vector<std::uint32_t>& originalPoint)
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
  if (pointCount > std::numeric_limits<std::uint32_t>::max())
    throw InvalidMesh("HostLocator: too many points");
  std::vector<std::int64_t> localPoint(pointCount, -1);
  originalPoint.resize(pointCount);
  std::int64_t nextPoint = 0, offset = 0;
  auto takePoint = [&](std::int64_t id) {
    if (localPoint[id] < 0)
    {
      localPoint[id] = nextPoint;
      originalPoint[std::size_t(nextPoint)] = static_cast<std::uint32_t>(id);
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
  : mesh_(reordered(mesh, origin_, originalCell_, originalPoint_))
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
  // where one global sort of all faces would not be. (reordered has refused more points than 32 bits hold.)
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
  // The step a mesh walks by: all or mostly tets and affine hexes and wedges, their step records, with the
  // other cells' face planes in the same 128 bytes; mostly other cells, the float face planes alone. Either
  // beats the exact test in every cell, which a step then takes only where the planes cannot tell.
  std::size_t tets = 0, affine = 0;
  for (std::size_t c = 0; c < cellCount; ++c)
  {
    tets += mesh_.cellType(c) == CellType::Tetra ? 1 : 0;
    affine += (flags_[c] & kAffine) ? 1 : 0;
  }
  allTets_ = tets == cellCount;
  if (2 * (tets + affine) > cellCount)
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
      const CellType type = mesh_.cellType(c);
      if (type != CellType::Tetra && !(flags_[c] & kAffine))
      {
        // The cell's face planes and neighbours in face order; the exact test where the planes cannot tell.
        planesOf(c, tetSteps_[c].other);
        continue;
      }
      TetStep& step = tetSteps_[c].tet;
      flags_[c] |= kTetStep;
      const std::int64_t* ids = mesh_.cellPoints(c);
      const glm::dvec3 origin = point(&mesh_.points[3 * ids[0]]);
      for (int a = 0; a < 3; ++a)
        step.origin[a] = origin[a];
      glm::dvec3 e[3];
      const int* axes = frameAxes(type);
      for (int k = 0; k < 3; ++k)
        e[k] = point(&mesh_.points[3 * ids[axes[k]]]) - origin;
      // The inverse of the edge matrix: its rows are the other two edges' cross products over the volume.
      const double det = det3(e[0], e[1], e[2]);
      for (int row = 0; row < 3; ++row)
      {
        const glm::dvec3 inverseRow = glm::cross(e[(row + 1) % 3], e[(row + 2) % 3]) / det;
        for (int a = 0; a < 3; ++a)
          step.inverse[3 * row + a] = inverseRow[a];
      }
      if (flags_[c] & kDegenerate) // no direction: the walk hands the point to the grid
        std::fill(step.inverse, step.inverse + 9, std::numeric_limits<double>::quiet_NaN());
      const int constraints = constraintCount(type);
      for (int k = 0; k < 6; ++k)
        step.neighbour[k] = k < constraints ? neighbours_[kFaceSlots * c + constraintFace(type, k)] : kNone;
      step.type = static_cast<std::uint32_t>(type);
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
    glm::dvec3 n, faceCentre;
    facePlane(table, f, pts, n, faceCentre);
    const double length = std::sqrt(glm::dot(n, n));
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

std::size_t HostLocator::steppedCellCount() const
{
  return tetSteps_.empty() ? 0 : static_cast<std::size_t>(std::count_if(flags_.begin(), flags_.end(),
    [](std::uint8_t f) { return (f & kTetStep) != 0; }));
}

std::size_t HostLocator::steppedTetCount() const
{
  std::size_t count = 0;
  for (std::size_t c = 0; c < tetSteps_.size(); ++c)
    count += (flags_[c] & kTetStep) && mesh_.cellType(c) == CellType::Tetra &&
        tetSteps_[c].tet.inverse[0] == tetSteps_[c].tet.inverse[0] ? 1 : 0;
  return count;
}

void HostLocator::buildSeeds()
{
  // Four bins a cell over the mesh's box; each bin keeps the cell that holds its centre (kNone: none). With
  // the walks interleaved, each step saved pays for the bins' 8 bytes a cell; finer bins gained on tets
  // but not on wedges, for twice the memory and more preparation.
  constexpr double kBinsPerCell = 4;
  const Bounds b = meshBounds(mesh_);
  double extent[3];
  seedEdge_ = binGrid(b, kBinsPerCell * double(std::max<std::size_t>(1, mesh_.cellCount())), seedResolution_, extent);
  std::size_t bins = 1;
  for (int a = 0; a < 3; ++a)
  {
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

const std::uint32_t* HostLocator::originalCorners()
{
  const std::size_t cellCount = mesh_.cellCount();
  if (originalCorners_.empty() && cellCount > 0)
  {
    originalCorners_.resize(kCornerSlots * cellCount);
    parallelRanges(cellCount, threads_, [&](unsigned, std::size_t begin, std::size_t end) {
      for (std::size_t c = begin; c < end; ++c)
      {
        const std::int64_t* ids = mesh_.cellPoints(c);
        const std::int64_t size = mesh_.cellSize(c);
        for (std::size_t k = 0; k < kCornerSlots; ++k)
          originalCorners_[kCornerSlots * c + k] = std::int64_t(k) < size ? originalPoint_[std::size_t(ids[k])] : 0;
      }
    });
  }
  return originalCorners_.data();
}

std::size_t HostLocator::memoryBytes() const
{
  return (mesh_.points.size() + mesh_.cellOffsets.size() + mesh_.connectivity.size()) * 8 +
    (neighbours_.size() + seeds_.size() + originalCell_.size() + originalPoint_.size() + localCell_.size() +
      originalCorners_.size()) * sizeof(std::uint32_t) + flags_.size() + tetSteps_.size() * sizeof(CellStep) + facePlanes_.size() * sizeof(FacePlanes) + grid_.memoryBytes();
}

} // namespace rqv

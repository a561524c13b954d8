#include "Kernels/FaceSharing.h"

#include "Kernels/CellTopology.h"
#include "Kernels/ParallelRanges.h"

#include <glm/glm.hpp>
#include <glm/gtc/type_ptr.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <unordered_map>

namespace rqv
{
namespace
{

using Vec = glm::dvec3;
using glm::cross;
using glm::dot;
using glm::length;
Vec load(const float* p)
{
  return Vec(glm::make_vec3(p));
}

// Six times the signed volume, summed over the outward face fans around the centroid: positive for
// cells in VTK's orientation.
double orientedVolume(const SceneData& data, std::size_t cell)
{
  const std::uint32_t first = data.cellFirst(cell), n = data.cellSize(cell);
  Vec centre{ 0, 0, 0 };
  for (std::uint32_t k = 0; k < n; ++k)
  {
    const Vec v = load(data.vertex(data.cellIndices[first + k]));
    centre = { centre.x + v.x / n, centre.y + v.y / n, centre.z + v.z / n };
  }
  const FaceTable& table = faceTable(static_cast<CellType>(n));
  double volume = 0;
  for (int f = 0; f < table.faceCount; ++f)
  {
    const Vec a = load(data.vertex(data.cellIndices[first + table.vertex[f][0]])) - centre;
    for (int k = 1; k + 1 < table.faceSize[f]; ++k)
    {
      const Vec b = load(data.vertex(data.cellIndices[first + table.vertex[f][k]])) - centre;
      const Vec c = load(data.vertex(data.cellIndices[first + table.vertex[f][k + 1]])) - centre;
      volume += dot(a, cross(b, c));
    }
  }
  return volume;
}

// As the CPU reference's degenerate volume: below this times the smallest product of a corner's three edge
// lengths (the measure that follows the cell's shape: a thin slab of a graded mesh is not flat) a cell
// holds nothing.
constexpr double kDegenerateVolume = 1e-12;

double cornerEdgeProduct(const SceneData& data, std::size_t cell)
{
  const std::uint32_t first = data.cellFirst(cell), n = data.cellSize(cell);
  double pts[8][3] = {};
  for (std::uint32_t v = 0; v < n; ++v)
    for (int a = 0; a < 3; ++a)
      pts[v][a] = data.vertex(data.cellIndices[first + v])[a];
  return rqv::cornerEdgeProduct(static_cast<CellType>(n), pts);
}

struct FaceRecord
{
  std::array<std::uint32_t, 4> key; // sorted ids, triangles padded with 0xffffffff
  std::uint32_t cell;
  std::uint8_t local;
};

} // namespace

double longestEdgeCubed(const SceneData& data, std::size_t cell)
{
  const std::uint32_t first = data.cellFirst(cell), n = data.cellSize(cell);
  double longest = 0;
  for (std::uint32_t a = 0; a < n; ++a)
    for (std::uint32_t b = a + 1; b < n; ++b)
    {
      const Vec d = load(data.vertex(data.cellIndices[first + a])) - load(data.vertex(data.cellIndices[first + b]));
      longest = std::max(longest, dot(d, d));
    }
  return longest * std::sqrt(longest);
}

namespace
{

// A cell's orientation as inwardFaces needs it: 1 positive, -1 inverted, 0 of no volume. A cell of no volume
// (a hexahedron flattened by repeated points, as pinch-outs in reservoir grids make them) holds no point: it
// has no faces to trace, and its top and bottom would claim one face three times. `thinness` gets volume
// over the longest edge cubed (6 times it, as orientedVolume).
int cellOrientation(const SceneData& data, std::size_t cell, double* thinness = nullptr)
{
  const double volume = orientedVolume(data, cell), cube = longestEdgeCubed(data, cell);
  if (thinness)
    *thinness = std::abs(volume) / cube;
  if (!(std::abs(volume) > kDegenerateVolume * cornerEdgeProduct(data, cell))) // (six times the volume, as the reference)
    return 0;
  return volume >= 0 ? 1 : -1;
}

// inwardFaces for a cell whose orientation is known (cellOrientation).
int orientedInwardFaces(const SceneData& data, std::size_t cell, int orientation, CellFace faces[6])
{
  if (orientation == 0)
    return 0;
  const std::uint32_t first = data.cellFirst(cell), n = data.cellSize(cell);
  const FaceTable& table = faceTable(static_cast<CellType>(n));
  // The table's faces are outward for a positive cell: reverse them to face inward; keep them for an
  // inverted one.
  const bool reverse = orientation > 0;
  for (int f = 0; f < table.faceCount; ++f)
  {
    const int size = table.faceSize[f];
    faces[f].size = static_cast<std::uint8_t>(size);
    for (int k = 0; k < size; ++k)
    {
      const int corner = reverse ? table.vertex[f][size - 1 - k] : table.vertex[f][k];
      faces[f].ids[k] = data.cellIndices[first + corner];
    }
    if (size == 3)
      faces[f].ids[3] = faces[f].ids[2];
  }
  return table.faceCount;
}

} // namespace

int inwardFaces(const SceneData& data, std::size_t cell, CellFace faces[6])
{
  return orientedInwardFaces(data, cell, cellOrientation(data, cell), faces);
}

double quadWarp(const float* a, const float* b, const float* c, const float* d)
{
  const Vec p = load(a), q = load(b), r = load(c), s = load(d);
  const Vec d1 = r - p, d2 = s - q;
  const Vec n = cross(d1, d2);
  const double mean = 0.5 * (length(d1) + length(d2));
  if (!(mean > 0))
    return 0;
  const double nn = length(n);
  if (nn <= 1e-300)
    return 0; // parallel diagonals: a degenerate quad, not a warped one
  return std::abs(dot(q - p, n)) / nn / mean;
}

std::vector<std::uint32_t> weldedPointIds(const SceneData& data)
{
  struct KeyHash
  {
    std::size_t operator()(const std::array<std::uint32_t, 3>& k) const
    {
      std::uint64_t h = 1469598103934665603ull;
      for (std::uint32_t v : k)
        h = (h ^ v) * 1099511628211ull;
      return std::size_t(h);
    }
  };
  std::unordered_map<std::array<std::uint32_t, 3>, std::uint32_t, KeyHash> first;
  first.reserve(data.pointCount());
  std::vector<std::uint32_t> welded(data.pointCount());
  for (std::size_t i = 0; i < data.pointCount(); ++i)
  {
    std::array<std::uint32_t, 3> key;
    for (int a = 0; a < 3; ++a)
    {
      const float v = data.vertex(std::uint32_t(i))[a] + 0.0f; // -0 and +0 are one position
      std::memcpy(&key[a], &v, sizeof(v));
    }
    welded[i] = first.emplace(key, std::uint32_t(i)).first->second;
  }
  return welded;
}

CellFace withoutRepeatedPoints(const CellFace& face, const std::vector<std::uint32_t>& welded)
{
  CellFace out{};
  out.size = 0;
  for (int k = 0; k < face.size; ++k)
  {
    const std::uint32_t id = face.ids[k];
    if (out.size > 0 && welded[out.ids[out.size - 1]] == welded[id])
      continue;
    out.ids[out.size++] = id;
  }
  if (out.size > 1 && welded[out.ids[out.size - 1]] == welded[out.ids[0]])
    --out.size;
  // Whatever repeats after that (a quad a b a c) has no area either.
  for (int a = 0; a < out.size; ++a)
    for (int b = a + 1; b < out.size; ++b)
      if (welded[out.ids[a]] == welded[out.ids[b]])
        out.size = 0;
  if (out.size < 3)
    out.size = 0;
  if (out.size == 3)
    out.ids[3] = out.ids[2];
  return out;
}

FaceSet shareFaces(const SceneData& data, double planarTolerance)
{
  const std::size_t cells = data.cellCount();
  const std::vector<std::uint32_t> welded = weldedPointIds(data);
  // The cells in contiguous ranges, one a thread: each range's results go after the ranges before it, so
  // the faces come out as one thread would make them.
  const unsigned threads = threadsFor(cells);
  // Each cell's orientation once (orientedVolume is most of inwardFaces), and the thinnest cell.
  std::vector<std::int8_t> orientation(cells);
  std::vector<double> rangeThinnest(threads, std::numeric_limits<double>::infinity());
  std::vector<std::vector<FaceRecord>> rangeRecords(threads);
  parallelRanges(cells, threads, [&](unsigned t, std::size_t begin, std::size_t end) {
    std::vector<FaceRecord>& records = rangeRecords[t];
    records.reserve((end - begin) * 4);
    CellFace inward[6];
    for (std::size_t c = begin; c < end; ++c)
    {
      double thinness = 0;
      orientation[c] = static_cast<std::int8_t>(cellOrientation(data, c, &thinness));
      if (orientation[c] != 0)
        rangeThinnest[t] = std::min(rangeThinnest[t], thinness);
      const int count = orientedInwardFaces(data, c, orientation[c], inward);
      for (int f = 0; f < count; ++f)
      {
        const CellFace face = withoutRepeatedPoints(inward[f], welded);
        if (face.size == 0)
          continue; // collapsed to an edge or a point: nothing to cross
        FaceRecord r{ { welded[face.ids[0]], welded[face.ids[1]], welded[face.ids[2]],
                        face.size == 4 ? welded[face.ids[3]] : 0xffffffffu },
          static_cast<std::uint32_t>(c), static_cast<std::uint8_t>(f) };
        std::sort(r.key.begin(), r.key.end());
        records.push_back(r);
      }
    }
  });

  // Bucket sort by the smallest id, then sort each (small) bucket by the whole key.
  std::vector<std::size_t> start(data.pointCount() + 1, 0);
  std::size_t recordCount = 0;
  for (const std::vector<FaceRecord>& records : rangeRecords)
  {
    recordCount += records.size();
    for (const FaceRecord& r : records)
      ++start[r.key[0] + 1];
  }
  for (std::size_t i = 1; i < start.size(); ++i)
    start[i] += start[i - 1];
  std::vector<FaceRecord> sorted(recordCount);
  {
    std::vector<std::size_t> next(start.begin(), start.end() - 1);
    for (std::vector<FaceRecord>& records : rangeRecords)
    {
      for (const FaceRecord& r : records)
        sorted[next[r.key[0]]++] = r;
      records.clear();
      records.shrink_to_fit();
    }
  }
  auto byKey = [](const FaceRecord& a, const FaceRecord& b) {
    return a.key != b.key ? a.key < b.key : a.cell < b.cell;
  };
  parallelRanges(data.pointCount(), threads, [&](unsigned, std::size_t begin, std::size_t end) {
    for (std::size_t p = begin; p < end; ++p)
      if (start[p + 1] - start[p] > 1)
        std::sort(sorted.begin() + std::ptrdiff_t(start[p]), sorted.begin() + std::ptrdiff_t(start[p + 1]), byKey);
  });
  // The faces from the sorted records, in ranges that each start at a face's first record. A face of more
  // than two records is an error: the first such face, in order, is the one reported.
  struct RangeFaces
  {
    std::vector<SharedFace> faces;
    std::size_t boundary = 0, interior = 0, nonPlanarQuads = 0;
    double worstWarp = 0;
    std::size_t overShared = std::size_t(-1); // the first record of the first face of 3 or more
  };
  std::vector<RangeFaces> rangeFaces(threads);
  // The record after the last of the face whose records start at i.
  auto faceEnd = [&](std::size_t i) {
    std::size_t j = i + 1;
    while (j < sorted.size() && sorted[j].key == sorted[i].key)
      ++j;
    return j;
  };
  // The first record of a face at or after i.
  auto faceStart = [&](std::size_t i) {
    while (i > 0 && i < sorted.size() && sorted[i].key == sorted[i - 1].key)
      ++i;
    return std::min(i, sorted.size());
  };
  parallelRanges(sorted.size(), threads, [&](unsigned t, std::size_t rangeBegin, std::size_t rangeEnd) {
    RangeFaces& out = rangeFaces[t];
    const std::size_t end = faceStart(rangeEnd);
    out.faces.reserve((rangeEnd - rangeBegin) / 2 + 1);
    CellFace inward[6];
    for (std::size_t i = faceStart(rangeBegin); i < end;)
    {
      const std::size_t j = faceEnd(i);
      if (j - i > 2)
      {
        out.overShared = i;
        return;
      }
      const FaceRecord& r = sorted[i];
      orientedInwardFaces(data, r.cell, orientation[r.cell], inward); // recomputed rather than stored: 120 bytes a cell saved
      const CellFace face = withoutRepeatedPoints(inward[r.local], welded);
      SharedFace shared{};
      std::copy(face.ids, face.ids + 4, shared.ids);
      shared.size = face.size;
      shared.front = static_cast<std::int32_t>(r.cell);
      shared.frontFace = r.local;
      shared.back = j - i == 2 ? static_cast<std::int32_t>(sorted[i + 1].cell) : -1;
      shared.backFace = j - i == 2 ? sorted[i + 1].local : 0;
      if (face.size == 4)
      {
        const double warp =
          quadWarp(data.vertex(face.ids[0]), data.vertex(face.ids[1]), data.vertex(face.ids[2]), data.vertex(face.ids[3]));
        shared.nonPlanar = warp > planarTolerance;
        out.nonPlanarQuads += shared.nonPlanar;
        out.worstWarp = std::max(out.worstWarp, warp);
      }
      (shared.back < 0 ? out.boundary : out.interior) += 1;
      out.faces.push_back(shared);
      i = j;
    }
  });
  for (const RangeFaces& range : rangeFaces)
  {
    if (range.overShared == std::size_t(-1))
      continue;
    const std::size_t i = range.overShared, j = faceEnd(i);
    std::ostringstream s;
    s << "mesh: the face with points";
    for (std::uint32_t id : sorted[i].key)
      if (id != 0xffffffffu)
        s << " " << id;
    s << " is shared by " << (j - i) << " cells (";
    for (std::size_t k = i; k < j; ++k)
      s << (k > i ? ", " : "") << data.sortedToOriginal[sorted[k].cell];
    s << "); a face may bound at most two cells";
    throw OverSharedFace(s.str());
  }
  FaceSet set;
  std::size_t faceCount = 0;
  for (const RangeFaces& range : rangeFaces)
    faceCount += range.faces.size();
  set.faces.reserve(faceCount);
  for (RangeFaces& range : rangeFaces)
  {
    set.faces.insert(set.faces.end(), range.faces.begin(), range.faces.end());
    set.boundary += range.boundary;
    set.interior += range.interior;
    set.nonPlanarQuads += range.nonPlanarQuads;
    set.worstWarp = std::max(set.worstWarp, range.worstWarp);
    range.faces = {};
  }
  set.thinnestCell = *std::min_element(rangeThinnest.begin(), rangeThinnest.end());
  if (!std::isfinite(set.thinnestCell))
    set.thinnestCell = 0;
  stitchInterfaces(data, set);
  return set;
}

namespace
{

struct FaceShape
{
  Vec v[4];
  int size;
  Vec centre, normal; // unit normal, counter-clockwise winding
  double area, size2; // size2: the squared longest edge or diagonal
  bool planar;
};

FaceShape faceShape(const SceneData& data, const SharedFace& f)
{
  FaceShape s{};
  s.size = f.size;
  for (int k = 0; k < f.size; ++k)
  {
    s.v[k] = load(data.vertex(f.ids[k]));
    s.centre = { s.centre.x + s.v[k].x / f.size, s.centre.y + s.v[k].y / f.size, s.centre.z + s.v[k].z / f.size };
  }
  const Vec n = f.size == 3 ? cross(s.v[1] - s.v[0], s.v[2] - s.v[0]) : cross(s.v[2] - s.v[0], s.v[3] - s.v[1]);
  const double length = std::sqrt(dot(n, n));
  s.area = 0.5 * length;
  s.normal = length > 0 ? Vec{ n.x / length, n.y / length, n.z / length } : Vec{ 0, 0, 0 };
  for (int a = 0; a < f.size; ++a)
    for (int b = a + 1; b < f.size; ++b)
      s.size2 = std::max(s.size2, dot(s.v[a] - s.v[b], s.v[a] - s.v[b]));
  s.planar = f.size == 3 || !f.nonPlanar;
  return s;
}

// Whether p lies on the planar convex face (within `slack` of its plane and of its edges).
bool onFace(const FaceShape& f, const Vec& p, double slack)
{
  if (std::abs(dot(p - f.centre, f.normal)) > slack)
    return false;
  for (int k = 0; k < f.size; ++k)
  {
    const Vec edge = f.v[(k + 1) % f.size] - f.v[k];
    const double length = std::sqrt(dot(edge, edge));
    if (length > 0 && dot(cross(edge, p - f.v[k]), f.normal) < -slack * length)
      return false;
  }
  return true;
}

} // namespace

void stitchInterfaces(const SceneData& data, FaceSet& set)
{
  std::vector<std::size_t> boundary;
  for (std::size_t f = 0; f < set.faces.size(); ++f)
    if (set.faces[f].back < 0)
      boundary.push_back(f);
  if (boundary.size() < 2)
    return;
  std::vector<FaceShape> shapes(boundary.size());
  Vec lo{ 1e300, 1e300, 1e300 }, hi{ -1e300, -1e300, -1e300 };
  for (std::size_t b = 0; b < boundary.size(); ++b)
  {
    shapes[b] = faceShape(data, set.faces[boundary[b]]);
    for (int k = 0; k < shapes[b].size; ++k)
    {
      const Vec& v = shapes[b].v[k];
      lo = { std::min(lo.x, v.x), std::min(lo.y, v.y), std::min(lo.z, v.z) };
      hi = { std::max(hi.x, v.x), std::max(hi.y, v.y), std::max(hi.z, v.z) };
    }
  }
  // A grid of the faces' boxes, about one face a bin: each face's centre is looked up in it.
  const double extent = std::max({ hi.x - lo.x, hi.y - lo.y, hi.z - lo.z, 1e-300 });
  const int resolution = int(std::clamp(std::cbrt(double(boundary.size())), 1.0, 128.0));
  const double bin = extent / resolution * (1 + 1e-9);
  auto binOf = [&](double x, double origin) { return std::clamp(int(std::floor((x - origin) / bin)), 0, resolution - 1); };
  std::vector<std::vector<std::uint32_t>> bins(std::size_t(resolution) * resolution * resolution);
  for (std::size_t b = 0; b < boundary.size(); ++b)
  {
    const FaceShape& s = shapes[b];
    const double slack = kInterfaceTolerance * std::sqrt(s.size2);
    Vec flo{ 1e300, 1e300, 1e300 }, fhi{ -1e300, -1e300, -1e300 };
    for (int k = 0; k < s.size; ++k)
    {
      flo = { std::min(flo.x, s.v[k].x - slack), std::min(flo.y, s.v[k].y - slack), std::min(flo.z, s.v[k].z - slack) };
      fhi = { std::max(fhi.x, s.v[k].x + slack), std::max(fhi.y, s.v[k].y + slack), std::max(fhi.z, s.v[k].z + slack) };
    }
    for (int k = binOf(flo.z, lo.z); k <= binOf(fhi.z, lo.z); ++k)
      for (int j = binOf(flo.y, lo.y); j <= binOf(fhi.y, lo.y); ++j)
        for (int i = binOf(flo.x, lo.x); i <= binOf(fhi.x, lo.x); ++i)
          bins[std::size_t(i) + std::size_t(resolution) * (j + std::size_t(resolution) * k)].push_back(std::uint32_t(b));
  }
  // host[g]: the boundary face whose cell is behind face g; duplicates pair the later with the earlier.
  constexpr std::size_t none = std::size_t(-1);
  std::vector<std::size_t> host(boundary.size(), none);
  std::vector<double> covered(boundary.size(), 0.0);
  for (std::size_t g = 0; g < boundary.size(); ++g)
  {
    const FaceShape& sg = shapes[g];
    if (!(sg.area > 0))
      continue;
    const auto& candidates = bins[std::size_t(binOf(sg.centre.x, lo.x)) +
      std::size_t(resolution) * (binOf(sg.centre.y, lo.y) + std::size_t(resolution) * binOf(sg.centre.z, lo.z))];
    for (std::uint32_t f : candidates)
    {
      const FaceShape& sf = shapes[f];
      if (f == g || dot(sf.normal, sg.normal) > -0.999 || !(sg.area <= sf.area * (1 + 1e-6)))
        continue;
      const bool duplicate = sg.area >= sf.area * (1 - 1e-6);
      if (duplicate && f > g)
        continue; // the pair is taken from its later face
      const double slack = kInterfaceTolerance * std::sqrt(sf.size2);
      bool inside = sf.planar && onFace(sf, sg.centre, slack);
      for (int k = 0; inside && k < sg.size; ++k)
        inside = onFace(sf, sg.v[k], slack);
      if (!inside)
      {
        // Lies on the face without fitting in it (or on a non-planar one): the face methods cannot share it.
        if (onFace(sf, sg.centre, slack) || (!sf.planar && std::abs(dot(sg.centre - sf.centre, sf.normal)) <= slack))
          ++set.unresolved;
        continue;
      }
      host[g] = f;
      covered[f] += sg.area;
      break;
    }
  }
  std::vector<bool> drop(set.faces.size(), false);
  for (std::size_t g = 0; g < boundary.size(); ++g)
  {
    const std::size_t f = host[g];
    if (f == none)
      continue;
    if (covered[f] < shapes[f].area * (1 - 1e-5))
    {
      ++set.unresolved; // part of the face has nothing behind it: not a tiling
      continue;
    }
    SharedFace& small = set.faces[boundary[g]];
    const SharedFace& large = set.faces[boundary[f]];
    small.back = large.front;
    small.backFace = large.frontFace;
    drop[boundary[f]] = true;
    ++set.stitched;
  }
  std::size_t kept = 0;
  for (std::size_t f = 0; f < set.faces.size(); ++f)
    if (!drop[f])
      set.faces[kept++] = set.faces[f];
  set.faces.resize(kept);
  set.boundary = set.interior = 0;
  for (const SharedFace& f : set.faces)
    (f.back < 0 ? set.boundary : set.interior) += 1;
}

CellNeighbours cellNeighbours(const SceneData& data, const FaceSet& faces)
{
  CellNeighbours n;
  n.stride = data.hasType[3] ? 6 : (data.hasType[1] || data.hasType[2]) ? 5 : 4;
  n.cells.assign(data.cellCount() * n.stride, -1);
  for (const SharedFace& f : faces.faces)
    if (f.back >= 0)
    {
      n.cells[std::size_t(f.front) * n.stride + f.frontFace] = f.back;
      n.cells[std::size_t(f.back) * n.stride + f.backFace] = f.front;
    }
  return n;
}

} // namespace rqv

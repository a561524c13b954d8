#include "Kernels/FaceSharing.h"

#include "Kernels/CellTopology.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <sstream>
#include <unordered_map>

namespace rqv
{
namespace
{

struct Vec
{
  double x, y, z;
};
Vec load(const float* p)
{
  return { p[0], p[1], p[2] };
}
Vec operator-(Vec a, Vec b)
{
  return { a.x - b.x, a.y - b.y, a.z - b.z };
}
Vec cross(Vec a, Vec b)
{
  return { a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x };
}
double dot(Vec a, Vec b)
{
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
double length(Vec a)
{
  return std::sqrt(dot(a, a));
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

struct FaceRecord
{
  std::array<std::uint32_t, 4> key; // sorted ids, triangles padded with 0xffffffff
  std::uint32_t cell;
  std::uint8_t local;
};

} // namespace

int inwardFaces(const SceneData& data, std::size_t cell, CellFace faces[6])
{
  const std::uint32_t first = data.cellFirst(cell), n = data.cellSize(cell);
  const FaceTable& table = faceTable(static_cast<CellType>(n));
  // The table's faces are outward for a positive cell: reverse them to face inward; keep them for an
  // inverted one.
  const bool reverse = orientedVolume(data, cell) >= 0;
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

FaceSet shareFaces(const SceneData& data, double planarTolerance)
{
  const std::size_t cells = data.cellCount();
  const std::vector<std::uint32_t> welded = weldedPointIds(data);
  std::vector<FaceRecord> records;
  records.reserve(cells * 4);
  CellFace inward[6];
  for (std::size_t c = 0; c < cells; ++c)
  {
    const int count = inwardFaces(data, c, inward);
    for (int f = 0; f < count; ++f)
    {
      const CellFace& face = inward[f];
      FaceRecord r{ { welded[face.ids[0]], welded[face.ids[1]], welded[face.ids[2]],
                      face.size == 4 ? welded[face.ids[3]] : 0xffffffffu },
        static_cast<std::uint32_t>(c), static_cast<std::uint8_t>(f) };
      std::sort(r.key.begin(), r.key.end());
      records.push_back(r);
    }
  }

  // Bucket sort by the smallest id, then sort each (small) bucket by the whole key.
  std::vector<std::size_t> start(data.pointCount() + 1, 0);
  for (const FaceRecord& r : records)
    ++start[r.key[0] + 1];
  for (std::size_t i = 1; i < start.size(); ++i)
    start[i] += start[i - 1];
  std::vector<FaceRecord> sorted(records.size());
  {
    std::vector<std::size_t> next(start.begin(), start.end() - 1);
    for (const FaceRecord& r : records)
      sorted[next[r.key[0]]++] = r;
  }
  records.clear();
  records.shrink_to_fit();
  auto byKey = [](const FaceRecord& a, const FaceRecord& b) {
    return a.key != b.key ? a.key < b.key : a.cell < b.cell;
  };
  for (std::size_t p = 0; p + 1 < start.size(); ++p)
    if (start[p + 1] - start[p] > 1)
      std::sort(sorted.begin() + std::ptrdiff_t(start[p]), sorted.begin() + std::ptrdiff_t(start[p + 1]), byKey);

  FaceSet set;
  set.faces.reserve(sorted.size() / 2 + 1);
  for (std::size_t i = 0; i < sorted.size();)
  {
    std::size_t j = i + 1;
    while (j < sorted.size() && sorted[j].key == sorted[i].key)
      ++j;
    if (j - i > 2)
    {
      std::ostringstream s;
      s << "mesh: the face with points";
      for (std::uint32_t id : sorted[i].key)
        if (id != 0xffffffffu)
          s << " " << id;
      s << " is shared by " << (j - i) << " cells (";
      for (std::size_t k = i; k < j; ++k)
        s << (k > i ? ", " : "") << data.sortedToOriginal[sorted[k].cell];
      s << "); a face may bound at most two cells";
      throw InvalidMesh(s.str());
    }
    const FaceRecord& r = sorted[i];
    inwardFaces(data, r.cell, inward); // recomputed rather than stored: 120 bytes a cell saved
    const CellFace& face = inward[r.local];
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
      set.nonPlanarQuads += shared.nonPlanar;
      set.worstWarp = std::max(set.worstWarp, warp);
    }
    (shared.back < 0 ? set.boundary : set.interior) += 1;
    set.faces.push_back(shared);
    i = j;
  }
  return set;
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

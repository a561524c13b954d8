#include "Mesh.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace rqv
{

bool isSupportedVertexCount(std::int64_t count)
{
  return count == 4 || count == 5 || count == 6 || count == 8;
}

const char* cellTypeName(CellType type)
{
  switch (type)
  {
    case CellType::Tetra: return "tetra";
    case CellType::Pyramid: return "pyramid";
    case CellType::Wedge: return "wedge";
    case CellType::Hexahedron: return "hexahedron";
  }
  return "unknown";
}

std::size_t Mesh::addCell(std::initializer_list<std::int64_t> ids)
{
  return addCell(ids.begin(), ids.size());
}

std::size_t Mesh::addCell(const std::int64_t* ids, std::size_t count)
{
  if (cellOffsets.empty())
    cellOffsets.push_back(0);
  connectivity.insert(connectivity.end(), ids, ids + count);
  cellOffsets.push_back(static_cast<std::int64_t>(connectivity.size()));
  return cellOffsets.size() - 2;
}

std::size_t Mesh::addPoint(double x, double y, double z)
{
  points.insert(points.end(), { x, y, z });
  return pointCount() - 1;
}

void Mesh::validate() const
{
  if (points.size() % 3 != 0)
    throw InvalidMesh("mesh: the point array's length is not a multiple of 3");
  if (cellCount() == 0)
    throw InvalidMesh("mesh: the mesh is empty (no cells)");
  if (pointCount() == 0)
    throw InvalidMesh("mesh: the mesh has cells but no points");
  if (pointCount() > std::numeric_limits<std::uint32_t>::max() ||
    cellCount() > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max()))
    throw InvalidMesh("mesh: more than 2^31 cells or 2^32 points is beyond the kernels' 32-bit ids");
  for (std::size_t i = 0; i < points.size(); ++i)
    if (!std::isfinite(points[i]))
    {
      std::ostringstream s;
      s << "mesh: point " << i / 3 << " has a non-finite coordinate (" << points[i] << ")";
      throw InvalidMesh(s.str());
    }
  if (cellOffsets.front() != 0 || static_cast<std::size_t>(cellOffsets.back()) != connectivity.size())
    throw InvalidMesh("mesh: cell offsets do not span the connectivity array");
  const auto nPoints = static_cast<std::int64_t>(pointCount());
  for (std::size_t c = 0; c < cellCount(); ++c)
  {
    const std::int64_t n = cellSize(c);
    if (!isSupportedVertexCount(n))
    {
      std::ostringstream s;
      s << "mesh: cell " << c << " has " << n
        << " points; supported are 4 (tetra), 5 (pyramid), 6 (wedge) and 8 (hexahedron)";
      throw InvalidMesh(s.str());
    }
    const std::int64_t* ids = cellPoints(c);
    for (std::int64_t k = 0; k < n; ++k)
      if (ids[k] < 0 || ids[k] >= nPoints)
      {
        std::ostringstream s;
        s << "mesh: cell " << c << " refers to point " << ids[k] << ", outside 0.." << nPoints - 1;
        throw InvalidMesh(s.str());
      }
  }
  const std::size_t expected = association == ScalarAssociation::Points ? pointCount()
    : association == ScalarAssociation::Cells                          ? cellCount()
                                                                       : 0;
  if (association != ScalarAssociation::None && scalars.size() != expected)
  {
    std::ostringstream s;
    s << "mesh: " << scalars.size() << " scalars for " << expected
      << (association == ScalarAssociation::Points ? " points" : " cells");
    throw InvalidMesh(s.str());
  }
}

double binGrid(const Bounds& box, double bins, int resolution[3], double extent[3])
{
  double largest = 0;
  for (int a = 0; a < 3; ++a)
    largest = std::max(largest, box.extent(a));
  if (!(largest > 0))
    largest = 1; // every point coincides: one bin, of any size
  for (int a = 0; a < 3; ++a)
    extent[a] = std::max(box.extent(a), 1e-6 * largest);
  const double edge = std::cbrt(extent[0] * extent[1] * extent[2] / bins);
  for (int a = 0; a < 3; ++a)
    resolution[a] = static_cast<int>(std::clamp(std::ceil(extent[a] / edge), 1.0, 1024.0));
  return edge;
}

Bounds meshBounds(const Mesh& mesh)
{
  Bounds b;
  if (mesh.points.empty())
    return b;
  for (int a = 0; a < 3; ++a)
    b.lo[a] = b.hi[a] = mesh.points[a];
  for (std::size_t i = 0; i < mesh.pointCount(); ++i)
    for (int a = 0; a < 3; ++a)
    {
      b.lo[a] = std::min(b.lo[a], mesh.points[3 * i + a]);
      b.hi[a] = std::max(b.hi[a], mesh.points[3 * i + a]);
    }
  return b;
}

void checkRepresentable(const Mesh& mesh, const Bounds& b, int mantissaBits, double largest, const char* precision)
{
  // Each cell against the rounding where it lies: a far-field mesh (small cells near the centre, cells a
  // million times larger far out) is fine in float; small cells far from the centre are not.
  double farthest = 0, worstRatio = 0, worstRounding = 0, worstExtent = 0;
  std::size_t farPoint = 0, worstCell = 0;
  for (std::size_t i = 0; i < mesh.pointCount(); ++i)
    for (int a = 0; a < 3; ++a)
    {
      const double d = std::abs(mesh.points[3 * i + a] - b.center(a));
      if (d > farthest)
      {
        farthest = d;
        farPoint = i;
      }
    }
  for (std::size_t c = 0; c < mesh.cellCount(); ++c)
  {
    const std::int64_t* ids = mesh.cellPoints(c);
    double extent = 0, far = 0;
    for (int a = 0; a < 3; ++a)
    {
      double lo = mesh.points[3 * ids[0] + a], hi = lo;
      for (std::int64_t k = 1; k < mesh.cellSize(c); ++k)
      {
        lo = std::min(lo, mesh.points[3 * ids[k] + a]);
        hi = std::max(hi, mesh.points[3 * ids[k] + a]);
      }
      extent = std::max(extent, hi - lo);
      far = std::max({ far, std::abs(lo - b.center(a)), std::abs(hi - b.center(a)) });
    }
    if (!(extent > 0)) // cells whose corners all coincide hold no point, whatever the precision
      continue;
    const double rounding = std::ldexp(far, -(mantissaBits - 1));
    if (rounding / extent > worstRatio)
    {
      worstRatio = rounding / extent;
      worstRounding = rounding;
      worstExtent = extent;
      worstCell = c;
    }
  }
  if (farthest <= largest && !(worstRatio > 0.25))
    return;
  std::ostringstream s;
  if (farthest > largest)
  {
    const double* p = mesh.points.data() + 3 * farPoint;
    s << "mesh: point " << farPoint << " (" << p[0] << ", " << p[1] << ", " << p[2] << ") lies " << farthest
      << " from the mesh's centre, where " << precision << " coordinates overflow (beyond " << largest << ")";
  }
  else
  {
    const double* p = mesh.points.data() + 3 * mesh.cellPoints(worstCell)[0];
    s << "mesh: cell " << worstCell << " (" << worstExtent << " across, at (" << p[0] << ", " << p[1] << ", " << p[2]
      << ")) lies where " << precision << " coordinates round to " << worstRounding
      << ", more than a quarter of its size";
  }
  s << ": this method cannot hold the mesh";
  throw InvalidMesh(s.str());
}

} // namespace rqv

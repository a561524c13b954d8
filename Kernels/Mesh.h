// The kernel library's input: an unstructured mesh of linear cells in VTK's point ordering.
// Plain C++17; knows nothing of VTK (the Mapper module adapts vtkUnstructuredGrid to this).
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace rqv
{

// The vertex count names the type: 4 tetra, 5 pyramid, 6 wedge, 8 hexahedron (VTK order).
enum class CellType : std::uint8_t
{
  Tetra = 4,
  Pyramid = 5,
  Wedge = 6,
  Hexahedron = 8
};

bool isSupportedVertexCount(std::int64_t count);
const char* cellTypeName(CellType type);

enum class ScalarAssociation : std::uint8_t
{
  None,
  Points,
  Cells
};

// Thrown for input the library rejects; the message says what and where.
class InvalidMesh : public std::runtime_error
{
public:
  using std::runtime_error::runtime_error;
};

// A face that bounds more than two cells (duplicate or overlapping cells): no face sharing, so neither the
// shared-face methods nor the marcher's walk across faces; the other methods still locate.
class OverSharedFace : public InvalidMesh
{
public:
  using InvalidMesh::InvalidMesh;
};

struct Mesh
{
  std::vector<double> points;              // x, y, z per point, world coordinates
  std::vector<std::int64_t> cellOffsets;   // nCells + 1 entries into connectivity
  std::vector<std::int64_t> connectivity;  // point ids, VTK order within each cell
  std::vector<float> scalars;              // per point or per cell, as `association` says
  ScalarAssociation association = ScalarAssociation::None;

  std::size_t pointCount() const { return points.size() / 3; }
  std::size_t cellCount() const { return cellOffsets.empty() ? 0 : cellOffsets.size() - 1; }
  std::int64_t cellSize(std::size_t cell) const { return cellOffsets[cell + 1] - cellOffsets[cell]; }
  CellType cellType(std::size_t cell) const { return static_cast<CellType>(cellSize(cell)); }
  const std::int64_t* cellPoints(std::size_t cell) const { return connectivity.data() + cellOffsets[cell]; }

  // Appends a cell of 4, 5, 6 or 8 point ids; returns its id.
  std::size_t addCell(std::initializer_list<std::int64_t> ids);
  std::size_t addCell(const std::int64_t* ids, std::size_t count);
  std::size_t addPoint(double x, double y, double z);

  // Throws InvalidMesh for: an empty mesh, a cell of an unsupported size, point ids out of range,
  // non-finite coordinates, or a scalar array whose length does not match its association.
  // NaN scalars are allowed (they sample as NaN, which the transfer function treats as transparent).
  void validate() const;
};


struct Bounds
{
  double lo[3] = { 0, 0, 0 };
  double hi[3] = { 0, 0, 0 };
  double center(int axis) const { return 0.5 * (lo[axis] + hi[axis]); }
  double extent(int axis) const { return hi[axis] - lo[axis]; }
};

Bounds meshBounds(const Mesh& mesh);

// A grid of about `bins` bins over the box, as near cubes as its shape allows, at most 1024 a side: each
// axis's bin count and extent (a flat axis counts a millionth of the largest, so that a flat or point-like
// box still has volume). Returns the bins' common edge.
double binGrid(const Bounds& box, double bins, int resolution[3], double extent[3]);

// Throws InvalidMesh where coordinates taken relative to the mesh's box centre, in a type of
// `mantissaBits` bits (24: the device's float, 53: the host's double), cannot hold the mesh: a coordinate
// beyond `largest` (where the type's products overflow), or so far out that its rounding there exceeds a
// quarter of the smallest cell's extent (the cells would collapse or swap). Names the farthest point.
// `bounds`: meshBounds(mesh), which the callers need anyway.
void checkRepresentable(const Mesh& mesh, const Bounds& bounds, int mantissaBits, double largest, const char* precision);

} // namespace rqv

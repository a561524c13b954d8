// The face-sharing preprocess of the face methods (paper §6.2, §7): every cell's faces wound inward,
// matched into unique faces with the cells in front and behind, quads judged planar or not.
#pragma once

#include "Kernels/SceneData.h"

#include <cstdint>
#include <vector>

namespace rqv
{

// A quad counts as planar when the distance between its two diagonals is below this fraction of their
// mean length: two triangles then represent it to well within the kernels' float precision.
constexpr double kPlanarTolerance = 1e-6;

struct CellFace
{
  std::uint32_t ids[4];
  std::uint8_t size; // 3 or 4
};

// The faces of a cell, each wound counter-clockwise seen from inside the cell, whatever the cell's own
// orientation (inverted cells, as corner-point grids produce, have their faces flipped). Returns the count:
// 0 for a cell of no volume (below 1e-12 of its longest edge cubed), which holds no point.
int inwardFaces(const SceneData& data, std::size_t cell, CellFace faces[6]);

// Non-planarity of a quad: distance between its diagonals (as lines) over their mean length.
double quadWarp(const float* a, const float* b, const float* c, const float* d);

struct SharedFace
{
  std::uint32_t ids[4]; // counter-clockwise seen from inside `front`
  std::uint8_t size;
  bool nonPlanar;        // quads whose warp exceeds kPlanarTolerance
  std::uint8_t frontFace; // the face's index in the front cell's VTK face list
  std::uint8_t backFace;  // ... in the back cell's (undefined on the boundary)
  std::int32_t front;    // the cell that first claimed the face (sorted cell id)
  std::int32_t back;     // the cell on the other side, -1 on the boundary
};

struct FaceSet
{
  std::vector<SharedFace> faces;
  std::size_t boundary = 0, interior = 0, nonPlanarQuads = 0;
  double worstWarp = 0;
  // Non-conforming interfaces (hanging nodes, blocks with their own copies of the interface points): boundary
  // faces that lie on other cells' boundary faces, facing them. `stitched` were made shared faces (smaller
  // faces that tile a larger planar one, or exact duplicates); `unresolved` overlap others without tiling
  // them, where the face methods cannot be exact.
  std::size_t stitched = 0, unresolved = 0;
  // The smallest |volume| / longest edge^3 of a cell that has faces: below about 1e-7 a cell is thinner than
  // float resolves along a ray, and the face methods cannot tell its faces apart.
  double thinnestCell = 0;
};

// For each point, the smallest id of a point at exactly the same position: meshes that repeat points
// (blocks written separately, cracks in the numbering) still share the faces across the seam.
std::vector<std::uint32_t> weldedPointIds(const SceneData& data);

// Faces are taken without their repeated (welded) points: a hexahedron's quad collapsed to three points is
// the triangle a neighbouring wedge or pyramid shares, one collapsed to an edge or a point is no face.
// Matches faces by their full sorted (welded) point ids (no bit packing: the authors' public code packs three
// 20-bit ids and collides above a million points). A bucket sort on the smallest id, then a sort within
// each bucket: linear in the face count. Throws OverSharedFace naming the face and its cells when more than
// two cells claim one face.
FaceSet shareFaces(const SceneData& data, double planarTolerance = kPlanarTolerance);

// Where boundary faces lie on other cells' boundary faces (within this fraction of the larger face's size),
// facing them: those that tile a larger planar face get its cell behind them and the larger face goes; exact
// duplicates become one shared face. shareFaces calls it.
constexpr double kInterfaceTolerance = 1e-5;
void stitchInterfaces(const SceneData& data, FaceSet& set);

// The cell across each face of every cell (-1 on the boundary), `stride` entries a cell in VTK's face
// order: what the ray marcher walks along instead of locating every sample from scratch.
struct CellNeighbours
{
  std::uint32_t stride = 0; // the most faces any cell type present has: 4, 5 or 6
  std::vector<std::int32_t> cells;
};
CellNeighbours cellNeighbours(const SceneData& data, const FaceSet& faces);

} // namespace rqv

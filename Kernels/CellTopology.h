// Cell topology in VTK's conventions: the faces and edges of each linear cell type. Facts shared by the
// kernels' face preprocessing, the CPU reference and the procedural meshes.
#pragma once

#include "Kernels/Mesh.h"

namespace rqv
{

// VTK's face lists, outward by the right-hand rule for a positive cell. Triangles have size 3.
struct FaceTable
{
  int faceCount;
  int faceSize[6];
  int vertex[6][4];
};
const FaceTable& faceTable(CellType type);

struct EdgeTable
{
  int edgeCount;
  int vertex[12][2];
};
const EdgeTable& edgeTable(CellType type);

// For each corner, its three neighbours in the order that makes the determinant positive for a cell whose
// faces are outward, e.g. the hex's corner 0 has edges to 1, 3, 4 like the parametric axes. The pyramid's
// apex (four edges) is left out: `count` corners.
const int (*cornerEdges(CellType type, int& count))[3];

// The smallest product of a corner's three edge lengths (each bounds the volume at its corner): what a
// cell's volume is measured against for the degenerate-cell rule. Unlike the longest edge cubed it follows
// the cell's shape, so that a slab a millionth as thick as it is wide (a far-field mesh's graded cells) is
// not taken for a flat cell, while a flat one is flat against every corner. Corners on a collapsed edge
// (repeated points: a pinched hexahedron) bound nothing and are skipped; with none left, infinity (the
// cell holds no volume).
double cornerEdgeProduct(CellType type, const double pts[8][3]);

} // namespace rqv

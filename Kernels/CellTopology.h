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

} // namespace rqv

#include "Kernels/CellTopology.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace rqv
{

const FaceTable& faceTable(CellType type)
{
  // VTK 9.2's face order (what vtkTetra::GetFaceArray and its siblings give); tested against vtkCell::GetFace.
  static const FaceTable tet = { 4, { 3, 3, 3, 3 }, { { 0, 1, 3 }, { 1, 2, 3 }, { 2, 0, 3 }, { 0, 2, 1 } } };
  static const FaceTable pyramid = { 5, { 4, 3, 3, 3, 3 },
    { { 0, 3, 2, 1 }, { 0, 1, 4 }, { 1, 2, 4 }, { 2, 3, 4 }, { 3, 0, 4 } } };
  static const FaceTable wedge = { 5, { 3, 3, 4, 4, 4 },
    { { 0, 1, 2 }, { 3, 5, 4 }, { 0, 3, 4, 1 }, { 1, 4, 5, 2 }, { 2, 5, 3, 0 } } };
  static const FaceTable hex = { 6, { 4, 4, 4, 4, 4, 4 },
    { { 0, 4, 7, 3 }, { 1, 2, 6, 5 }, { 0, 1, 5, 4 }, { 3, 7, 6, 2 }, { 0, 3, 2, 1 }, { 4, 5, 6, 7 } } };
  switch (type)
  {
    case CellType::Tetra: return tet;
    case CellType::Pyramid: return pyramid;
    case CellType::Wedge: return wedge;
    case CellType::Hexahedron: return hex;
  }
  throw std::invalid_argument("faceTable: unsupported cell type");
}

const EdgeTable& edgeTable(CellType type)
{
  static const EdgeTable tet = { 6, { { 0, 1 }, { 1, 2 }, { 2, 0 }, { 0, 3 }, { 1, 3 }, { 2, 3 } } };
  static const EdgeTable pyramid = { 8,
    { { 0, 1 }, { 1, 2 }, { 2, 3 }, { 3, 0 }, { 0, 4 }, { 1, 4 }, { 2, 4 }, { 3, 4 } } };
  static const EdgeTable wedge = { 9,
    { { 0, 1 }, { 1, 2 }, { 2, 0 }, { 3, 4 }, { 4, 5 }, { 5, 3 }, { 0, 3 }, { 1, 4 }, { 2, 5 } } };
  static const EdgeTable hex = { 12, { { 0, 1 }, { 1, 2 }, { 3, 2 }, { 0, 3 }, { 4, 5 }, { 5, 6 }, { 7, 6 },
                                       { 4, 7 }, { 0, 4 }, { 1, 5 }, { 3, 7 }, { 2, 6 } } };
  switch (type)
  {
    case CellType::Tetra: return tet;
    case CellType::Pyramid: return pyramid;
    case CellType::Wedge: return wedge;
    case CellType::Hexahedron: return hex;
  }
  throw std::invalid_argument("edgeTable: unsupported cell type");
}

const int (*cornerEdges(CellType type, int& count))[3]
{
  static const int tet[4][3] = { { 1, 2, 3 }, { 2, 0, 3 }, { 0, 1, 3 }, { 0, 2, 1 } };
  static const int pyramid[4][3] = { { 1, 3, 4 }, { 2, 0, 4 }, { 3, 1, 4 }, { 0, 2, 4 } };
  // VTK's valid wedge has triangle 0,1,2 wound clockwise seen from 3,4,5: corner 0 pairs 2, 1, 3.
  static const int wedge[6][3] = { { 2, 1, 3 }, { 0, 2, 4 }, { 1, 0, 5 }, { 4, 5, 0 }, { 5, 3, 1 }, { 3, 4, 2 } };
  static const int hex[8][3] = { { 1, 3, 4 }, { 2, 0, 5 }, { 3, 1, 6 }, { 0, 2, 7 }, { 7, 5, 0 }, { 4, 6, 1 },
    { 5, 7, 2 }, { 6, 4, 3 } };
  count = type == CellType::Pyramid ? 4 : static_cast<int>(type); // a type's value is its corner count
  return type == CellType::Tetra ? tet : type == CellType::Pyramid ? pyramid : type == CellType::Wedge ? wedge : hex;
}

double cornerEdgeProduct(CellType type, const double pts[8][3])
{
  auto distance = [](const double* a, const double* b) {
    return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
  };
  int count = 0;
  const int(*corners)[3] = cornerEdges(type, count);
  double smallest = std::numeric_limits<double>::infinity();
  for (int c = 0; c < count; ++c)
  {
    const double product = distance(pts[c], pts[corners[c][0]]) * distance(pts[c], pts[corners[c][1]]) *
      distance(pts[c], pts[corners[c][2]]);
    if (product > 0)
      smallest = std::min(smallest, product);
  }
  return smallest;
}

} // namespace rqv

// The VTK cell types the kernels take, one switch for the module: which linear cell each VTK type is
// located as (the mesh conversion) and interpolated as (the probe filter). Internal to the module.
#pragma once

#include <vtkCellType.h>

namespace rqv_cells
{

// The linear cell the kernels locate a VTK cell as (VTK's order, its first points: quadratic and
// higher-order cells list their corners first). Voxels keep their own point order: their parametric cube
// is the hexahedron's (the conversion reorders the points, not the coordinates), so vtkVoxel's functions
// give each voxel point its weight.
enum class Linear : unsigned char
{
  None,
  Tetra,
  Pyramid,
  Wedge,
  Hexahedron,
  Voxel
};

inline Linear linearType(int type)
{
  switch (type)
  {
    case VTK_TETRA:
    case VTK_QUADRATIC_TETRA:
    case VTK_LAGRANGE_TETRAHEDRON:
    case VTK_BEZIER_TETRAHEDRON:
      return Linear::Tetra;
    case VTK_PYRAMID:
    case VTK_QUADRATIC_PYRAMID:
    case VTK_TRIQUADRATIC_PYRAMID:
    case VTK_LAGRANGE_PYRAMID:
    case VTK_BEZIER_PYRAMID:
      return Linear::Pyramid;
    case VTK_WEDGE:
    case VTK_QUADRATIC_WEDGE:
    case VTK_QUADRATIC_LINEAR_WEDGE:
    case VTK_BIQUADRATIC_QUADRATIC_WEDGE:
    case VTK_LAGRANGE_WEDGE:
    case VTK_BEZIER_WEDGE:
      return Linear::Wedge;
    case VTK_HEXAHEDRON:
    case VTK_QUADRATIC_HEXAHEDRON:
    case VTK_TRIQUADRATIC_HEXAHEDRON:
    case VTK_BIQUADRATIC_QUADRATIC_HEXAHEDRON:
    case VTK_LAGRANGE_HEXAHEDRON:
    case VTK_BEZIER_HEXAHEDRON:
      return Linear::Hexahedron;
    case VTK_VOXEL:
      return Linear::Voxel;
    default:
      return Linear::None;
  }
}

inline int cornerCount(Linear type)
{
  static const int counts[] = { 0, 4, 5, 6, 8, 8 };
  return counts[static_cast<int>(type)];
}

// Higher-order cells: the kernels take them by their corners, where vtkProbeFilter interpolates with the
// whole cell's functions (mid-edge values, curved edges).
inline bool higherOrder(int type)
{
  return linearType(type) != Linear::None && type != VTK_TETRA && type != VTK_PYRAMID && type != VTK_WEDGE &&
    type != VTK_HEXAHEDRON && type != VTK_VOXEL;
}

} // namespace rqv_cells

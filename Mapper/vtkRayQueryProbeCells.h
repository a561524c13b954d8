// The probe filter's access to the source's cells: which linear cell the kernels located each VTK cell
// as, its weights and derivatives, points and corners read from the grid's arrays. Private to
// vtkRayQueryProbeFilter.
#pragma once

#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkCellType.h>
#include <vtkDataSetAttributes.h>
#include <vtkGenericCell.h>
#include <vtkNew.h>
#include <vtkPoints.h>
#include <vtkTypeInt32Array.h>
#include <vtkTypeInt64Array.h>
#include <vtkUnsignedCharArray.h>
#include <vtkUnstructuredGrid.h>
#include <vtkVoxel.h>
#include <vtkAOSDataArrayTemplate.h>
#include "Kernels/Prefetch.h"
#include "vtkRayQueryCellTypes.h"
#include "Kernels/reference/CpuReference.h"
#include <cstdint>
#include <vector>

namespace rqv_probe
{

using rqv_cells::cornerCount;
using rqv_cells::higherOrder;
using rqv_cells::Linear;
using rqv_cells::linearType;

// Points a located cell's weights can have: 8 for the kernels' types, 12 for the hexagonal prisms and
// polyhedra that the conversion decomposes into tets (larger polyhedra fall back to vtkProbeFilter).
constexpr int kMaxCorners = 12;

// The cells the conversion decomposes into tets: a point found in one of them is interpolated with VTK's
// own functions of the whole cell (vtkPentagonalPrism, vtkHexagonalPrism, vtkPolyhedron).
inline bool decomposedType(int type)
{
  return type == VTK_PENTAGONAL_PRISM || type == VTK_HEXAGONAL_PRISM || type == VTK_POLYHEDRON;
}

// Points answered by a blanked cell (hidden or duplicate, which are not probed) that a visible cell holds
// too (on a common face, edge or vertex, or across a fault of a non-conforming grid): that cell answers,
// with VTK's parametric coordinates, as a search that skips blanked cells would. Rare, so serial, with a
// vtkStaticCellLocator built only when needed.
void preferVisibleCells(vtkUnstructuredGrid* grid, const double* xyz, std::int64_t* cells, double* pcoords, vtkIdType n);

// VTK's own shape functions of the linear type (weights in the cell's point order): the kernels' reference
// copy of them (Kernels/reference, tested against VTK's) where it has the type, a call into this library
// rather than one through the PLT per point; VTK's for the voxel.
inline void shapeFunctions(Linear type, const double pcoords[3], double* weights)
{
  switch (type)
  {
    case Linear::Tetra: rqv::reference::shapeFunctions(rqv::CellType::Tetra, pcoords, weights); break;
    case Linear::Pyramid: rqv::reference::shapeFunctions(rqv::CellType::Pyramid, pcoords, weights); break;
    case Linear::Wedge: rqv::reference::shapeFunctions(rqv::CellType::Wedge, pcoords, weights); break;
    case Linear::Hexahedron: rqv::reference::shapeFunctions(rqv::CellType::Hexahedron, pcoords, weights); break;
    case Linear::Voxel: vtkVoxel::InterpolationFunctions(pcoords, weights); break;
    default: break;
  }
}

// Read-only access to a grid's cells and points from many threads (vtkCellArray's own accessors may use
// a shared buffer when the storage is 32-bit).
struct CellAccess
{
  const vtkTypeInt64* Offsets64 = nullptr;
  const vtkTypeInt64* Connectivity64 = nullptr;
  const vtkTypeInt32* Offsets32 = nullptr;
  const vtkTypeInt32* Connectivity32 = nullptr;
  const unsigned char* Types = nullptr;
  const unsigned char* Ghosts = nullptr; // HIDDENCELL | DUPLICATECELL cells are not probed (as vtkProbeFilter)
  // Point coordinates for the refinement (float or double; others converted once).
  const float* PointsF = nullptr;
  const double* PointsD = nullptr;
  std::vector<double> Converted;
  bool Refine = false;
  vtkUnstructuredGrid* Grid = nullptr; // for the decomposed cells, evaluated by VTK

  CellAccess(vtkUnstructuredGrid* grid, bool refine)
    : Refine(refine)
    , Grid(grid)
  {
    vtkCellArray* cells = grid->GetCells();
    if (cells->IsStorage64Bit())
    {
      this->Offsets64 = cells->GetOffsetsArray64()->GetPointer(0);
      this->Connectivity64 = cells->GetConnectivityArray64()->GetPointer(0);
    }
    else
    {
      this->Offsets32 = cells->GetOffsetsArray32()->GetPointer(0);
      this->Connectivity32 = cells->GetConnectivityArray32()->GetPointer(0);
    }
    this->Types = grid->GetCellTypesArray()->GetPointer(0);
    auto* ghosts = vtkUnsignedCharArray::SafeDownCast(
      grid->GetCellData()->GetArray(vtkDataSetAttributes::GhostArrayName()));
    if (ghosts && ghosts->GetNumberOfComponents() == 1 && ghosts->GetNumberOfTuples() == grid->GetNumberOfCells())
      this->Ghosts = ghosts->GetPointer(0);
    if (refine)
    {
      vtkDataArray* data = grid->GetPoints()->GetData();
      if (auto* f = vtkAOSDataArrayTemplate<float>::FastDownCast(data))
        this->PointsF = f->GetPointer(0);
      else if (auto* d = vtkAOSDataArrayTemplate<double>::FastDownCast(data))
        this->PointsD = d->GetPointer(0);
      else
      {
        this->Converted.resize(3 * static_cast<std::size_t>(data->GetNumberOfTuples()));
        for (vtkIdType i = 0; i < data->GetNumberOfTuples(); ++i)
          data->GetTuple(i, this->Converted.data() + 3 * i);
        this->PointsD = this->Converted.data();
      }
    }
  }

  // Hints that a cell will be read soon, in two stages (its offset, then what the offset points to): in
  // Morton order of the queries the source's cells are near, not next to, each other in memory.
  void PrefetchOffset(vtkIdType cell) const
  {
    if (this->Offsets64)
      rqv::prefetchLine(this->Offsets64 + cell);
    else
      rqv::prefetchLine(this->Offsets32 + cell);
    this->PrefetchType(cell);
  }
  void PrefetchType(vtkIdType cell) const { rqv::prefetchLine(this->Types + cell); }
  void PrefetchCorners(vtkIdType cell) const
  {
    if (this->Offsets64)
      rqv::prefetchLine(this->Connectivity64 + this->Offsets64[cell]);
    else
      rqv::prefetchLine(this->Connectivity32 + this->Offsets32[cell]);
  }

  bool Blanked(vtkIdType cell) const
  {
    return this->Ghosts &&
      (this->Ghosts[cell] & (vtkDataSetAttributes::HIDDENCELL | vtkDataSetAttributes::DUPLICATECELL)) != 0;
  }

  void Point(vtkIdType id, double x[3]) const
  {
    if (this->PointsF)
      for (int a = 0; a < 3; ++a)
        x[a] = static_cast<double>(this->PointsF[3 * id + a]);
    else
      for (int a = 0; a < 3; ++a)
        x[a] = this->PointsD[3 * id + a];
  }

  // Newton's method in double (the reference's step) from the kernel's parametric coordinates (found in
  // float, recentred), to the parametric coordinates of the double point: one step from float accuracy
  // reaches about 1e-10 (two at most). A singular or diverging step keeps what the kernel found.
  void Refine3(Linear type, int n, const vtkIdType* ids, const double x[3], double pcoords[3]) const
  {
    // A voxel's corners in the hexahedron's order: its parametric cube is the hexahedron's.
    static const int voxelToHex[8] = { 0, 1, 3, 2, 4, 5, 7, 6 };
    double corner[8][3];
    for (int j = 0; j < n && j < 8; ++j)
      this->Point(ids[type == Linear::Voxel ? voxelToHex[j] : j], corner[j]);
    const rqv::CellType cellType = type == Linear::Tetra ? rqv::CellType::Tetra
      : type == Linear::Pyramid                         ? rqv::CellType::Pyramid
      : type == Linear::Wedge                           ? rqv::CellType::Wedge
                                                        : rqv::CellType::Hexahedron;
    for (int iteration = 0; iteration < 2; ++iteration)
    {
      double dp[3];
      if (!rqv::reference::newtonStep(cellType, corner, x, pcoords, 0.0, dp))
        return;
      const double step = std::max({ std::abs(dp[0]), std::abs(dp[1]), std::abs(dp[2]) });
      if (!(step < 1e-2)) // not a refinement (or NaN): keep the kernel's answer
        return;
      for (int k = 0; k < 3; ++k)
        pcoords[k] -= dp[k];
      // Newton converges quadratically: after a step of at most 1e-5 (the kernel's float coordinates are
      // off by about 1e-7), the error is of the order of 1e-10 and a second step buys nothing visible.
      // Linear maps (tetrahedra, voxels) are exact after one step.
      if (step < 1e-5 || type == Linear::Tetra || type == Linear::Voxel)
        return;
    }
  }

  // Corner count and weights of `cell` at `pcoords`, its point ids read from `corners` (the same cell's
  // grid point ids in the host locator's table, rqv::HostLocator::originalCorners: near the last cell's
  // in Morton order, where the grid's own need not be); 0 where the cell is not a linear tet, pyramid,
  // wedge or hexahedron (VTK's order is then not the table's: Corners decides).
  // Nothing to refine: the host's solve is double.
  int LinearCorners(vtkIdType cell, const std::uint32_t* corners, const double pcoords[3], vtkIdType* ids,
    double* weights) const
  {
    const unsigned char type = this->Types[cell];
    if (type != VTK_TETRA && type != VTK_PYRAMID && type != VTK_WEDGE && type != VTK_HEXAHEDRON)
      return 0;
    const Linear linear = linearType(type);
    const int n = cornerCount(linear);
    for (int k = 0; k < n; ++k)
      ids[k] = static_cast<vtkIdType>(corners[k]);
    shapeFunctions(linear, pcoords, weights);
    return n;
  }

  // A decomposed cell's point count, point ids and VTK's weights and parametric coordinates at x.
  int Evaluated(vtkIdType cell, const double x[3], double pcoords[3], vtkIdType* ids, double* weights) const;

  // Corner count and weights of `cell` for the point x at `pcoords` (refined in place), its first point
  // ids into `ids`; 0 if the cell is not probed.
  int Corners(vtkIdType cell, const double x[3], double pcoords[3], vtkIdType* ids, double* weights) const
  {
    if (this->Blanked(cell))
      return 0;
    if (decomposedType(this->Types[cell]))
      return this->Evaluated(cell, x, pcoords, ids, weights);
    const Linear type = linearType(this->Types[cell]);
    const int n = cornerCount(type);
    if (this->Offsets64)
    {
      const vtkTypeInt64* p = this->Connectivity64 + this->Offsets64[cell];
      for (int k = 0; k < n; ++k)
        ids[k] = static_cast<vtkIdType>(p[k]);
    }
    else
    {
      const vtkTypeInt32* p = this->Connectivity32 + this->Offsets32[cell];
      for (int k = 0; k < n; ++k)
        ids[k] = static_cast<vtkIdType>(p[k]);
    }
    if (n && this->Refine)
      this->Refine3(type, n, ids, x, pcoords);
    shapeFunctions(type, pcoords, weights);
    return n;
  }
};

// (CellAccess::Evaluated, out of line: one vtkGenericCell a thread.)
inline int CellAccess::Evaluated(vtkIdType cell, const double x[3], double pcoords[3], vtkIdType* ids, double* weights) const
{
  thread_local vtkNew<vtkGenericCell> generic;
  this->Grid->GetCell(cell, generic);
  const int n = static_cast<int>(generic->GetNumberOfPoints());
  if (n > kMaxCorners)
    return 0;
  double closest[3], dist2 = 0;
  int sub = 0;
  double point[3] = { x[0], x[1], x[2] };
  generic->EvaluatePosition(point, closest, sub, pcoords, dist2, weights);
  for (int k = 0; k < n; ++k)
    ids[k] = generic->GetPointId(k);
  return n;
}

} // namespace rqv_probe

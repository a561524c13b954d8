#include "vtkRayQueryProbeFilter.h"

#include "vtkRayQueryLocator.h"
#include "vtkRayQueryLocatorInternals.h"

#include "Kernels/Morton.h"
#include "Kernels/Prefetch.h"

#include <vtkAOSDataArrayTemplate.h>
#include <vtkAppendFilter.h>
#include <vtkArrayDispatch.h>
#include <vtkBoundingBox.h>
#include <vtkCallbackCommand.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkCellType.h>
#include <vtkCellTypes.h>
#include <vtkCharArray.h>
#include <vtkCommand.h>
#include <vtkCompositeDataIterator.h>
#include <vtkCompositeDataSet.h>
#include <vtkDataArrayRange.h>
#include <vtkDataObject.h>
#include <vtkDataSetAttributes.h>
#include <vtkDataSetAttributesFieldList.h>
#include <vtkDoubleArray.h>
#include <vtkGenericCell.h>
#include <vtkHexahedron.h>
#include <vtkIdList.h>
#include <vtkIdTypeArray.h>
#include <vtkInformation.h>
#include <vtkInformationVector.h>
#include <vtkMath.h>
#include <vtkNew.h>
#include <vtkObjectFactory.h>
#include <vtkPointData.h>
#include <vtkPointSet.h>
#include <vtkPoints.h>
#include <vtkPyramid.h>
#include <vtkSMPTools.h>
#include <vtkSmartPointer.h>
#include <vtkStaticCellLocator.h>
#include <vtkTetra.h>
#include <vtkTypeInt32Array.h>
#include <vtkTypeInt64Array.h>
#include <vtkUnsignedCharArray.h>
#include <vtkUnstructuredGrid.h>
#include <vtkVoxel.h>
#include <vtkWeakPointer.h>
#include <vtkWedge.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <memory>
#include <string>
#include <vector>

vtkStandardNewMacro(vtkRayQueryProbeFilter);

namespace
{

using Clock = std::chrono::steady_clock;
double secondsSince(Clock::time_point start)
{
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// Points a located cell's weights can have: 8 for the kernels' types, 12 for the hexagonal prisms and
// polyhedra that the conversion decomposes into tets (larger polyhedra fall back to vtkProbeFilter).
constexpr int kMaxCorners = 12;
// Points handled together by one thread: their weights and point ids stay in cache while every array
// is interpolated from them.
constexpr vtkIdType kBlock = 256;

// The linear cell the kernels located a VTK cell as (VTK's order, its first points: quadratic and
// higher-order cells list their corners first), mirroring vtkRayQueryMeshConversion. Voxels keep their own
// point order: their parametric cube is the hexahedron's (the conversion reorders the points, not the
// coordinates), so vtkVoxel's functions give each voxel point its weight.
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

// The cells the conversion decomposes into tets: a point found in one of them is interpolated with VTK's
// own functions of the whole cell (vtkPentagonalPrism, vtkHexagonalPrism, vtkPolyhedron).
inline bool decomposedType(int type)
{
  return type == VTK_PENTAGONAL_PRISM || type == VTK_HEXAGONAL_PRISM || type == VTK_POLYHEDRON;
}

inline int cornerCount(Linear type)
{
  static const int counts[] = { 0, 4, 5, 6, 8, 8 };
  return counts[static_cast<int>(type)];
}

// Points answered by a blanked cell (hidden or duplicate, which are not probed) that a visible cell holds
// too (on a common face, edge or vertex, or across a fault of a non-conforming grid): that cell answers,
// with VTK's parametric coordinates, as a search that skips blanked cells would. Rare, so serial, with a
// vtkStaticCellLocator built only when needed.
void preferVisibleCells(vtkUnstructuredGrid* grid, const double* xyz, std::int64_t* cells, double* pcoords, vtkIdType n)
{
  auto* ghostArray =
    vtkUnsignedCharArray::SafeDownCast(grid->GetCellData()->GetArray(vtkDataSetAttributes::GhostArrayName()));
  if (!ghostArray || ghostArray->GetNumberOfTuples() != grid->GetNumberOfCells())
    return;
  const unsigned char* ghosts = ghostArray->GetPointer(0);
  const unsigned char blanked = vtkDataSetAttributes::HIDDENCELL | vtkDataSetAttributes::DUPLICATECELL;
  const vtkIdType nCells = grid->GetNumberOfCells();
  vtkSmartPointer<vtkStaticCellLocator> search;
  vtkNew<vtkGenericCell> cell;
  vtkNew<vtkIdList> candidates;
  std::vector<double> weights(static_cast<std::size_t>(std::max(8, grid->GetMaxCellSize())));
  const double pad = 1e-9 * std::sqrt(grid->GetLength2());
  for (vtkIdType k = 0; k < n; ++k)
  {
    const std::int64_t answer = cells[k];
    if (answer < 0 || answer >= nCells || !(ghosts[answer] & blanked))
      continue;
    if (!search)
    {
      search = vtkSmartPointer<vtkStaticCellLocator>::New();
      search->SetDataSet(grid);
      search->BuildLocator();
    }
    const double* x = xyz + 3 * k;
    double box[6] = { x[0] - pad, x[0] + pad, x[1] - pad, x[1] + pad, x[2] - pad, x[2] + pad };
    search->FindCellsWithinBounds(box, candidates);
    for (vtkIdType c = 0; c < candidates->GetNumberOfIds(); ++c)
    {
      const vtkIdType candidate = candidates->GetId(c);
      if (ghosts[candidate] & blanked || vtkCellTypes::GetDimension(grid->GetCellType(candidate)) != 3)
        continue;
      grid->GetCell(candidate, cell);
      double closest[3], pc[3], distance2 = 0;
      int sub = 0;
      if (cell->EvaluatePosition(x, closest, sub, pc, distance2, weights.data()) == 1)
      {
        cells[k] = candidate;
        std::copy_n(pc, 3, pcoords + 3 * k);
        break;
      }
    }
  }
}

// Higher-order cells: the kernels take them by their corners, where vtkProbeFilter interpolates with the
// whole cell's functions (mid-edge values, curved edges).
inline bool higherOrder(int type)
{
  return linearType(type) != Linear::None && type != VTK_TETRA && type != VTK_PYRAMID && type != VTK_WEDGE &&
    type != VTK_HEXAHEDRON && type != VTK_VOXEL;
}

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

// Their derivatives: derivs[k * n + j] is the derivative of weight j along parametric axis k.
inline void shapeDerivatives(Linear type, const double pcoords[3], double* derivs)
{
  switch (type)
  {
    case Linear::Tetra: vtkTetra::InterpolationDerivs(pcoords, derivs); break;
    case Linear::Pyramid: vtkPyramid::InterpolationDerivs(pcoords, derivs); break;
    case Linear::Wedge: vtkWedge::InterpolationDerivs(pcoords, derivs); break;
    case Linear::Hexahedron: vtkHexahedron::InterpolationDerivs(pcoords, derivs); break;
    case Linear::Voxel: vtkVoxel::InterpolationDerivs(pcoords, derivs); break;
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
    rqv::prefetchLine(this->Types + cell);
  }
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

  // Newton's method in double from the kernel's parametric coordinates (found in float, recentred), to
  // the parametric coordinates of the double point: one step from float accuracy reaches about 1e-10 (two
  // at most). A singular or diverging step keeps what the kernel found.
  void Refine3(Linear type, int n, const vtkIdType* ids, const double x[3], double pcoords[3]) const
  {
    double corner[kMaxCorners][3];
    for (int j = 0; j < n; ++j)
      this->Point(ids[j], corner[j]);
    for (int iteration = 0; iteration < 2; ++iteration)
    {
      double w[kMaxCorners], d[3 * kMaxCorners];
      shapeFunctions(type, pcoords, w);
      shapeDerivatives(type, pcoords, d);
      double f[3] = { -x[0], -x[1], -x[2] }, jac[3][3] = { { 0, 0, 0 }, { 0, 0, 0 }, { 0, 0, 0 } };
      for (int j = 0; j < n; ++j)
        for (int a = 0; a < 3; ++a)
        {
          f[a] += w[j] * corner[j][a];
          for (int k = 0; k < 3; ++k)
            jac[a][k] += corner[j][a] * d[k * n + j];
        }
      // Solve jac * dp = -f by Cramer's rule.
      const double c0 = jac[1][1] * jac[2][2] - jac[1][2] * jac[2][1];
      const double c1 = jac[1][2] * jac[2][0] - jac[1][0] * jac[2][2];
      const double c2 = jac[1][0] * jac[2][1] - jac[1][1] * jac[2][0];
      const double det = jac[0][0] * c0 + jac[0][1] * c1 + jac[0][2] * c2;
      if (!(std::abs(det) > 0.0))
        return;
      const double inv = -1.0 / det;
      const double dp[3] = {
        inv * (f[0] * c0 + f[1] * (jac[0][2] * jac[2][1] - jac[0][1] * jac[2][2]) +
                f[2] * (jac[0][1] * jac[1][2] - jac[0][2] * jac[1][1])),
        inv * (f[0] * c1 + f[1] * (jac[0][0] * jac[2][2] - jac[0][2] * jac[2][0]) +
                f[2] * (jac[0][2] * jac[1][0] - jac[0][0] * jac[1][2])),
        inv * (f[0] * c2 + f[1] * (jac[0][1] * jac[2][0] - jac[0][0] * jac[2][1]) +
                f[2] * (jac[0][0] * jac[1][1] - jac[0][1] * jac[1][0])),
      };
      const double step = std::max({ std::abs(dp[0]), std::abs(dp[1]), std::abs(dp[2]) });
      if (!(step < 1e-2)) // not a refinement (or NaN): keep the kernel's answer
        return;
      for (int k = 0; k < 3; ++k)
        pcoords[k] += dp[k];
      // Newton converges quadratically: after a step of at most 1e-5 (the kernel's float coordinates are
      // off by about 1e-7), the error is of the order of 1e-10 and a second step buys nothing visible.
      // Linear maps (tetrahedra, voxels) are exact after one step.
      if (step < 1e-5 || type == Linear::Tetra || type == Linear::Voxel)
        return;
    }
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

// What a block of points found: per point its cell (-1: nothing to interpolate), corner count, ids, weights.
struct Block
{
  vtkIdType Count = 0;
  vtkIdType To[kBlock]; // the output tuple of each point
  vtkIdType Cell[kBlock];
  int Corners[kBlock];
  vtkIdType Ids[kBlock * kMaxCorners];
  double Weights[kBlock * kMaxCorners];
};

// vtkDataSetAttributesFieldList's nearest-neighbour choice for categorical data (CategoricalData): it
// keeps the running maximum in a vtkIdType, so the last corner whose weight exceeds the truncated maximum
// wins. Reproduced as is, so that outputs are equal.
inline vtkIdType nearestCorner(const vtkIdType* ids, const double* weights, int n)
{
  vtkIdType maxId = ids[0];
  vtkIdType maxWeight = 0;
  for (int j = 0; j < n; ++j)
    if (weights[j] > maxWeight)
    {
      maxWeight = static_cast<vtkIdType>(weights[j]);
      maxId = ids[j];
    }
  return maxId;
}

struct Job
{
  virtual ~Job() = default;
  virtual void Run(const Block& block) = 0;
};

// One point array of the source interpolated into its output array (same value type, AOS output: the
// field list creates it with vtkAbstractArray::CreateArray). Integers rounded as vtkGenericDataArray's
// InterpolateTuple rounds them; zeros where no cell was found (vtkProbeFilter's Fill(0)).
template <typename SrcArrayT>
struct PointJob : Job
{
  using T = vtk::GetAPIType<SrcArrayT>;
  SrcArrayT* Src;
  vtkAOSDataArrayTemplate<T>* Dst;
  int Components;
  bool Nearest;

  PointJob(SrcArrayT* src, vtkAOSDataArrayTemplate<T>* dst, bool nearest)
    : Src(src)
    , Dst(dst)
    , Components(dst->GetNumberOfComponents())
    , Nearest(nearest)
  {
  }

  void Run(const Block& b) override
  {
    const auto src = vtk::DataArrayValueRange(this->Src);
    const int nc = this->Components;
    T* const base = this->Dst->GetPointer(0);
    for (vtkIdType i = 0; i < b.Count; ++i)
    {
      T* out = base + b.To[i] * nc;
      const int n = b.Corners[i];
      const vtkIdType* ids = b.Ids + i * kMaxCorners;
      const double* w = b.Weights + i * kMaxCorners;
      if (n == 0)
      {
        std::fill(out, out + nc, static_cast<T>(0));
      }
      else if (this->Nearest)
      {
        const vtkIdType from = nearestCorner(ids, w, n) * nc;
        for (int c = 0; c < nc; ++c)
          out[c] = src[from + c];
      }
      else
      {
        for (int c = 0; c < nc; ++c)
        {
          double value = 0.0;
          for (int j = 0; j < n; ++j)
            value += w[j] * static_cast<double>(src[ids[j] * nc + c]);
          vtkMath::RoundDoubleToIntegralIfNecessary(value, out + c);
        }
      }
    }
  }
};

// One cell array of the source copied from the cell that holds each point (vtkProbeFilter's CopyTuple).
template <typename SrcArrayT>
struct CellJob : Job
{
  using T = vtk::GetAPIType<SrcArrayT>;
  SrcArrayT* Src;
  vtkAOSDataArrayTemplate<T>* Dst;
  int Components;

  CellJob(SrcArrayT* src, vtkAOSDataArrayTemplate<T>* dst)
    : Src(src)
    , Dst(dst)
    , Components(dst->GetNumberOfComponents())
  {
  }

  void Run(const Block& b) override
  {
    const auto src = vtk::DataArrayValueRange(this->Src);
    const int nc = this->Components;
    T* const base = this->Dst->GetPointer(0);
    for (vtkIdType i = 0; i < b.Count; ++i)
    {
      T* out = base + b.To[i] * nc;
      if (b.Corners[i] == 0)
      {
        std::fill(out, out + nc, static_cast<T>(0));
        continue;
      }
      const vtkIdType from = b.Cell[i] * nc;
      for (int c = 0; c < nc; ++c)
        out[c] = src[from + c];
    }
  }
};

struct MakeJob
{
  vtkAbstractArray* Dst;
  bool Cell;
  bool Nearest;
  std::unique_ptr<Job> Result;

  template <typename SrcArrayT>
  void operator()(SrcArrayT* src)
  {
    using T = vtk::GetAPIType<SrcArrayT>;
    auto* dst = vtkAOSDataArrayTemplate<T>::FastDownCast(this->Dst);
    if (!dst || dst->GetDataType() != src->GetDataType() ||
      dst->GetNumberOfComponents() != src->GetNumberOfComponents())
      return;
    if (this->Cell)
      this->Result.reset(new CellJob<SrcArrayT>(src, dst));
    else
      this->Result.reset(new PointJob<SrcArrayT>(src, dst, this->Nearest));
  }
};

// Runs `body` with vtkSMPTools threaded even where VTK's default backend is Sequential (as ParaView's VTK
// on Debian is), unless the user chose a backend with VTK_SMP_BACKEND_IN_USE.
template <typename F>
void parallelScope(F&& body)
{
  const char* backend = vtkSMPTools::GetBackend();
  if (!std::getenv("VTK_SMP_BACKEND_IN_USE") && backend && std::strcmp(backend, "Sequential") == 0)
    vtkSMPTools::LocalScope(vtkSMPTools::Config(std::string("STDThread")), body);
  else
    body();
}

// The index of `array` in `dsa`, -1 if absent.
int indexOf(vtkFieldData* dsa, vtkAbstractArray* array)
{
  for (int i = 0; i < dsa->GetNumberOfArrays(); ++i)
    if (dsa->GetAbstractArray(i) == array)
      return i;
  return -1;
}

} // namespace

struct vtkRayQueryProbeFilter::Internals
{
  vtkNew<vtkRayQueryLocator> Locator;
  vtkNew<vtkCallbackCommand> LocatorProgress;
  bool FastInitialize = false; // InitializeOutputArrays: sizes only (every tuple is written later)
  double KernelSeconds = 0, LocateSeconds = 0, InterpolationSeconds = 0, PreparationSeconds = 0;
  vtkIdType Corrected = 0;
  double CorrectionSeconds = 0;
  std::string LastPath, ResolvedMethod;
  std::string LocatorMethod; // the method the locator runs: Method, with "auto" resolved (RequestData)
  // Per-point scratch of the last run, kept for the next: fresh pages of this size cost more than the sort.
  struct
  {
    std::vector<std::int64_t> Cells;
    std::vector<std::uint32_t> Order, Buckets; // the queries' order (query k is point Order[k]); the sort's scratch
    std::vector<std::vector<std::uint32_t>> BucketCounts;
    std::vector<double> Pcoords, SortedXyz;
  } Scratch;
  vtkRayQueryCompositeMerge Merge; // a composite source as one grid
  double ProgressBase = 0, ProgressScale = 0;
};

vtkRayQueryProbeFilter::vtkRayQueryProbeFilter()
  : Impl(new Internals)
{
  this->SetMethod("auto");
  this->SetCellIdArrayName("vtkCellId");
  // The locator's preparation progress becomes the filter's, scaled into its stage.
  this->Impl->LocatorProgress->SetClientData(this);
  this->Impl->LocatorProgress->SetCallback([](vtkObject*, unsigned long, void* client, void* data) {
    auto* self = static_cast<vtkRayQueryProbeFilter*>(client);
    const double f = data ? *static_cast<double*>(data) : 0.0;
    self->UpdateProgress(self->Impl->ProgressBase + self->Impl->ProgressScale * f);
  });
  this->Impl->Locator->AddObserver(vtkCommand::ProgressEvent, this->Impl->LocatorProgress);
  // The filter reports its locator's errors itself, once (vtkErrorMacro prints only where nothing observes).
  vtkNew<vtkCallbackCommand> quiet;
  this->Impl->Locator->AddObserver(vtkCommand::ErrorEvent, quiet);
}

vtkRayQueryProbeFilter::~vtkRayQueryProbeFilter()
{
  this->SetMethod(nullptr);
  this->SetCellIdArrayName(nullptr);
}

int vtkRayQueryProbeFilter::FillInputPortInformation(int port, vtkInformation* info)
{
  if (!this->Superclass::FillInputPortInformation(port, info))
    return 0;
  if (port == 1)
  {
    info->Set(vtkAlgorithm::INPUT_REQUIRED_DATA_TYPE(), "vtkDataSet");
    info->Append(vtkAlgorithm::INPUT_REQUIRED_DATA_TYPE(), "vtkCompositeDataSet");
  }
  return 1;
}

void vtkRayQueryProbeFilter::InitializeOutputArrays(vtkPointData* outPD, vtkIdType numPts)
{
  if (!this->Impl->FastInitialize)
  {
    this->Superclass::InitializeOutputArrays(outPD, numPts);
    return;
  }
  // Sizes only: the probing writes every tuple of the arrays it handles (zeros outside) and fills the
  // others itself.
  for (int i = 0; i < outPD->GetNumberOfArrays(); ++i)
    if (vtkDataArray* da = outPD->GetArray(i))
      da->SetNumberOfTuples(numPts);
}

vtkUnstructuredGrid* vtkRayQueryProbeFilter::MergedSource(vtkDataObject* object)
{
  return this->Impl->Merge.Merge(object);
}

int vtkRayQueryProbeFilter::FallBack(
  const char* why, vtkInformation* request, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  this->Impl->LastPath = std::string("vtkProbeFilter (") + why + ")";
  vtkDataObject* source = inputVector[1]->GetInformationObject(0)->Get(vtkDataObject::DATA_OBJECT());
  if (!vtkCompositeDataSet::SafeDownCast(source))
    return this->Superclass::RequestData(request, inputVector, outputVector);
  // vtkProbeFilter cannot take the composite itself: its steps, on the merged grid.
  vtkDataSet* input = vtkDataSet::GetData(inputVector[0]);
  vtkDataSet* output = vtkDataSet::GetData(outputVector);
  vtkUnstructuredGrid* grid = this->MergedSource(source);
  output->CopyStructure(input);
  if (grid && this->CategoricalData == 1 && !this->CheckCategorical(grid, output))
    return 1;
  if (grid)
    this->Probe(input, grid, output);
  this->PassAttributeData(input, grid, output);
  return 1;
}

int vtkRayQueryProbeFilter::RequestData(
  vtkInformation* request, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  // A failed update leaves an empty output, as VTK's filters do, never points with arrays half written.
  // The failure was reported once (vtkErrorMacro, with why); returning 1 keeps the executive from
  // reporting it a second time, without the why.
  if (this->RequestProbe(request, inputVector, outputVector))
    return 1;
  if (vtkDataSet* output = vtkDataSet::GetData(outputVector))
    output->Initialize();
  this->Impl->LastPath.clear();
  return 1;
}

int vtkRayQueryProbeFilter::RequestProbe(
  vtkInformation* request, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  Internals& impl = *this->Impl;
  impl.KernelSeconds = impl.LocateSeconds = impl.InterpolationSeconds = impl.PreparationSeconds = 0;
  impl.Corrected = 0;
  impl.CorrectionSeconds = 0;
  impl.ResolvedMethod.clear();
  vtkDataSet* input = vtkDataSet::GetData(inputVector[0]);
  vtkDataSet* output = vtkDataSet::GetData(outputVector);
  vtkDataObject* sourceObject = inputVector[1]->GetInformationObject(0)->Get(vtkDataObject::DATA_OBJECT());
  if (!input || !output)
  {
    vtkErrorMacro(<< "no input or output data set");
    return 0;
  }

  vtkUnstructuredGrid* grid = nullptr;
  if (vtkCompositeDataSet::SafeDownCast(sourceObject))
  {
    grid = this->MergedSource(sourceObject);
    if (!grid)
    {
      vtkErrorMacro(<< "the composite source holds no data set with cells");
      impl.LastPath.clear();
      return 0;
    }
  }
  else
  {
    grid = vtkUnstructuredGrid::SafeDownCast(sourceObject);
    if (!grid)
      return this->FallBack(
        sourceObject ? "the source is not an unstructured grid" : "no source", request, inputVector, outputVector);
  }
  if (this->SnapToCellWithClosestPoint)
    return this->FallBack("SnapToCellWithClosestPoint", request, inputVector, outputVector);

  // Cells the kernels cannot take: vtkProbeFilter's path, with a warning (unsupported 3D types) or
  // without (a grid with no 3D cell is a surface or line probe, which is vtkProbeFilter's business).
  {
    vtkUnsignedCharArray* types = grid->GetDistinctCellTypesArray();
    bool any3D = false;
    std::string unsupported, higher;
    for (vtkIdType i = 0; types && i < types->GetNumberOfTuples(); ++i)
    {
      const int type = types->GetValue(i);
      if (higherOrder(type))
        higher += std::string(higher.empty() ? "" : ", ") + vtkCellTypes::GetClassNameFromTypeId(type);
      if (linearType(type) != Linear::None || (decomposedType(type) && grid->GetMaxCellSize() <= kMaxCorners))
        any3D = true;
      else if (vtkCellTypes::GetDimension(type) == 3 || type == VTK_POLYHEDRON)
        unsupported += std::string(unsupported.empty() ? "" : ", ") + vtkCellTypes::GetClassNameFromTypeId(type);
    }
    if (!unsupported.empty())
    {
      vtkWarningMacro(<< "the source has cells the ray-query kernels cannot take (" << unsupported
                      << "): probing with vtkProbeFilter's CPU path");
      return this->FallBack("unsupported cells", request, inputVector, outputVector);
    }
    if (!any3D)
      return this->FallBack("no 3D cells", request, inputVector, outputVector);
    if (!higher.empty())
    {
      vtkWarningMacro(<< "the source has higher-order cells (" << higher
                      << "), which the ray-query kernels take by their corners: probing with vtkProbeFilter's CPU path");
      return this->FallBack("higher-order cells", request, inputVector, outputVector);
    }
  }
  std::string method = this->Method ? this->Method : "auto";
  const bool onHost = method == "host" || method == "reference";
  if (method == "auto" && impl.Locator->GetInternals().AutoRunsHost())
    method = "host"; // the locator's rule: no Vulkan device, or only a CPU one
  else if (!onHost && !*impl.Locator->GetDeviceDescription())
  {
    vtkWarningMacro(<< "no usable Vulkan device (" << impl.Locator->GetLastError()
                    << "): probing with vtkProbeFilter's CPU path");
    return this->FallBack("no Vulkan device", request, inputVector, outputVector);
  }
  impl.LocatorMethod = method;

  impl.LastPath = method == "host" || onHost ? "host" : "ray-query";
  output->CopyStructure(input);
  if (this->CategoricalData == 1 && !this->CheckCategorical(grid, output))
    return 1;
  if (!this->ProbeWithRayQueries(input, grid, output))
    return 0;
  this->PassAttributeData(input, grid, output);
  return 1;
}

bool vtkRayQueryProbeFilter::CheckCategorical(vtkDataSet* source, vtkDataSet* output)
{
  // As vtkProbeFilter: nearest-neighbour "interpolation" of one-component scalars.
  if (!source->GetPointData()->GetScalars())
  {
    vtkErrorMacro(<< "No input scalars!");
    return false;
  }
  if (source->GetPointData()->GetScalars()->GetNumberOfComponents() != 1)
  {
    vtkErrorMacro(<< "Source scalars have more than one component! Cannot categorize!");
    return false;
  }
  output->GetPointData()->SetCopyAttribute(vtkDataSetAttributes::SCALARS, 2, vtkDataSetAttributes::INTERPOLATE);
  return true;
}

bool vtkRayQueryProbeFilter::ProbeWithRayQueries(vtkDataSet* input, vtkUnstructuredGrid* source, vtkDataSet* output)
{
  Internals& impl = *this->Impl;
  vtkRayQueryLocator* locator = impl.Locator;
  const vtkIdType n = input->GetNumberOfPoints();

  // The output arrays exactly as vtkProbeFilter allocates them (its field lists), sized, not filled.
  this->BuildFieldList(source);
  impl.FastInitialize = true;
  this->InitializeForProbing(input, output);
  impl.FastInitialize = false;
  vtkPointData* outPD = output->GetPointData();
  char* mask = this->MaskPoints->GetPointer(0);
  vtkSmartPointer<vtkIdTypeArray> cellIdArray;
  if (this->ComputeCellIds)
  {
    cellIdArray = vtkSmartPointer<vtkIdTypeArray>::New();
    cellIdArray->SetName(this->CellIdArrayName ? this->CellIdArrayName : "vtkCellId");
    cellIdArray->SetNumberOfTuples(n);
    outPD->AddArray(cellIdArray);
  }

  // Locate every point: cell ids and parametric coordinates, in batches (progress, abort).
  if (impl.Scratch.Cells.capacity() > 2 * static_cast<std::size_t>(n) + 65536)
    impl.Scratch = {}; // far fewer points than last time: give the scratch back
  std::vector<std::int64_t>& cells = impl.Scratch.Cells; // (the host's type; VTK ids fit it)
  std::vector<double>& pcoords = impl.Scratch.Pcoords;
  // Sized, not filled (a fill is 32 bytes a point, on one thread): every located point's answer is written
  // below, and the points left unlocated (no overlap, an abort) get cell -1 there.
  cells.resize(static_cast<std::size_t>(n));
  pcoords.resize(3 * static_cast<std::size_t>(n));
  vtkBoundingBox sourceBox(source->GetBounds()), inputBox(input->GetBounds());
  const double* xyz = nullptr; // the points as contiguous doubles: the input's own buffer, else converted
  std::vector<double> converted;
  // Queries go along the Morton curve, in buckets of about eight points (Kernels/Morton.h,
  // mortonBucketOrder: one scatter where a full radix sort took two; 1 M points in 9 to 15 ms against
  // 13 to 20 alone). Neighbouring invocations of a kernel (lanes of one SIMD group on lavapipe, of one
  // warp on a GPU) then walk the same part of the BVH or meet the same faces, the host's walks start near
  // the last point's cell, and the interpolation reads the source's cells and points in a coherent order.
  // `cells` and `pcoords` are in query order; query k is input point order[k] (the identity when `order`
  // is empty).
  std::vector<std::uint32_t>& order = impl.Scratch.Order;
  std::vector<double>& sortedXyz = impl.Scratch.SortedXyz;
  bool sortedQueries = false; // order and sortedXyz hold this run's sort (else stale scratch, unread)
  const double* queries = nullptr;
  if (n > 0 && sourceBox.Intersects(inputBox))
  {
    const Clock::time_point start = Clock::now();
    locator->SetDataSet(source);
    locator->SetMethod(impl.LocatorMethod.c_str());
    auto* pointSet = vtkPointSet::SafeDownCast(input);
    auto* doubles = pointSet && pointSet->GetPoints()
      ? vtkAOSDataArrayTemplate<double>::FastDownCast(pointSet->GetPoints()->GetData())
      : nullptr;
    if (doubles && doubles->GetNumberOfComponents() == 3)
      xyz = doubles->GetPointer(0);
    else
    {
      converted.resize(3 * static_cast<std::size_t>(n));
      double first[3];
      input->GetPoint(0, first); // vtkDataSet::GetPoint is thread safe after a first call
      parallelScope([&]() {
        vtkSMPTools::For(0, n, [&](vtkIdType b, vtkIdType e) {
          for (vtkIdType i = b; i < e; ++i)
            input->GetPoint(i, converted.data() + 3 * i);
        });
      });
      xyz = converted.data();
    }

    // Preparation (conversion, scene, the method's structures and kernel), timed apart from the queries.
    impl.ProgressBase = 0.0;
    impl.ProgressScale = 0.2;
    this->UpdateProgress(0.0);
    vtkNew<vtkPoints> one;
    one->SetDataTypeToDouble();
    one->InsertNextPoint(xyz);
    vtkNew<vtkIdTypeArray> batchCells;
    vtkNew<vtkDoubleArray> batchPcoords;
    if (!locator->FindCellsAndParametricCoordinates(one, batchCells, batchPcoords))
    {
      vtkErrorMacro(<< "point location failed: " << locator->GetLastError());
      return false;
    }
    impl.PreparationSeconds = secondsSince(start);
    impl.ResolvedMethod = locator->GetResolvedMethod();

    const Clock::time_point locateStart = Clock::now();
    queries = xyz;
    if (this->SortPoints && n >= 2 * kBlock && n <= vtkIdType(std::numeric_limits<std::uint32_t>::max()))
    {
      double lo[3], hi[3], scale[3];
      inputBox.GetMinPoint(lo);
      inputBox.GetMaxPoint(hi);
      for (int a = 0; a < 3; ++a)
        scale[a] = hi[a] > lo[a] ? 1.0 / (hi[a] - lo[a]) : 0.0;
      order.resize(static_cast<std::size_t>(n));
      sortedXyz.resize(3 * static_cast<std::size_t>(n));
      parallelScope([&]() { // (inside it the SMP thread count is that of the threaded backend)
        rqv::mortonBucketOrder(xyz, std::size_t(n), lo, scale, rqv::mortonBucketBits(std::size_t(n)), order.data(), sortedXyz.data(),
          impl.Scratch.Buckets, impl.Scratch.BucketCounts,
          static_cast<unsigned>(std::max(1, vtkSMPTools::GetEstimatedNumberOfThreads())));
      });
      queries = sortedXyz.data();
      sortedQueries = true;
    }
    const vtkIdType batch = std::max<vtkIdType>(1, this->BatchSize);
    // A source without point arrays is probed by cells alone: the host then needs no parametric
    // coordinates (and a hex or wedge mostly no Newton solve); the weights below stay unused.
    const bool interpolates = source->GetPointData()->GetNumberOfArrays() > 0;
    for (vtkIdType first = 0; first < n; first += batch)
    {
      this->UpdateProgress(0.2 + 0.7 * double(first) / double(n));
      if (this->GetAbortExecute())
      {
        std::fill(cells.begin() + first, cells.end(), -1); // the rest stays outside (zeros, mask 0)
        break;
      }
      const vtkIdType count = std::min(batch, n - first);
      if (impl.LocatorMethod == "host")
      {
        // The host locator without the locator's copy of the points, and no second sort where they are sorted.
        // Its answers are mesh cells, written in place; they become VTK ids in parallel where the two differ.
        auto& internals = locator->GetInternals();
        std::int64_t* found = cells.data() + first;
        internals.HostQuery(queries + 3 * first, std::size_t(count), found,
          interpolates ? pcoords.data() + 3 * first : nullptr, nullptr, sortedQueries);
        if (!interpolates) // no parametric coordinates asked for (nor used: no point arrays)
          std::fill_n(pcoords.data() + 3 * first, 3 * count, 0.0);
        impl.KernelSeconds += internals.HostSeconds;
        if (!internals.IdentityCells)
          parallelScope([&]() {
            vtkSMPTools::For(0, count, [&](vtkIdType b, vtkIdType e) {
              for (vtkIdType i = b; i < e; ++i)
                found[i] = internals.VTKCell(found[i]);
            });
          });
        continue;
      }
      vtkNew<vtkDoubleArray> slice;
      slice->SetNumberOfComponents(3);
      slice->SetArray(const_cast<double*>(queries) + 3 * first, 3 * count, 1); // read only, not owned
      vtkNew<vtkPoints> points;
      points->SetData(slice);
      if (!locator->FindCellsAndParametricCoordinates(points, batchCells, batchPcoords))
      {
        vtkErrorMacro(<< "point location failed: " << locator->GetLastError());
        return false;
      }
      impl.KernelSeconds += locator->GetLastKernelSeconds();
      impl.Corrected += locator->GetLastCorrectedCount();
      impl.CorrectionSeconds += locator->GetLastCorrectionSeconds();
      std::copy_n(batchCells->GetPointer(0), count, cells.data() + first);
      std::copy_n(batchPcoords->GetPointer(0), 3 * count, pcoords.data() + 3 * first);
    }
    impl.LocateSeconds = secondsSince(locateStart);
  }
  else
    std::fill(cells.begin(), cells.end(), -1); // nothing to locate: every point outside
  if (queries)
    preferVisibleCells(source, queries, cells.data(), pcoords.data(), n);
  this->UpdateProgress(0.9);

  // Interpolate: the (source, output) array pairs vtkProbeFilter would fill, as typed jobs.
  const Clock::time_point interpolationStart = Clock::now();
  vtkPointData* sourcePD = source->GetPointData();
  vtkCellData* sourceCD = source->GetCellData();
  std::vector<std::unique_ptr<Job>> jobs;
  std::vector<std::pair<vtkAbstractArray*, vtkAbstractArray*>> slowPoint, slowCell; // (from, to)
  std::vector<vtkAbstractArray*> handled;
  this->PointList->TransformData(0, sourcePD, outPD, [&](vtkAbstractArray* from, vtkAbstractArray* to) {
    handled.push_back(to);
    bool nearest = false;
    const int attribute = sourcePD->IsArrayAnAttribute(indexOf(sourcePD, from));
    if (attribute >= 0 && outPD->GetCopyAttribute(attribute, vtkDataSetAttributes::INTERPOLATE) == 2)
      nearest = true;
    MakeJob make{ to, false, nearest, nullptr };
    auto* fromData = vtkDataArray::SafeDownCast(from);
    if (fromData && vtkArrayDispatch::Dispatch::Execute(fromData, make) && make.Result)
      jobs.push_back(std::move(make.Result));
    else
      slowPoint.emplace_back(from, to);
  });
  // The rest of the output's arrays (but the mask and the cell ids) are the source's cell arrays that
  // vtkProbeFilter added by name.
  for (int i = 0; i < outPD->GetNumberOfArrays(); ++i)
  {
    vtkAbstractArray* to = outPD->GetAbstractArray(i);
    if (to == this->MaskPoints || to == cellIdArray.GetPointer() ||
      std::find(handled.begin(), handled.end(), to) != handled.end())
      continue;
    vtkDataArray* from = to->GetName() ? sourceCD->GetArray(to->GetName()) : nullptr;
    if (!from)
    {
      if (auto* da = vtkDataArray::SafeDownCast(to))
        da->Fill(0);
      continue;
    }
    MakeJob make{ to, true, false, nullptr };
    if (vtkArrayDispatch::Dispatch::Execute(from, make) && make.Result)
      jobs.push_back(std::move(make.Result));
    else
      slowCell.emplace_back(from, to);
  }
  for (auto& pair : slowPoint)
    if (auto* da = vtkDataArray::SafeDownCast(pair.second))
      da->Fill(0);
  for (auto& pair : slowCell)
    if (auto* da = vtkDataArray::SafeDownCast(pair.second))
      da->Fill(0);

  // The host methods' parametric coordinates are the double-precision solve itself, and so are the
  // kernels' once the locator has checked them: nothing to refine then.
  const CellAccess access(source, this->RefineParametricCoordinates != 0 && impl.LastPath != "host" &&
      !locator->GetInternals().Correct);
  vtkIdType* cellIdOut = cellIdArray ? cellIdArray->GetPointer(0) : nullptr;
  const vtkIdType nCells = source->GetNumberOfCells();
  // Hints ahead of the reads at random: the offset first, then (once it has come) what it points to.
  constexpr vtkIdType kAheadOffset = 16, kAheadCorners = 8; // 32/16 and 48/24 were level
  auto located = [&](vtkIdType k) { return k < n && cells[std::size_t(k)] >= 0 && cells[std::size_t(k)] < nCells; };
  parallelScope([&]() {
    vtkSMPTools::For(0, n, 4 * kBlock, [&](vtkIdType begin, vtkIdType end) {
      Block b;
      for (vtkIdType first = begin; first < end; first += kBlock)
      {
        b.Count = std::min(kBlock, end - first);
        for (vtkIdType i = 0; i < b.Count; ++i)
        {
          const vtkIdType k = first + i;
          if (located(k + kAheadOffset))
            access.PrefetchOffset(cells[std::size_t(k + kAheadOffset)]);
          if (located(k + kAheadCorners))
            access.PrefetchCorners(cells[std::size_t(k + kAheadCorners)]);
          const vtkIdType p = sortedQueries ? vtkIdType(order[std::size_t(k)]) : k;
          vtkIdType cell = vtkIdType(cells[std::size_t(k)]);
          int corners = 0;
          if (cell >= 0 && cell < nCells)
            corners = access.Corners(cell, queries + 3 * k, pcoords.data() + 3 * k, b.Ids + i * kMaxCorners,
              b.Weights + i * kMaxCorners);
          if (corners == 0)
            cell = -1;
          b.To[i] = p;
          b.Cell[i] = cell;
          b.Corners[i] = corners;
          mask[p] = corners > 0 ? 1 : 0;
          if (cellIdOut)
            cellIdOut[p] = cell;
        }
        for (auto& job : jobs)
          job->Run(b);
      }
    });
  });

  // Arrays no typed job handles (bit, string and variant arrays, ...): vtkProbeFilter's own calls, in order.
  if (!slowPoint.empty() || !slowCell.empty())
  {
    vtkNew<vtkIdList> ids;
    ids->SetNumberOfIds(kMaxCorners);
    double w[kMaxCorners];
    vtkIdType corner[kMaxCorners];
    std::vector<vtkIdType> queryOf(sortedQueries ? static_cast<std::size_t>(n) : 0); // input point -> query
    for (std::size_t k = 0; k < queryOf.size(); ++k)
      queryOf[std::size_t(order[k])] = static_cast<vtkIdType>(k);
    for (vtkIdType p = 0; p < n; ++p)
    {
      if (!mask[p])
        continue;
      const vtkIdType k = queryOf.empty() ? p : queryOf[std::size_t(p)];
      const vtkIdType cell = vtkIdType(cells[std::size_t(k)]);
      // (pcoords were refined in place by the parallel pass: refining again changes nothing.)
      const int corners = access.Corners(cell, queries + 3 * k, pcoords.data() + 3 * k, corner, w);
      ids->SetNumberOfIds(corners);
      for (int k = 0; k < corners; ++k)
        ids->SetId(k, corner[k]);
      for (auto& pair : slowPoint)
      {
        const int attribute = sourcePD->IsArrayAnAttribute(indexOf(sourcePD, pair.first));
        if (attribute >= 0 && outPD->GetCopyAttribute(attribute, vtkDataSetAttributes::INTERPOLATE) == 2)
          pair.second->InsertTuple(p, nearestCorner(corner, w, corners), pair.first);
        else
          pair.second->InterpolateTuple(p, ids, pair.first, w);
      }
      for (auto& pair : slowCell)
        pair.second->InsertTuple(p, cell, pair.first);
    }
  }
  this->MaskPoints->Modified();
  impl.InterpolationSeconds = secondsSince(interpolationStart);
  this->UpdateProgress(1.0);
  return true;
}

const char* vtkRayQueryProbeFilter::GetResolvedMethod()
{
  return this->Impl->ResolvedMethod.c_str();
}

vtkIdType vtkRayQueryProbeFilter::GetLastCorrectedCount()
{
  return this->Impl->Corrected;
}

double vtkRayQueryProbeFilter::GetLastCorrectionSeconds()
{
  return this->Impl->CorrectionSeconds;
}

double vtkRayQueryProbeFilter::GetLastKernelSeconds()
{
  return this->Impl->KernelSeconds;
}

double vtkRayQueryProbeFilter::GetLastLocateSeconds()
{
  return this->Impl->LocateSeconds;
}

double vtkRayQueryProbeFilter::GetLastInterpolationSeconds()
{
  return this->Impl->InterpolationSeconds;
}

double vtkRayQueryProbeFilter::GetLastPreparationSeconds()
{
  return this->Impl->PreparationSeconds;
}

const char* vtkRayQueryProbeFilter::GetLastPath()
{
  return this->Impl->LastPath.c_str();
}

vtkRayQueryLocator* vtkRayQueryProbeFilter::GetLocator()
{
  return this->Impl->Locator;
}

void vtkRayQueryProbeFilter::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "Method: " << (this->Method ? this->Method : "(none)") << "\n";
  os << indent << "ResolvedMethod: " << this->GetResolvedMethod() << "\n";
  os << indent << "ComputeCellIds: " << (this->ComputeCellIds ? "On" : "Off") << "\n";
  os << indent << "CellIdArrayName: " << (this->CellIdArrayName ? this->CellIdArrayName : "(none)") << "\n";
  os << indent << "RefineParametricCoordinates: " << (this->RefineParametricCoordinates ? "On" : "Off") << "\n";
  os << indent << "SortPoints: " << (this->SortPoints ? "On" : "Off") << "\n";
  os << indent << "BatchSize: " << this->BatchSize << "\n";
  os << indent << "LastPath: " << this->Impl->LastPath << "\n";
  os << indent << "LastKernelSeconds: " << this->Impl->KernelSeconds << "\n";
  os << indent << "LastLocateSeconds: " << this->Impl->LocateSeconds << "\n";
  os << indent << "LastInterpolationSeconds: " << this->Impl->InterpolationSeconds << "\n";
  os << indent << "LastPreparationSeconds: " << this->Impl->PreparationSeconds << "\n";
}

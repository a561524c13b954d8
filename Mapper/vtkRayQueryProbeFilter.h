/**
 * @class vtkRayQueryProbeFilter
 * @brief A drop-in vtkProbeFilter that locates the probe points with Vulkan ray queries.
 *
 * Same interface and output as vtkProbeFilter: the input (port 0, any vtkDataSet) gives the points to
 * probe and the structure of the output; the source (port 1) is the vtkUnstructuredGrid probed into. The
 * output carries every point array of the source interpolated at the input's points, every cell array
 * of the source taken from the cell that holds the point, the valid-point mask
 * (ValidPointMaskArrayName, default "vtkValidPointMask") and, with ComputeCellIds on, the id of that
 * cell (CellIdArrayName, default "vtkCellId", -1 outside). Arrays have the names, types and component
 * counts vtkProbeFilter gives them (it allocates them: this class reuses its field lists), integer
 * arrays are rounded as vtkProbeFilter rounds them, points outside every cell get zeros, and every
 * setting of vtkProbeFilter (PassPointArrays, PassCellArrays, PassFieldArrays, SpatialMatch,
 * CategoricalData, ...) keeps its meaning.
 *
 * How: all points are located in batched calls of a vtkRayQueryLocator (cell id and parametric
 * coordinates once per point, by the method set with SetMethod: "auto" (default), the ray-query kernels
 * "bvh", "rt-bvh", "rep-faces", "shared-faces", "shared-bilinear-faces", "host" (exact point location in
 * double on the host's own threads, walking from point to point across shared faces: Kernels/host) or
 * the CPU "reference"). "auto" is "host" where the only Vulkan device is a CPU (lavapipe, whose ray
 * queries are slower than plain C++) or there is none, and the locator's own choice of ray-query method
 * on a GPU; GetResolvedMethod() says which ran. Then the host computes
 * the weights with VTK's linear shape functions and interpolates every array, typed and in parallel by
 * vtkSMPTools with the process's backend, as VTK's own filters (VTK_SMP_BACKEND_IN_USE=STDThread where the
 * default is "Sequential", as in Debian's ParaView; the point location runs on the host's threads either
 * way). The locator's preparation (faces,
 * BVHs, acceleration structures) is kept until the source grid changes.
 *
 * Memory: between runs the filter keeps its per-point scratch (about 64 bytes a point: cell ids, parametric
 * coordinates, the Morton order and the sorted points), so probing again pays no fresh pages (at 1 M points
 * they cost more than the sort); a run on far fewer points, or deleting the filter, gives it back.
 *
 * Differences from vtkProbeFilter, by design:
 * - Points are located exactly (no Tolerance): vtkProbeFilter also accepts points up to its tolerance
 *   outside a cell (about 1e-3 of the cell in parametric terms), so masks may differ within that distance
 *   of the boundary, and a point on a face shared by two cells may be given either cell.
 * - Quadratic and higher-order cells are located and interpolated by their linear corners (the kernels'
 *   cells); vtkProbeFilter uses their own shape functions.
 * - Only 3D cells are probed (2D, 1D and 0D cells of the source are ignored, with a warning).
 * - A composite source (e.g. the multiblock output of an Exodus reader) is merged into one grid
 *   (vtkAppendFilter, coincident points merged; only arrays present in every block survive), kept until
 *   the source changes. vtkProbeFilter itself rejects composite sources.
 * - Falls back to vtkProbeFilter's own (CPU) probing, and says so in GetLastPath(), when the source is a
 *   vtkDataSet but not a vtkUnstructuredGrid (image data, polydata, structured grids), when the grid holds
 *   cells the kernels cannot take (polyhedra, ...; with a warning), when a ray-query method was asked
 *   for and no Vulkan device is usable (with a warning; "auto" then runs "host"), and when
 *   SnapToCellWithClosestPoint is on.
 */
#ifndef vtkRayQueryProbeFilter_h
#define vtkRayQueryProbeFilter_h

#include "vtkProbeFilter.h"
#include "vtkRayQueryVolumeModule.h" // for export macro

#include <memory> // for std::unique_ptr

class vtkRayQueryLocator;
class vtkUnstructuredGrid;

class VTKRAYQUERYVOLUME_EXPORT vtkRayQueryProbeFilter : public vtkProbeFilter
{
public:
  static vtkRayQueryProbeFilter* New();
  vtkTypeMacro(vtkRayQueryProbeFilter, vtkProbeFilter);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  ///@{
  /** The point-location method (as vtkRayQueryLocator's), default "auto". */
  vtkSetStringMacro(Method);
  vtkGetStringMacro(Method);
  ///@}
  /** The method "auto" resolved to in the last run (empty before a run on the ray-query path). */
  const char* GetResolvedMethod();

  ///@{
  /**
   * Add the id of the source cell that holds each point (vtkIdType, -1 outside) to the output's point
   * data, named CellIdArrayName (default "vtkCellId"). Off by default; vtkProbeFilter has no such array.
   */
  vtkSetMacro(ComputeCellIds, vtkTypeBool);
  vtkGetMacro(ComputeCellIds, vtkTypeBool);
  vtkBooleanMacro(ComputeCellIds, vtkTypeBool);
  vtkSetStringMacro(CellIdArrayName);
  vtkGetStringMacro(CellIdArrayName);
  ///@}

  ///@{
  /**
   * Refine the kernels' parametric coordinates on the host (default on): the kernels locate points in
   * float, recentred on the mesh; one or two Newton steps in double, from there and with the source's own
   * point coordinates, give the coordinates of the double point, so values match vtkProbeFilter's to
   * double precision rather than to about 1e-7 of the cell's value range. The cell is the kernel's either
   * way. Off: the kernels' coordinates as they are (a little faster).
   */
  vtkSetMacro(RefineParametricCoordinates, vtkTypeBool);
  vtkGetMacro(RefineParametricCoordinates, vtkTypeBool);
  vtkBooleanMacro(RefineParametricCoordinates, vtkTypeBool);
  ///@}

  ///@{
  /**
   * Query the points along the Morton curve, in buckets of about eight points (default on; the output
   * keeps the input's order): neighbouring kernel invocations then take the same paths through the
   * acceleration structures, and the host's walks start near the last point's cell, which makes both
   * faster on random or scattered points. Off: the input's order.
   */
  vtkSetMacro(SortPoints, vtkTypeBool);
  vtkGetMacro(SortPoints, vtkTypeBool);
  vtkBooleanMacro(SortPoints, vtkTypeBool);
  ///@}

  ///@{
  /**
   * Points per kernel call (default 262144): the filter reports progress and honours AbortExecute
   * between batches.
   */
  vtkSetClampMacro(BatchSize, vtkIdType, 1024, VTK_ID_MAX);
  vtkGetMacro(BatchSize, vtkIdType);
  ///@}

  ///@{
  /**
   * Timings of the last run, in seconds: the query kernels alone (device work), the whole location
   * (kernels, transfers, point conversion), the host interpolation of every array, and the preparation
   * (grid conversion, scene, the method's structures and kernel; 0 when cached). All 0 after a run that
   * fell back to vtkProbeFilter.
   */
  double GetLastKernelSeconds();
  double GetLastLocateSeconds();
  double GetLastInterpolationSeconds();
  double GetLastPreparationSeconds();
  ///@}

  /**
   * Points of the last run whose ray-query answer the locator's double-precision check changed (located
   * again by "host": see vtkRayQueryLocator::GetLastCorrectedCount), and the seconds the check took.
   */
  vtkIdType GetLastCorrectedCount();
  double GetLastCorrectionSeconds();

  /**
   * How the last run probed: "ray-query" (a Vulkan kernel), "host" (methods "host" and "reference") or
   * "vtkProbeFilter (<why>)" for a fallback; empty before a run.
   */
  const char* GetLastPath();

  /** The locator the filter queries (device description, memory report, warnings). */
  vtkRayQueryLocator* GetLocator();

protected:
  vtkRayQueryProbeFilter();
  ~vtkRayQueryProbeFilter() override;

  int FillInputPortInformation(int port, vtkInformation* info) override;
  int RequestData(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  // RequestData without the clean-up of a failure (which leaves the output empty).
  int RequestProbe(vtkInformation*, vtkInformationVector**, vtkInformationVector*);
  void InitializeOutputArrays(vtkPointData* outPD, vtkIdType numPts) override;

  char* Method = nullptr;
  vtkTypeBool ComputeCellIds = 0;
  char* CellIdArrayName = nullptr;
  vtkTypeBool RefineParametricCoordinates = 1;
  vtkTypeBool SortPoints = 1;
  vtkIdType BatchSize = 262144;

private:
  vtkRayQueryProbeFilter(const vtkRayQueryProbeFilter&) = delete;
  void operator=(const vtkRayQueryProbeFilter&) = delete;

  struct Internals;
  std::unique_ptr<Internals> Impl;

  int FallBack(const char* why, vtkInformation*, vtkInformationVector**, vtkInformationVector*);
  bool ProbeWithRayQueries(vtkDataSet* input, vtkUnstructuredGrid* source, vtkDataSet* output);
  vtkUnstructuredGrid* MergedSource(vtkDataObject* composite);
  bool CheckCategorical(vtkDataSet* source, vtkDataSet* output);
};

#endif

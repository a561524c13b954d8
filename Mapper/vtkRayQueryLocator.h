/**
 * @class vtkRayQueryLocator
 * @brief Locates points in a vtkUnstructuredGrid with Vulkan ray queries (or a software BVH).
 *
 * The VTK face of the kernel library: give it an unstructured grid of tetrahedra, pyramids, wedges and
 * hexahedra (voxels and the corners of quadratic cells too), pick one of the five methods of Morrical et
 * al., "Accelerating Unstructured Mesh Point Location with RT Cores" (TVCG 2020), and ask, for many points
 * at once, which cell holds each (-1 outside), its parametric coordinates, or the value of a scalar array
 * there (-inf outside). Preparation (faces, BVHs, acceleration structures) runs once and is kept until the
 * grid, the scalar choice or the method changes; it fires vtkCommand::ProgressEvent.
 *
 * Methods: "bvh" (software BVH, runs on any Vulkan device), "rt-bvh", "rep-faces", "shared-faces",
 * "shared-bilinear-faces", and "auto" (see GetResolvedMethod()): the Vulkan kernels. Two run on the host
 * without Vulkan and only locate and sample (no rendering): "host" (exact, in double, on every thread,
 * each point walking from the previous one across shared faces; the probe filter's choice on CPU-only
 * machines) and "reference" (the tests' ground truth, one thread). "auto" runs "host" where the only Vulkan
 * device is a CPU (lavapipe: every ray-query method is slower there) and, with a warning (GetWarnings()),
 * where there is none; on a GPU it is "bvh" (the fastest measured there on queries, on every cell type).
 * The volume mapper's "auto" is always a ray-query method: "bvh", the fastest measured on frames on a CPU
 * and on a GPU.
 * GetWarnings() also says when a shared-face method asked for by name cannot be exact on the mesh (its
 * answers are still corrected: GetLastCorrectedCount()).
 * The device is lavapipe (CPU) unless RQV_DEVICE=gpu or auto is set; RQV_DISPATCH=query|pipeline forces
 * the dispatch path.
 *
 * It is a vtkAbstractCellLocator, so any VTK filter that takes a cell locator takes it (vtkProbeFilter's
 * SetCellLocatorPrototype, vtkResampleWithDataSet, vtkStreamTracer through vtkCellLocatorStrategy):
 * BuildLocator() prepares it (TryBuildLocator() says whether that worked), and FindCell answers one point
 * exactly in double on the host, whatever the method (a kernel launch for one point would cost more than
 * it saves); the batch calls below run the method. A data set that is not an unstructured grid is taken
 * as one (vtkAppendFilter: the same cells, in the same order). Ray and closest-point queries are not
 * offered: vtkAbstractCellLocator's defaults report that.
 */
#ifndef vtkRayQueryLocator_h
#define vtkRayQueryLocator_h

#include "vtkAbstractCellLocator.h"
#include "vtkRayQueryVolumeModule.h" // for export macro

#include <memory> // for std::unique_ptr

class vtkDataArray;
class vtkDoubleArray;
class vtkFloatArray;
class vtkGenericCell;
class vtkIdTypeArray;
class vtkPolyData;
class vtkPoints;
class vtkUnstructuredGrid;

class VTKRAYQUERYVOLUME_EXPORT vtkRayQueryLocator : public vtkAbstractCellLocator
{
public:
  static vtkRayQueryLocator* New();
  vtkAbstractTypeMacro(vtkRayQueryLocator, vtkAbstractCellLocator);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  /** The data set to locate in; another one makes the locator rebuild before its next query. */
  void SetDataSet(vtkDataSet* dataSet) override;

  ///@{
  /**
   * Method name, default "auto". NewInstance() keeps it and the scalar array's settings, so that a
   * prototype (vtkProbeFilter::SetCellLocatorPrototype, vtkFindCellStrategy) passes them on.
   */
  vtkSetStringMacro(Method);
  vtkGetStringMacro(Method);
  ///@}
  /** The method "auto" resolves to for the current grid and device (empty before a successful build). */
  const char* GetResolvedMethod();

  ///@{
  /**
   * The scalar array for SampleScalars: its name and association
   * (vtkDataObject::FIELD_ASSOCIATION_POINTS or FIELD_ASSOCIATION_CELLS). Without a name, the grid's
   * active point scalars, else its active cell scalars.
   */
  vtkSetStringMacro(ScalarArrayName);
  vtkGetStringMacro(ScalarArrayName);
  vtkSetMacro(ScalarAssociation, int);
  vtkGetMacro(ScalarAssociation, int);
  /** Component of a multi-component array; -1 (default) takes the magnitude. */
  vtkSetMacro(ScalarComponent, int);
  vtkGetMacro(ScalarComponent, int);
  ///@}

  ///@{
  /**
   * Prepares the method (conversion, structures, kernels; kept until the data set, its MTime or the method
   * changes). TryBuildLocator() returns 1 on success, 0 with GetLastError() set; BuildLocator() (VTK's)
   * reports a failure by vtkErrorMacro. Queries build as needed.
   */
  int TryBuildLocator();
  void BuildLocator() override;
  void ForceBuildLocator() override;
  void FreeSearchStructure() override;
  /** The data set's bounding box (the locator has no hierarchy of its own to show). */
  void GenerateRepresentation(int level, vtkPolyData* pd) override;
  ///@}

  /**
   * The cell holding x (-1: none), exactly, in double on the host (see the class comment), with VTK's
   * parametric coordinates and interpolation weights from the cell's own EvaluatePosition. tol2 is not
   * used: a point on a face, edge or vertex belongs to a cell; one outside every cell to none. Thread safe
   * once built.
   */
  vtkIdType FindCell(double x[3], double tol2, vtkGenericCell* cell, int& subId, double pcoords[3],
    double* weights) override;
  using vtkAbstractCellLocator::FindCell;

  /** Cell id (VTK's ids, -1 outside) of every point. Returns 1 on success. */
  int FindCells(vtkPoints* points, vtkIdTypeArray* cellIds);
  /** Cell ids and VTK parametric coordinates (3 components) of every point. */
  int FindCellsAndParametricCoordinates(vtkPoints* points, vtkIdTypeArray* cellIds, vtkDoubleArray* pcoords);
  /** The selected scalar at every point: interpolated, or the cell's value; -inf outside. */
  int SampleScalars(vtkPoints* points, vtkFloatArray* values);

  /** Why the last call failed (empty when it did not). */
  const char* GetLastError();
  /** Warnings of the last conversion (quadratic cells linearised, 2D cells ignored), one a line. */
  const char* GetWarnings();
  /**
   * Device memory the method reads and the peak while preparing it, with each buffer (empty before the
   * locator is built: these getters report the last build and build nothing).
   */
  const char* GetMemoryReport();
  vtkTypeUInt64 GetMemoryFinalBytes();
  vtkTypeUInt64 GetMemoryPeakBytes();
  /** What the kernel was specialised to (cell types, layout, output, Newton, bilinear test). */
  const char* GetSpecialisation(int output);
  /** "name (driver; Vulkan x.y.z), path" of the Vulkan device. */
  const char* GetDeviceDescription();
  /** Seconds spent in query kernels by the last query call. */
  double GetLastKernelSeconds();
  /**
   * The kernels answer in float, and the face methods approximate: each answer of FindCells,
   * FindCellsAndParametricCoordinates and SampleScalars is checked in double by the cell's own test, and
   * every point whose answer fails it (or that no cell took though it lies in the grid's box) is located
   * again by "host", so the answers are exact. How many answers the last call's check changed, and the
   * seconds the check took.
   */
  vtkIdType GetLastCorrectedCount();
  double GetLastCorrectionSeconds();

  /** Output kinds for GetSpecialisation. */
  enum
  {
    CELL_ID = 0,
    SCALAR = 1,
    PARAMETRIC = 2
  };

  /** The method names this build knows, comma separated. */
  static const char* GetMethodNames();

  /**
   * Makes `array` (point or cell data of the grid, by `association`: vtkDataObject's
   * FIELD_ASSOCIATION_POINTS or FIELD_ASSOCIATION_CELLS) the scalars of SampleScalars and of rendering,
   * converting and uploading it only when it changed. Builds the locator first. 1 on success.
   */
  int UpdateScalars(vtkDataArray* array, int association);

protected:
  vtkObjectBase* NewInstanceInternal() const override;
  vtkRayQueryLocator();
  ~vtkRayQueryLocator() override;

  // FindCells and FindCellsAndParametricCoordinates (pcoords null: cell ids only).
  int LocatePoints(vtkPoints* points, vtkIdTypeArray* cellIds, vtkDoubleArray* pcoords);

  // The data set as an unstructured grid: itself, or converted (kept until it changes); null for none.
  vtkUnstructuredGrid* Grid();

  char* Method = nullptr;
  char* ScalarArrayName = nullptr;
  int ScalarAssociation;
  int ScalarComponent = -1;

private:
  vtkRayQueryLocator(const vtkRayQueryLocator&) = delete;
  void operator=(const vtkRayQueryLocator&) = delete;

  // The module's mapper and probe filter share the locator's C++ core (the device, the kernel scene, the
  // host methods, the exact check: vtkRayQueryLocatorInternals.h); no one else reaches it.
  friend class vtkUnstructuredGridVolumeRayQueryMapper;
  friend class vtkRayQueryProbeFilter;
  struct Internals;
  Internals& GetInternals() { return *this->Impl; }

  std::unique_ptr<Internals> Impl;
};

#endif

/**
 * @class vtkRayQueryVolumeRepresentation
 * @brief ParaView's unstructured-grid volume representation, rendered by
 * vtkUnstructuredGridVolumeRayQueryMapper with the grid's own cells.
 *
 * The representation behind "Ray Query Volume" in ParaView's representation list (the plugin's proxy
 * RayQueryVolumeRepresentation, an Extension of UnstructuredGridRepresentation). Everything but the
 * data preparation is vtkUnstructuredGridVolumeRepresentation's: transfer functions, scalar choice,
 * LOD, and in parallel the view's redistribution of the data into sortable pieces and ordered
 * compositing (NEED_ORDERED_COMPOSITING, DATA_IS_REDISTRIBUTABLE | USE_DATA_FOR_LOAD_BALANCING,
 * uniquely assigned boundary cells); each rank ray-marches its piece and IceT blends the pieces in
 * visibility order.
 *
 * Why a subclass: vtkUnstructuredGridVolumeRepresentation prepares its data with a
 * vtkVolumeRepresentationPreprocessor (a protected member, with SetTetrahedraOnly(1) in the
 * constructor), which always pushes the grid through vtkDataSetTriangleFilter: in ParaView 5.11 the
 * preprocessor passes its TetrahedraOnly flag to the triangle filter only after running it, and that
 * flag only decides whether lower-dimensional cells survive anyway, so every hexahedron, wedge and
 * pyramid becomes 5 or 6, 3 or 2 tetrahedra whatever the flag says. ParaView's own unstructured volume
 * mappers (projected tetrahedra, Bunyk, Z-sweep) need that; ours takes mixed cells and is exact and
 * faster on them (a hexahedron is one trilinear cell, not five linear ones with a different field).
 * So while the ray-query mapper is the active one, RequestData prepares the data itself: the block
 * selection (the same BlockSelectors/Assembly properties), blocks merged into one grid, ghost cells
 * removed, and the cells passed on as they are. The result is placed where the superclass's view
 * requests read it (the preprocessor's output), so the superclass's delivery, redistribution and
 * compositing logic is used unchanged. With another mapper active, the superclass's path runs.
 *
 * The mapper is registered under the name "Ray Query" (AddVolumeMapper) and is the default active one.
 */
#ifndef vtkRayQueryVolumeRepresentation_h
#define vtkRayQueryVolumeRepresentation_h

#include "vtkNew.h"                                 // for vtkNew
#include "vtkRayQueryVolumeRepresentationModule.h" // for export macro
#include "vtkUnstructuredGridVolumeRepresentation.h"

class vtkExtractBlockUsingDataAssembly;
class vtkPiecewiseFunction;
class vtkUnstructuredGrid;
class vtkUnstructuredGridVolumeRayQueryMapper;

class VTKRAYQUERYVOLUMEREPRESENTATION_EXPORT vtkRayQueryVolumeRepresentation
  : public vtkUnstructuredGridVolumeRepresentation
{
public:
  static vtkRayQueryVolumeRepresentation* New();
  vtkTypeMacro(vtkRayQueryVolumeRepresentation, vtkUnstructuredGridVolumeRepresentation);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  /** The name the ray-query mapper is registered under (SelectMapper / SetActiveVolumeMapper). */
  static const char* GetRayQueryMapperName() { return "Ray Query"; }

  ///@{
  /**
   * Forwarded to the mapper: the point-location method ("auto", "bvh", "rt-bvh", "rep-faces",
   * "shared-faces", "shared-bilinear-faces") and the sample distance along rays (world units; zero or
   * less: half the mean cell size).
   */
  void SetMethod(const char* method);
  const char* GetMethod();
  void SetSampleDistance(double distance);
  double GetSampleDistance();
  ///@}

  /** Shading, forwarded to the volume property (which the mapper reads). */
  void SetShade(bool shade);

  ///@{
  /** Forwarded to the mapper: the blend mode (vtkVolumeMapper's values, composite to additive). */
  void SetBlendMode(int mode);
  int GetBlendMode();
  ///@}

  ///@{
  /**
   * Forwarded to the mapper: cropping to the box of CroppingRegionPlanes (xmin, xmax, ymin, ymax, zmin,
   * zmax in world coordinates), vtkVolumeMapper's subvolume.
   */
  void SetCropping(bool cropping);
  void SetCroppingRegionPlanes(double xmin, double xmax, double ymin, double ymax, double zmin, double zmax);
  ///@}

  ///@{
  /**
   * Gradient opacity, on the volume property (which the mapper reads): the attenuation times this
   * function of the gradient's magnitude (the mapper's argument: per mean cell size, over a quarter of
   * the scalar range). Off (the default): no gradient opacity, whatever the function.
   */
  void SetUseGradientOpacity(bool use);
  void SetGradientOpacityFunction(vtkPiecewiseFunction* function);
  ///@}

  ///@{
  /** Forwarded to the mapper: adaptive sampling's block size (1: off) and colour tolerance. */
  void SetAdaptiveBlockSize(int block);
  int GetAdaptiveBlockSize();
  void SetAdaptiveTolerance(double tolerance);
  double GetAdaptiveTolerance();
  ///@}

  ///@{
  /**
   * Block selection for composite input. These hide the superclass's (non-virtual) methods of the same
   * names, which configure its preprocessor; both are kept in step, so the selection holds for the
   * mixed-cell path and for the superclass's path alike.
   */
  void SetActiveAssembly(const char* name);
  void AddBlockSelector(const char* selector);
  void RemoveAllBlockSelectors();
  ///@}

  int ProcessViewRequest(vtkInformationRequestKey* request_type, vtkInformation* inInfo,
    vtkInformation* outInfo) override;

protected:
  vtkRayQueryVolumeRepresentation();
  ~vtkRayQueryVolumeRepresentation() override;

  int RequestData(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  void UpdateMapperParameters() override;

  /** Whether the ray-query mapper is the active one (the mixed-cell path). */
  bool UsingRayQueryMapper();
  /** The input as one unstructured grid with its cells as they are (empty when there is none). */
  bool PrepareMixedGrid(vtkDataObject* input, vtkUnstructuredGrid* output);
  /** The whole data set's bounds and mean cell size, over the ranks (collective: every rank calls it). */
  void MeasureWhole(vtkUnstructuredGrid* grid);

  vtkNew<vtkUnstructuredGridVolumeRayQueryMapper> RayQueryMapper;
  vtkNew<vtkExtractBlockUsingDataAssembly> BlockExtractor;
  // The whole data set over the ranks (RequestData): its bounds and mean cell size, for the mapper's
  // WholeBounds and WholeMeanCellSize in parallel.
  double WholeBounds[6] = { 0, -1, 0, -1, 0, -1 };
  double WholeMeanCellSize = 0;

private:
  vtkRayQueryVolumeRepresentation(const vtkRayQueryVolumeRepresentation&) = delete;
  void operator=(const vtkRayQueryVolumeRepresentation&) = delete;
};

#endif

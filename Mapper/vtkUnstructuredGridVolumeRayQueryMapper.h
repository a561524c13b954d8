/**
 * @class vtkUnstructuredGridVolumeRayQueryMapper
 * @brief Volume rendering of unstructured grids with mixed cells by Vulkan ray queries.
 *
 * A drop-in for vtkUnstructuredGridVolumeRayCastMapper or vtkProjectedTetrahedraMapper that takes
 * tetrahedra, pyramids, wedges and hexahedra as they are (no tetrahedralisation). One ray per pixel from
 * the active camera (perspective or parallel), colour and opacity from the vtkVolumeProperty (colour or
 * grey transfer function) in the opacity model of VTK's unstructured-grid mappers: the scalar opacity is
 * an attenuation per ScalarOpacityUnitDistance (values above 1 count), and a stretch of length L at
 * attenuation tau has opacity 1 - exp(-tau L). Samples at fixed steps; the stretch between two samples is
 * integrated with the scalar linear between them, and the stretches through the mesh's boundary from the
 * boundary itself, so the image has no sampling noise. Front-to-back compositing with early termination at
 * 99 % opacity, stopped at the depth the opaque geometry left in the depth buffer and cut by the mapper's
 * clipping planes (AddClippingPlane: the side each normal points to is kept, as VTK's mappers keep it). The image is composited into the render window
 * the way VTK's own unstructured volume mappers do it (vtkRayCastImageDisplayHelper).
 *
 * Sample points are located by one of the five methods of Morrical et al. (TVCG 2020): SetMethod("bvh" |
 * "rt-bvh" | "rep-faces" | "shared-faces" | "shared-bilinear-faces" | "auto"). With Coherent on (the
 * default) each sample first tries the previous sample's cell and walks to face neighbours, and a ray
 * outside the mesh finds its next entry with one ray against the boundary faces; only when that fails
 * does a sample cost a point query. The image is the same either way.
 *
 * The input is a vtkUnstructuredGrid or a composite dataset of them (the blocks of a multiblock, merged
 * into one grid; SetInputConnection or SetInputDataObject).
 *
 * Preprocessing (faces, BVHs, acceleration structures) is kept between renders and redone only when the
 * grid or the chosen array changes; it fires progress events.
 */
#ifndef vtkUnstructuredGridVolumeRayQueryMapper_h
#define vtkUnstructuredGridVolumeRayQueryMapper_h

#include "vtkRayQueryVolumeModule.h" // for export macro
#include "vtkUnstructuredGridVolumeMapper.h"

#include <memory> // for std::unique_ptr

class vtkDataSet;
class vtkRayCastImageDisplayHelper;
class vtkRayQueryLocator;
class vtkRenderer;
class vtkUnstructuredGrid;
class vtkVolume;

class VTKRAYQUERYVOLUME_EXPORT vtkUnstructuredGridVolumeRayQueryMapper : public vtkUnstructuredGridVolumeMapper
{
public:
  static vtkUnstructuredGridVolumeRayQueryMapper* New();
  vtkTypeMacro(vtkUnstructuredGridVolumeRayQueryMapper, vtkUnstructuredGridVolumeMapper);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  ///@{
  /** Point-location method, default "auto" (see GetResolvedMethod()). */
  vtkSetStringMacro(Method);
  vtkGetStringMacro(Method);
  ///@}
  /** The method actually used by the last render ("auto" resolved). */
  const char* GetResolvedMethod();

  ///@{
  /**
   * Distance between samples along a ray, in world units. Zero or less (the default): half the mean cell
   * size (the mean extent of the cells' bounding boxes).
   */
  vtkSetMacro(SampleDistance, double);
  vtkGetMacro(SampleDistance, double);
  ///@}
  /** The sample distance the last render used. */
  vtkGetMacro(EffectiveSampleDistance, double);

  ///@{
  /**
   * VTK's render-time budget, as vtkUnstructuredGridVolumeRayCastMapper defines it: one ray per
   * ImageSampleDistance x ImageSampleDistance pixels (default 1); with AutoAdjustSampleDistances on (the
   * default) each render sets ImageSampleDistance from the last render's time (its marching and drawing:
   * neither a first render's preparation nor one that compiled a kernel counts) and the volume's allocated
   * render time (vtkVolume::GetAllocatedRenderTime, which the render window's DesiredUpdateRate sets:
   * ParaView raises it while the mouse moves), times sqrt(last / (0.8 allocated)), kept within
   * [MinimumImageSampleDistance, MaximumImageSampleDistance] (defaults 1 and 10); and, as VTK's GPU and
   * fixed-point ray casters do, a render allocated less than a second samples at twice the sample distance
   * along the ray. A still render (the window's default rate) so gets the full-quality image, an
   * interactive one a coarser one in its budget.
   */
  vtkSetClampMacro(ImageSampleDistance, double, 0.1, 100.0);
  vtkGetMacro(ImageSampleDistance, double);
  vtkSetClampMacro(MinimumImageSampleDistance, double, 0.1, 100.0);
  vtkGetMacro(MinimumImageSampleDistance, double);
  vtkSetClampMacro(MaximumImageSampleDistance, double, 0.1, 100.0);
  vtkGetMacro(MaximumImageSampleDistance, double);
  vtkSetClampMacro(AutoAdjustSampleDistances, vtkTypeBool, 0, 1);
  vtkGetMacro(AutoAdjustSampleDistances, vtkTypeBool);
  vtkBooleanMacro(AutoAdjustSampleDistances, vtkTypeBool);
  ///@}

  ///@{
  /**
   * Adaptive sampling, coarse to fine: rays through the corners of blocks of AdaptiveBlockSize pixels
   * (rounded down to a power of two, at most an eighth of the image's shorter side) first; a block whose four corner colours differ by at most
   * AdaptiveTolerance (any premultiplied RGBA channel, 0 to 1) is filled by bilinear interpolation, any
   * other is split in four and its new corners traced, down to single pixels; a block is split too where
   * its corners disagree in the cell they meet first or in depth, or the mesh may show between corners that
   * miss it. Traced pixels are those of a full frame. The defaults, 16 and 0.1, are the fastest setting
   * measured whose image error stays below projected tetrahedra's on every scene of BENCHMARKS.md's frames
   * table; 1: every pixel traced, the full-quality image. A Region render
   * (a piece of a parallel image) traces every pixel: interpolated per piece, the pieces would not add up.
   */
  vtkSetClampMacro(AdaptiveBlockSize, int, 1, 64);
  vtkGetMacro(AdaptiveBlockSize, int);
  vtkSetClampMacro(AdaptiveTolerance, double, 0.0, 1.0);
  vtkGetMacro(AdaptiveTolerance, double);
  ///@}
  /** Rays the last render traced, over the image's pixels (1 without adaptive sampling). */
  double GetLastTracedFraction();

  ///@{
  /** Walk from cell to neighbour along each ray (default on); off locates every sample from scratch. */
  vtkSetMacro(Coherent, vtkTypeBool);
  vtkGetMacro(Coherent, vtkTypeBool);
  vtkBooleanMacro(Coherent, vtkTypeBool);
  ///@}

  ///@{
  /** Stop rays at the opaque geometry rendered before the volume (default on). */
  vtkSetMacro(IntermixIntersectingGeometry, vtkTypeBool);
  vtkGetMacro(IntermixIntersectingGeometry, vtkTypeBool);
  vtkBooleanMacro(IntermixIntersectingGeometry, vtkTypeBool);
  ///@}

  ///@{
  /**
   * Blend modes, with vtkVolumeMapper's values: beyond vtkUnstructuredGridVolumeMapper's composite and
   * maximum intensity, minimum and average intensity and additive. Maximum and minimum: the field's
   * extreme along the ray (exact where it is linear between samples and faces), in its colour and its
   * opacity; average: the opacity-weighted field, normalised over the array's range, averaged over the
   * length of the ray where it lies in AverageIPScalarRange; additive: its sum per SampleDistance, as
   * VTK's image mappers sum their samples. Average and additive are gray and opaque, as VTK's.
   */
  enum
  {
    MINIMUM_INTENSITY_BLEND = 2,
    AVERAGE_INTENSITY_BLEND = 3,
    ADDITIVE_BLEND = 4
  };
  void SetBlendModeToMinimumIntensity() { this->SetBlendMode(MINIMUM_INTENSITY_BLEND); }
  void SetBlendModeToAverageIntensity() { this->SetBlendMode(AVERAGE_INTENSITY_BLEND); }
  void SetBlendModeToAdditive() { this->SetBlendMode(ADDITIVE_BLEND); }
  vtkSetVector2Macro(AverageIPScalarRange, double);
  vtkGetVectorMacro(AverageIPScalarRange, double, 2);
  ///@}

  ///@{
  /**
   * Cropping, as vtkVolumeMapper's: with Cropping on, only the subvolume between CroppingRegionPlanes
   * (xmin, xmax, ymin, ymax, zmin, zmax, world coordinates) is drawn. Of CroppingRegionFlags, the
   * subvolume (VTK_CROP_SUBVOLUME, the default) is taken; other region sets are an error.
   */
  vtkSetClampMacro(Cropping, vtkTypeBool, 0, 1);
  vtkGetMacro(Cropping, vtkTypeBool);
  vtkBooleanMacro(Cropping, vtkTypeBool);
  vtkSetVector6Macro(CroppingRegionPlanes, double);
  vtkGetVectorMacro(CroppingRegionPlanes, double, 6);
  vtkSetMacro(CroppingRegionFlags, int);
  vtkGetMacro(CroppingRegionFlags, int);
  ///@}

  ///@{
  /**
   * The region of space this process renders in parallel (xmin, xmax, ymin, ymax, zmin, zmax; off by
   * default). ParaView's representation sets it to the rank's box of the view's ordered compositing, whose
   * piece then holds every cell that meets the box (boundary cells duplicated): each rank draws exactly its
   * box's stretch of every ray, so the images blended in the boxes' order are the serial image.
   */
  vtkSetMacro(UseRegion, vtkTypeBool);
  vtkGetMacro(UseRegion, vtkTypeBool);
  vtkBooleanMacro(UseRegion, vtkTypeBool);
  vtkSetVector6Macro(Region, double);
  vtkGetVectorMacro(Region, double, 6);
  ///@}

  ///@{
  /**
   * The whole data set when the input is one process's piece of it: with UseWholeBounds on, each ray's
   * samples are anchored where it enters WholeBounds (xmin, xmax, ymin, ymax, zmin, zmax) instead of the
   * piece's bounds, and a WholeMeanCellSize above 0 replaces the piece's mean cell size (the default
   * SampleDistance is half of it, and gradient opacity measures by it). The processes then sample where a
   * render of the whole data set does, and their images blend into its image. ParaView's representation
   * sets both in parallel (the sum and count of MeasureCellSizes over the ranks give the mean).
   */
  vtkSetMacro(UseWholeBounds, vtkTypeBool);
  vtkGetMacro(UseWholeBounds, vtkTypeBool);
  vtkBooleanMacro(UseWholeBounds, vtkTypeBool);
  vtkSetVector6Macro(WholeBounds, double);
  vtkGetVectorMacro(WholeBounds, double, 6);
  vtkSetMacro(WholeMeanCellSize, double);
  vtkGetMacro(WholeMeanCellSize, double);
  ///@}
  /**
   * The cell sizes the default SampleDistance is measured by: the sum of the largest side of the cells'
   * bounding boxes, over every cell or an even sample of about 100,000 (their number in `counted`).
   */
  static double MeasureCellSizes(vtkDataSet* data, vtkIdType& counted);

  /** How a multi-component array is rendered (vtkSmartVolumeMapper's values). */
  enum VectorModeType
  {
    DISABLED = -1, // as VTK's unstructured mappers: the components themselves (see SetVectorMode)
    MAGNITUDE = 0,
    COMPONENT = 1 // the VectorComponent'th component
  };
  ///@{
  /**
   * DISABLED (the default) renders a multi-component array as VTK's unstructured mappers do: with the
   * volume property's IndependentComponents on, each of up to four components through its own transfer
   * functions (GetRGBTransferFunction(c), GetScalarOpacity(c)), mixed as clouds of particles (the
   * attenuations add, the colours weighted by them); with it off, two components are gray and alpha and
   * four are RGBA themselves (alpha per ScalarOpacityUnitDistance). MAGNITUDE renders the magnitude,
   * COMPONENT one component, through transfer function 0. One-component arrays ignore it.
   */
  vtkSetClampMacro(VectorMode, int, DISABLED, COMPONENT);
  vtkGetMacro(VectorMode, int);
  vtkSetMacro(VectorComponent, int);
  vtkGetMacro(VectorComponent, int);
  ///@}

  ///@{
  /**
   * 0 (the default): every ray's samples sit at the same phase from where it enters the mesh's box, and
   * the image is noise-free. Another value jitters each pixel's first sample with that seed.
   */
  vtkSetMacro(JitterSeed, int);
  vtkGetMacro(JitterSeed, int);
  ///@}

  /** Seconds the last Render() took, all of it, and the ray marcher's own share. */
  double GetLastRenderTime() { return this->TimeToDraw; }
  double GetLastKernelSeconds();
  /** Device memory: the method's structures and the marcher's (walk table, boundary shell, frame). */
  const char* GetMemoryReport();
  /** The Vulkan device and dispatch path. */
  const char* GetDeviceDescription();
  /** Why the last render drew nothing (empty when it drew). */
  const char* GetLastError();
  /** Warnings of the grid's conversion (quadratic cells linearised, 2D cells ignored), one a line. */
  const char* GetWarnings();

  void Render(vtkRenderer* ren, vtkVolume* vol) override;
  /** The input's bounds; for a composite input (blocks), those of its merged grid. */
  double* GetBounds() override;
  void GetBounds(double bounds[6]) override { this->Superclass::GetBounds(bounds); }
  void ReleaseGraphicsResources(vtkWindow*) override;

protected:
  vtkUnstructuredGridVolumeRayQueryMapper();
  ~vtkUnstructuredGridVolumeRayQueryMapper() override;

  // A vtkUnstructuredGrid, or a composite dataset of them (vtkMultiBlockDataSet, as VTK's Exodus reader
  // gives, or vtkPartitionedDataSetCollection): its blocks are merged into one grid and rendered as one.
  int FillInputPortInformation(int port, vtkInformation* info) override;
  // The grid to render: the input itself, or its blocks merged (kept until they change).
  vtkUnstructuredGrid* InputGrid();

  char* Method = nullptr;
  double SampleDistance = 0.0;
  double EffectiveSampleDistance = 0.0;
  double ImageSampleDistance = 1.0;
  double MinimumImageSampleDistance = 1.0;
  double MaximumImageSampleDistance = 10.0;
  vtkTypeBool AutoAdjustSampleDistances = 1;
  int AdaptiveBlockSize = 16;
  double AdaptiveTolerance = 0.1;
  vtkTypeBool Coherent = 1;
  vtkTypeBool IntermixIntersectingGeometry = 1;
  int VectorMode = DISABLED;
  double AverageIPScalarRange[2] = { VTK_DOUBLE_MIN, VTK_DOUBLE_MAX };
  vtkTypeBool Cropping = 0;
  vtkTypeBool UseRegion = 0;
  double Region[6] = { 0, 1, 0, 1, 0, 1 };
  vtkTypeBool UseWholeBounds = 0;
  double WholeBounds[6] = { 0, 1, 0, 1, 0, 1 };
  double WholeMeanCellSize = 0;
  double CroppingRegionPlanes[6] = { 0, 1, 0, 1, 0, 1 };
  int CroppingRegionFlags = 0x0002000; // VTK_CROP_SUBVOLUME
  int VectorComponent = 0;
  int JitterSeed = 0;

private:
  vtkUnstructuredGridVolumeRayQueryMapper(const vtkUnstructuredGridVolumeRayQueryMapper&) = delete;
  void operator=(const vtkUnstructuredGridVolumeRayQueryMapper&) = delete;

  struct Internals;
  std::unique_ptr<Internals> Impl;
};

#endif

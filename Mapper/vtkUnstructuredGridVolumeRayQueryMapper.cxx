#include "vtkUnstructuredGridVolumeRayQueryMapper.h"
#include "vtkRayQueryImageDisplay.h"

#include "vtkRayQueryLocator.h"
#include "vtkRayQueryLocatorInternals.h"
#include "vtkRayQueryMeshConversion.h"
#include "Kernels/Stopwatch.h"

#include <vtkBoundingBox.h>
#include <vtkCallbackCommand.h>
#include <vtkCamera.h>
#include <vtkCellData.h>
#include <vtkColorTransferFunction.h>
#include <vtkCommand.h>
#include <vtkDataArray.h>
#include <vtkCompositeDataSet.h>
#include <vtkDataObject.h>
#include <vtkInformation.h>
#include <vtkLight.h>
#include <vtkLightCollection.h>
#include <vtkMath.h>
#include <vtkMatrix4x4.h>
#include <vtkNew.h>
#include <vtkObjectFactory.h>
#include <vtkOpenGLRenderWindow.h>
#include <vtkPiecewiseFunction.h>
#include <vtkPlane.h>
#include <vtkPlaneCollection.h>
#include <vtkPointData.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkTimeStamp.h>
#include <vtkUnstructuredGrid.h>
#include <vtkVolume.h>
#include <vtkVolumeProperty.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <utility>
#include <vector>

vtkStandardNewMacro(vtkUnstructuredGridVolumeRayQueryMapper);

struct vtkUnstructuredGridVolumeRayQueryMapper::Internals
{
  vtkNew<vtkRayQueryLocator> Locator;
  vtkRayQueryImageDisplay Display;
  rqv::Stopwatch Timer; // the whole render, for TimeToDraw
  std::vector<std::uint32_t> Image;
  std::vector<float> Depth;
  std::string LastError, MemoryText;
  vtkTimeStamp CellSizeTime; // MeanCellSize measured, after the locator's mesh was built
  double MeanCellSize = 0;
  double TracedFraction = 0;
  double WarnedSampleDistance = 0; // the SampleDistance last warned of as too fine (once per setting)
  vtkRayQueryCompositeMerge Merge; // a composite input as one grid
  // When the locator's mesh was found to have faces that cannot be shared: until the mesh is rebuilt it is
  // rendered by the plain marcher, without sharing them again every frame.
  vtkTimeStamp PlainTime;
  // The last render's time for each (renderer, volume), as VTK's ray caster keeps it for
  // AutoAdjustSampleDistances: the marching and drawing only (the preparation is paid once).
  std::map<std::pair<vtkRenderer*, vtkVolume*>, double> RenderTimes;
};

vtkUnstructuredGridVolumeRayQueryMapper::vtkUnstructuredGridVolumeRayQueryMapper()
  : Impl(new Internals)
{
  this->SetMethod("auto");
  // Preparation progress reaches observers of the mapper.
  vtkNew<vtkCallbackCommand> forward;
  forward->SetClientData(this);
  forward->SetCallback([](vtkObject*, unsigned long, void* client, void* data) {
    auto* self = static_cast<vtkUnstructuredGridVolumeRayQueryMapper*>(client);
    self->UpdateProgress(data ? *static_cast<double*>(data) : 0.0);
  });
  this->Impl->Locator->AddObserver(vtkCommand::ProgressEvent, forward);
  // The mapper reports its locator's errors itself, once (vtkErrorMacro prints only where nothing observes).
  vtkNew<vtkCallbackCommand> quiet;
  this->Impl->Locator->AddObserver(vtkCommand::ErrorEvent, quiet);
  this->Impl->Locator->GetInternals().Rendering = true; // "auto" picks a kernel: the marcher needs one
}

vtkUnstructuredGridVolumeRayQueryMapper::~vtkUnstructuredGridVolumeRayQueryMapper()
{
  this->SetMethod(nullptr);
}

const char* vtkUnstructuredGridVolumeRayQueryMapper::GetResolvedMethod()
{
  return this->Impl->Locator->GetResolvedMethod();
}

double vtkUnstructuredGridVolumeRayQueryMapper::MeasureCellSizes(vtkDataSet* data, vtkIdType& counted)
{
  counted = 0;
  if (!data)
    return 0;
  const vtkIdType n = data->GetNumberOfCells();
  const vtkIdType stride = std::max<vtkIdType>(1, n / 100000);
  double sum = 0;
  for (vtkIdType c = 0; c < n; c += stride)
  {
    double b[6];
    data->GetCellBounds(c, b);
    sum += std::max(std::max(b[1] - b[0], b[3] - b[2]), b[5] - b[4]);
    ++counted;
  }
  return sum;
}

double vtkUnstructuredGridVolumeRayQueryMapper::GetLastTracedFraction()
{
  return this->Impl->TracedFraction;
}

double vtkUnstructuredGridVolumeRayQueryMapper::GetLastKernelSeconds()
{
  return this->Impl->Locator->GetLastKernelSeconds();
}

const char* vtkUnstructuredGridVolumeRayQueryMapper::GetDeviceDescription()
{
  return this->Impl->Locator->GetDeviceDescription();
}

const char* vtkUnstructuredGridVolumeRayQueryMapper::GetLastError()
{
  return this->Impl->LastError.c_str();
}

const char* vtkUnstructuredGridVolumeRayQueryMapper::GetWarnings()
{
  return this->Impl->Locator->GetWarnings();
}

const char* vtkUnstructuredGridVolumeRayQueryMapper::GetMemoryReport()
{
  Internals& impl = *this->Impl;
  impl.MemoryText.clear();
  auto& locator = impl.Locator->GetInternals();
  if (!locator.Scene || !locator.HasResolvedMethod)
    return impl.MemoryText.c_str();
  try
  {
    impl.MemoryText = "method: " + locator.Scene->memory(locator.ResolvedMethod, rqv::Output::Scalar).describe() +
      "\nmarcher: " + locator.Scene->renderMemory().describe();
  }
  catch (const std::exception& e)
  {
    impl.LastError = e.what();
  }
  return impl.MemoryText.c_str();
}

int vtkUnstructuredGridVolumeRayQueryMapper::FillInputPortInformation(int port, vtkInformation* info)
{
  if (!this->Superclass::FillInputPortInformation(port, info))
    return 0;
  info->Append(vtkAlgorithm::INPUT_REQUIRED_DATA_TYPE(), "vtkCompositeDataSet");
  return 1;
}

vtkUnstructuredGrid* vtkUnstructuredGridVolumeRayQueryMapper::InputGrid()
{
  vtkDataObject* input = this->GetInputDataObject(0, 0);
  if (vtkCompositeDataSet::SafeDownCast(input))
    return this->Impl->Merge.Merge(input, true);
  return vtkUnstructuredGrid::SafeDownCast(input);
}

double* vtkUnstructuredGridVolumeRayQueryMapper::GetBounds()
{
  if (this->GetNumberOfInputConnections(0) > 0)
    this->Update();
  vtkUnstructuredGrid* grid = this->InputGrid();
  if (!grid)
  {
    vtkMath::UninitializeBounds(this->Bounds);
    return this->Bounds;
  }
  grid->GetBounds(this->Bounds);
  return this->Bounds;
}

void vtkUnstructuredGridVolumeRayQueryMapper::ReleaseGraphicsResources(vtkWindow* window)
{
  this->Impl->Display.ReleaseGraphicsResources(window);
}

namespace
{

struct Projection
{
  // NDC (x, y, z in [-1, 1]) to the data's coordinates less `shift` (the data's centre): the matrix
  // inverted maps points near the data, so that a mesh far from the origin (1e13 away) keeps its digits.
  vtkNew<vtkMatrix4x4> fromNdc;
  double shift[3] = { 0, 0, 0 };
  double centreDepth = 0; // the NDC depth of the data's centre, clamped to [-1, 1]
  // An NDC point in the data's coordinates less `shift`.
  void unproject(double x, double y, double z, double out[3]) const
  {
    const double in[4] = { x, y, z, 1.0 };
    double o[4];
    fromNdc->MultiplyPoint(in, o);
    for (int a = 0; a < 3; ++a)
      out[a] = o[a] / o[3];
  }
};

// Component c's transfer functions as one table over their joint range: colour, and the attenuation per
// data unit (worldPerData world units), appended to the request's. As in VTK's unstructured-grid mappers
// (projected tetrahedra, the ray integrators), the scalar opacity is an attenuation per
// ScalarOpacityUnitDistance, so values above 1 mean something and are not clamped.
void appendTransferTable(vtkVolumeProperty* property, int c, double worldPerData, rqv::RenderRequest& request)
{
  vtkPiecewiseFunction* opacity = property->GetScalarOpacity(c);
  vtkColorTransferFunction* colour = property->GetColorChannels(c) == 3 ? property->GetRGBTransferFunction(c) : nullptr;
  vtkPiecewiseFunction* gray = property->GetColorChannels(c) == 1 ? property->GetGrayTransferFunction(c) : nullptr;
  double range[2] = { 0, 1 };
  opacity->GetRange(range);
  double colourRange[2] = { range[0], range[1] };
  if (colour)
    colour->GetRange(colourRange);
  else if (gray)
    gray->GetRange(colourRange);
  const double lo = std::min(range[0], colourRange[0]), hi = std::max(range[1], colourRange[1]);
  // (in data lengths: the unit distance is a world length)
  const double unit =
    (property->GetScalarOpacityUnitDistance(c) > 0 ? property->GetScalarOpacityUnitDistance(c) : 1.0) / worldPerData;
  const int entries = 1024;
  for (int i = 0; i < entries; ++i)
  {
    const double v = hi > lo ? lo + (hi - lo) * i / (entries - 1) : lo;
    double rgb[3] = { 1, 1, 1 };
    if (colour)
      colour->GetColor(v, rgb);
    else if (gray)
      rgb[0] = rgb[1] = rgb[2] = gray->GetValue(v);
    const double a = std::max(0.0, opacity->GetValue(v));
    request.transfer.insert(request.transfer.end(), { static_cast<float>(rgb[0]), static_cast<float>(rgb[1]),
                                                      static_cast<float>(rgb[2]), static_cast<float>(a / unit) });
  }
  request.scalarMin[c] = lo;
  request.scalarMax[c] = hi > lo ? hi : lo + 1;
}

// The nearest depth (0 to 1) of the volume's bounds, where the image quad is drawn.
double minimumBoundsDepth(vtkRenderer* ren, vtkVolume* vol)
{
  double bounds[6];
  vol->GetBounds(bounds);
  ren->ComputeAspect();
  const double* aspect = ren->GetAspect();
  vtkCamera* cam = ren->GetActiveCamera();
  vtkNew<vtkMatrix4x4> m;
  m->DeepCopy(cam->GetCompositeProjectionTransformMatrix(aspect[0] / aspect[1], 0.0, 1.0));
  double depth = 1.0;
  for (int k = 0; k < 8; ++k)
  {
    const double p[4] = { bounds[k & 1], bounds[2 + ((k >> 1) & 1)], bounds[4 + ((k >> 2) & 1)], 1.0 };
    double q[4];
    m->MultiplyPoint(p, q);
    depth = std::min(depth, q[2] / q[3]);
  }
  return depth;
}

} // namespace

void vtkUnstructuredGridVolumeRayQueryMapper::Render(vtkRenderer* ren, vtkVolume* vol)
{
  Internals& impl = *this->Impl;
  impl.Timer.restart();
  impl.LastError.clear();
  auto fail = [&](const std::string& why) {
    impl.LastError = why;
    vtkErrorMacro(<< why);
  };
  vtkUnstructuredGrid* grid = this->InputGrid();
  if (!grid)
    return fail(vtkCompositeDataSet::SafeDownCast(this->GetInputDataObject(0, 0))
        ? "the composite input has no block with 3D cells"
        : "the input is not a vtkUnstructuredGrid or a composite dataset of them");
  if (grid->GetNumberOfCells() == 0)
    return fail("the unstructured grid is empty (no cells)");
  if (!vtkOpenGLRenderWindow::SafeDownCast(ren->GetRenderWindow()))
    return fail("the render window is not an OpenGL window: the mapper draws its image with OpenGL");
  int cellFlag = 0;
  vtkDataArray* scalars =
    this->GetScalars(grid, this->ScalarMode, this->ArrayAccessMode, this->ArrayId, this->ArrayName, cellFlag);
  if (!scalars)
    return fail(this->ArrayAccessMode == VTK_GET_ARRAY_BY_NAME && this->ArrayName && *this->ArrayName
        ? std::string("no ") + (this->ScalarMode == VTK_SCALAR_MODE_USE_CELL_FIELD_DATA ? "cell" : "point") +
          " array named " + this->ArrayName + " to render" +
          (vtkCompositeDataSet::SafeDownCast(this->GetInputDataObject(0, 0))
              ? " (a composite input is merged into one grid, which keeps the arrays that every block with 3D "
                "cells has)"
              : "")
        : std::string("no scalars to render (set them with SelectScalarArray and a ScalarMode)"));
  if (cellFlag == 2)
    return fail("field data cannot be volume rendered");
  // The settings a render computes with: a NaN or an infinity among them would make garbage of the image
  // (VTK's clamping setters let NaN through).
  {
    const std::pair<const char*, double> settings[] = { { "SampleDistance", this->SampleDistance },
      { "ImageSampleDistance", this->ImageSampleDistance },
      { "MinimumImageSampleDistance", this->MinimumImageSampleDistance },
      { "MaximumImageSampleDistance", this->MaximumImageSampleDistance },
      { "AdaptiveTolerance", this->AdaptiveTolerance }, { "WholeMeanCellSize", this->WholeMeanCellSize },
      { "AverageIPScalarRange[0]", this->AverageIPScalarRange[0] },
      { "AverageIPScalarRange[1]", this->AverageIPScalarRange[1] } };
    for (const auto& [name, value] : settings)
      if (!std::isfinite(value))
        return fail(std::string(name) + " is " + std::to_string(value) + ": it must be a finite number");
    for (int i = 0; this->UseWholeBounds && i < 6; ++i)
      if (!std::isfinite(this->WholeBounds[i]))
        return fail("WholeBounds[" + std::to_string(i) + "] is " + std::to_string(this->WholeBounds[i]) +
          ": it must be a finite number");
  }
  const std::string method = this->Method ? this->Method : "auto";
  if (!vtkRayQueryIsMethodName(method))
    return fail("unknown method '" + method +
      "'; the mapper's methods are auto, bvh, rt-bvh, rep-faces, shared-faces, shared-bilinear-faces");
  if (method == "host" || method == "reference")
    return fail("method \"" + method + "\" locates points on the host and cannot render: the marcher runs on "
      "the Vulkan device with auto, bvh, rt-bvh, rep-faces, shared-faces or shared-bilinear-faces");

  vtkRayQueryLocator* locator = impl.Locator;
  locator->SetDataSet(grid);
  locator->SetMethod(this->Method);
  // The components rendered: all of a multi-component array as VTK's mappers take them (VectorMode
  // DISABLED), or one value (the magnitude or a component).
  const int arrayComponents = scalars->GetNumberOfComponents();
  const bool dependent = !vol->GetProperty()->GetIndependentComponents();
  int renderedComponents = 1;
  if (arrayComponents > 1 && this->VectorMode == DISABLED)
  {
    if (dependent && arrayComponents != 2 && arrayComponents != 4)
      return fail("dependent components (IndependentComponents off) are gray and alpha or RGBA: array " +
        std::string(scalars->GetName() ? scalars->GetName() : "(unnamed)") + " has " +
        std::to_string(arrayComponents) + " components (VectorMode MAGNITUDE or COMPONENT renders one)");
    if (arrayComponents > 4)
      return fail("at most four independent components: array " +
        std::string(scalars->GetName() ? scalars->GetName() : "(unnamed)") + " has " +
        std::to_string(arrayComponents) + " (VectorMode MAGNITUDE or COMPONENT renders one)");
    renderedComponents = arrayComponents;
  }
  locator->SetScalarComponent(renderedComponents > 1 ? vtkRayQueryAllComponents
      : arrayComponents > 1 && this->VectorMode == COMPONENT ? this->VectorComponent
                                                             : -1);
  if (!locator->TryBuildLocator() ||
    !locator->UpdateScalars(
      scalars, cellFlag ? vtkDataObject::FIELD_ASSOCIATION_CELLS : vtkDataObject::FIELD_ASSOCIATION_POINTS))
    return fail(locator->GetLastError());
  auto& internals = locator->GetInternals();
  if (internals.OnHost()) // "auto" without a Vulkan device
    return fail("no usable Vulkan device (" + internals.DeviceError + "): the mapper renders with Vulkan only");

  // The rays are cast in the data's coordinates: the volume's matrix (Position, Orientation, Scale,
  // UserTransform) maps them to the world, so the unprojection goes through its inverse too.
  vtkMatrix4x4* toWorld = vol->GetMatrix();
  vtkNew<vtkMatrix4x4> toData;
  vtkMatrix4x4::Invert(toWorld, toData);
  // World lengths per data length (the cube root of the volume's scaling): the opacity's unit distance
  // and a SampleDistance the user sets are world lengths, the rays' steps data lengths.
  double linear[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      linear[i][j] = toWorld->GetElement(i, j);
  const double worldPerData = std::cbrt(std::abs(vtkMath::Determinant3x3(linear)));
  if (!(worldPerData > 0) || !std::isfinite(worldPerData))
    return fail("the volume's matrix is singular or not finite: it has no inverse to cast rays through");

  // Half the mean cell size by default: about two samples a cell.
  if (impl.CellSizeTime.GetMTime() < internals.MeshTime.GetMTime())
  {
    vtkIdType counted = 0;
    const double sum = MeasureCellSizes(grid, counted);
    impl.MeanCellSize = counted ? sum / counted : 1.0;
    impl.CellSizeTime.Modified();
  }
  const double meanCellSize = this->WholeMeanCellSize > 0 ? this->WholeMeanCellSize : impl.MeanCellSize;
  this->EffectiveSampleDistance = this->SampleDistance > 0 ? this->SampleDistance / worldPerData : 0.5 * meanCellSize;
  if (!(this->EffectiveSampleDistance > 0))
    return fail("the mesh's cells have no size (their points coincide, e.g. coordinates so large that their "
                "differences round away): nothing to render");
  {
    // A ray takes at most kSamplesPerDiagonal samples across the mesh's box: far finer steps would not
    // show and would hold the render (and ParaView) for hours.
    constexpr double kSamplesPerDiagonal = 10000;
    const double finest =
      vtkBoundingBox(this->UseWholeBounds ? this->WholeBounds : grid->GetBounds()).GetDiagonalLength() /
      kSamplesPerDiagonal;
    if (this->EffectiveSampleDistance < finest)
    {
      if (impl.WarnedSampleDistance != this->SampleDistance)
        vtkWarningMacro(<< "SampleDistance " << this->SampleDistance << " is finer than 1/" << kSamplesPerDiagonal
                        << " of the mesh's diagonal: rendered at " << finest);
      impl.WarnedSampleDistance = this->SampleDistance;
      this->EffectiveSampleDistance = finest;
    }
  }
  // VTK's GPU and fixed-point ray casters: an interactive render (allocated less than a second) samples at
  // twice the distance along the ray when the budget adjusts the sample distances.
  if (this->AutoAdjustSampleDistances && vol->GetAllocatedRenderTime() < 1.0)
    this->EffectiveSampleDistance *= 2;

  // VTK's budget rule (vtkUnstructuredGridVolumeRayCastMapper): the image sample distance from the last
  // render's time against the time the volume is allocated now, aimed a fifth under that time (VTK's aims at
  // it, so that every other frame runs over: frame times vary, and the window's own work comes on top).
  constexpr double kBudgetShare = 0.8;
  const double oldImageSampleDistance = this->ImageSampleDistance;
  const auto timeKey = std::make_pair(ren, vol);
  if (this->AutoAdjustSampleDistances)
  {
    const auto last = impl.RenderTimes.find(timeKey);
    const double oldTime = last == impl.RenderTimes.end() ? 0.0 : last->second;
    const double newTime = kBudgetShare * vol->GetAllocatedRenderTime();
    if (newTime > 0)
      this->ImageSampleDistance *= std::sqrt(oldTime / newTime);
    this->ImageSampleDistance =
      std::clamp(this->ImageSampleDistance, this->MinimumImageSampleDistance, std::max(this->MinimumImageSampleDistance, this->MaximumImageSampleDistance));
  }
  const rqv::Stopwatch marchTimer;

  // One ray per (image sample distance) pixel of the viewport, from the camera's inverse projection.
  int viewportWidth = 0, viewportHeight = 0;
  ren->GetTiledSize(&viewportWidth, &viewportHeight);
  const int width = std::max(1, static_cast<int>(viewportWidth / this->ImageSampleDistance));
  const int height = std::max(1, static_cast<int>(viewportHeight / this->ImageSampleDistance));
  ren->ComputeAspect();
  const double* aspect = ren->GetAspect();
  vtkCamera* cam = ren->GetActiveCamera();
  Projection projection;
  {
    // The camera moved by the data's centre in the world (wc = toWorld c), so that the matrix inverted
    // has no far translation: world = L (q + c) + t = L q + wc, for q the data's coordinates less c.
    double bounds[6];
    grid->GetBounds(bounds);
    double c[4] = { 0, 0, 0, 1 }, wc[4];
    for (int a = 0; a < 3; ++a)
      c[a] = projection.shift[a] = 0.5 * (bounds[2 * a] + bounds[2 * a + 1]);
    toWorld->MultiplyPoint(c, wc);
    vtkNew<vtkCamera> shifted;
    shifted->DeepCopy(cam);
    double position[3], focal[3];
    cam->GetPosition(position);
    cam->GetFocalPoint(focal);
    for (int a = 0; a < 3; ++a)
    {
      position[a] -= wc[a] / wc[3];
      focal[a] -= wc[a] / wc[3];
    }
    shifted->SetPosition(position);
    shifted->SetFocalPoint(focal);
    shifted->SetViewUp(cam->GetViewUp());
    vtkNew<vtkMatrix4x4> linearPart;
    linearPart->DeepCopy(toWorld);
    for (int a = 0; a < 3; ++a)
      linearPart->SetElement(a, 3, 0.0);
    vtkMatrix4x4::Multiply4x4(shifted->GetCompositeProjectionTransformMatrix(aspect[0] / aspect[1], -1.0, 1.0),
      linearPart, projection.fromNdc);
    const double centre[4] = { 0, 0, 0, 1 };
    double ndc[4];
    projection.fromNdc->MultiplyPoint(centre, ndc);
    projection.centreDepth = ndc[3] > 0 ? std::clamp(ndc[2] / ndc[3], -1.0, 1.0) : 0.0;
    projection.fromNdc->Invert();
  }
  // A world direction in the data's coordinates (unit length).
  auto directionToData = [&](double d[3]) {
    const double in[4] = { d[0], d[1], d[2], 0.0 };
    double out[4];
    toData->MultiplyPoint(in, out);
    std::copy_n(out, 3, d);
    vtkMath::Normalize(d);
  };

  rqv::RenderRequest request;
  request.width = static_cast<std::uint32_t>(width);
  request.height = static_cast<std::uint32_t>(height);
  const double x0 = 1.0 / width - 1.0, y0 = 1.0 / height - 1.0; // NDC of pixel (0, 0)'s centre
  request.parallel = cam->GetParallelProjection() != 0;
  // The pixels' plane: the near plane, where parallel rays start; in perspective (rays from the eye) the
  // plane through the data's centre, so that a mesh far from the origin loses no direction to the
  // rounding of pixel00 there. The steps between pixels are taken before the data's centre is added.
  const double plane = request.parallel ? -1.0 : projection.centreDepth;
  double p00[3], p10[3], p01[3];
  projection.unproject(x0, y0, plane, p00);
  projection.unproject(x0 + 2.0 / width, y0, plane, p10);
  projection.unproject(x0, y0 + 2.0 / height, plane, p01);
  for (int a = 0; a < 3; ++a)
  {
    request.pixel00[a] = p00[a] + projection.shift[a];
    request.pixelDx[a] = p10[a] - p00[a];
    request.pixelDy[a] = p01[a] - p00[a];
  }
  {
    double eye[4] = { 0, 0, 0, 1 };
    cam->GetPosition(eye);
    toData->MultiplyPoint(eye, eye);
    for (int a = 0; a < 3; ++a)
      request.eye[a] = eye[a] / eye[3];
  }
  cam->GetDirectionOfProjection(request.viewDirection);
  directionToData(request.viewDirection);
  request.sampleDistance = this->EffectiveSampleDistance;
  if (this->UseWholeBounds)
  {
    request.latticeBoxSet = true;
    std::copy(this->WholeBounds, this->WholeBounds + 6, request.latticeBox);
  }
  request.coherent = this->Coherent != 0;
  request.seed = static_cast<std::uint32_t>(this->JitterSeed);
  request.adaptiveBlock = this->UseRegion ? 1u : static_cast<std::uint32_t>(this->AdaptiveBlockSize);
  request.adaptiveTolerance = this->AdaptiveTolerance;
  vtkVolumeProperty* property = vol->GetProperty();
  if (this->BlendMode < COMPOSITE_BLEND || this->BlendMode > ADDITIVE_BLEND)
    return fail("blend mode " + std::to_string(this->BlendMode) +
      ": the mapper draws composite, maximum, minimum and average intensity, and additive");
  request.blendMode = static_cast<std::uint32_t>(this->BlendMode);
  request.opacityUnitDistance = property->GetScalarOpacityUnitDistance(0) / worldPerData;
  {
    // What average and additive normalise by: the range of the value rendered (component 0 of several).
    const int rangeComponent = renderedComponents > 1 ? 0
      : arrayComponents > 1 && this->VectorMode == COMPONENT ? this->VectorComponent
      : arrayComponents > 1 ? -1 : 0;
    scalars->GetRange(request.normalRange, rangeComponent);
  }
  request.averageRange[0] = this->AverageIPScalarRange[0];
  request.averageRange[1] = this->AverageIPScalarRange[1];
  if (vtkPlaneCollection* planes = this->GetClippingPlanes())
  {
    if (planes->GetNumberOfItems() > 6)
      return fail("at most 6 clipping planes, not " + std::to_string(planes->GetNumberOfItems()));
    // A world plane (n, d) is the plane toWorld^T (n, d) in the data's coordinates.
    vtkNew<vtkMatrix4x4> transpose;
    vtkMatrix4x4::Transpose(toWorld, transpose);
    for (int i = 0; i < planes->GetNumberOfItems(); ++i)
    {
      vtkPlane* plane = planes->GetItem(i);
      double n[3], o[3];
      plane->GetNormal(n);
      plane->GetOrigin(o);
      if (!(vtkMath::Normalize(n) > 0))
        return fail("clipping plane " + std::to_string(i) + " has no normal");
      const double world[4] = { n[0], n[1], n[2], -vtkMath::Dot(n, o) };
      double data[4];
      transpose->MultiplyPoint(world, data);
      const double length = vtkMath::Norm(data);
      request.clipPlanes.push_back({ data[0] / length, data[1] / length, data[2] / length, data[3] / length });
    }
  }
  if (property->GetShade() && this->BlendMode == COMPOSITE_BLEND)
  {
    // VTK's image mappers' headlight model, from the renderer's first light that is on (a headlight
    // where there is none): the direction towards it, its colours times its intensity.
    request.shade = true;
    request.ambient = property->GetAmbient(0);
    request.diffuse = property->GetDiffuse(0);
    request.specular = property->GetSpecular(0);
    request.specularPower = property->GetSpecularPower(0);
    for (int a = 0; a < 3; ++a)
      request.lightDirection[a] = -request.viewDirection[a];
    vtkLightCollection* lights = ren->GetLights();
    vtkCollectionSimpleIterator it;
    lights->InitTraversal(it);
    while (vtkLight* light = lights->GetNextLight(it))
    {
      if (!light->GetSwitch())
        continue;
      double position[3], focal[3];
      light->GetTransformedPosition(position);
      light->GetTransformedFocalPoint(focal);
      double direction[3];
      vtkMath::Subtract(position, focal, direction);
      if (vtkMath::Normalize(direction) > 0)
      {
        directionToData(direction);
        std::copy_n(direction, 3, request.lightDirection);
      }
      const double* d = light->GetDiffuseColor();
      const double* sp = light->GetSpecularColor();
      for (int a = 0; a < 3; ++a)
      {
        request.lightDiffuse[a] = d[a] * light->GetIntensity();
        request.lightSpecular[a] = sp[a] * light->GetIntensity();
      }
      break;
    }
  }
  if (property->HasGradientOpacity(0) && !property->GetDisableGradientOpacity(0) && this->BlendMode == COMPOSITE_BLEND)
  {
    // VTK's image mappers take the gradient's magnitude times a voxel's spacing, in scalar units, at most a
    // quarter of the scalar range; here times the mean cell size, the unstructured grid's voxel.
    vtkPiecewiseFunction* go = property->GetGradientOpacity(0);
    double range[2];
    go->GetRange(range);
    if (!(range[1] > range[0]))
      range[1] = range[0] + 1;
    const int entries = 256;
    request.gradientOpacity.resize(entries);
    go->GetTable(range[0], range[1], entries, request.gradientOpacity.data());
    request.gradientRange[0] = range[0];
    request.gradientRange[1] = range[1];
    request.gradientLength = meanCellSize;
  }
  if (this->Cropping && this->CroppingRegionFlags != 0x0002000)
    return fail("cropping region flags " + std::to_string(this->CroppingRegionFlags) +
      ": the mapper crops to the subvolume (VTK_CROP_SUBVOLUME) only");
  if (this->Cropping || this->UseRegion)
  {
    // The subvolume and the process's region, both boxes: their intersection, six half-spaces after the
    // clipping planes.
    double box[6] = { -VTK_DOUBLE_MAX, VTK_DOUBLE_MAX, -VTK_DOUBLE_MAX, VTK_DOUBLE_MAX, -VTK_DOUBLE_MAX, VTK_DOUBLE_MAX };
    auto intersect = [&box](const double* other) {
      for (int a = 0; a < 3; ++a)
      {
        box[2 * a] = std::max(box[2 * a], other[2 * a]);
        box[2 * a + 1] = std::min(box[2 * a + 1], other[2 * a + 1]);
      }
    };
    if (this->Cropping)
      intersect(this->CroppingRegionPlanes);
    if (this->UseRegion)
      intersect(this->Region);
    for (int a = 0; a < 3; ++a)
    {
      std::array<double, 4> lo{ 0, 0, 0, -box[2 * a] };
      std::array<double, 4> hi{ 0, 0, 0, box[2 * a + 1] };
      lo[a] = 1;
      hi[a] = -1;
      request.clipPlanes.push_back(lo);
      request.clipPlanes.push_back(hi);
    }
  }
  if (renderedComponents > 1 && !property->GetIndependentComponents())
  {
    request.dependent = true;
    request.dependentUnitDistance = property->GetScalarOpacityUnitDistance() / worldPerData;
  }
  else
    for (int c = 0; c < renderedComponents; ++c)
      appendTransferTable(property, c, worldPerData, request);

  // Opaque geometry already drawn: march each ray only up to the depth it left.
  if (this->IntermixIntersectingGeometry && ren->GetNumberOfPropsRendered() > 0)
  {
    const double* viewport = ren->GetViewport();
    const int* windowSize = ren->GetRenderWindow()->GetSize();
    const int x1 = static_cast<int>(viewport[0] * windowSize[0]);
    const int y1 = static_cast<int>(viewport[1] * windowSize[1]);
    float* z = ren->GetRenderWindow()->GetZbufferData(x1, y1, x1 + viewportWidth - 1, y1 + viewportHeight - 1);
    if (z)
    {
      const double eyeCentred[3] = { request.eye[0] - projection.shift[0], request.eye[1] - projection.shift[1],
        request.eye[2] - projection.shift[2] };
      impl.Depth.assign(std::size_t(width) * height, std::numeric_limits<float>::infinity());
      for (int j = 0; j < height; ++j)
        for (int i = 0; i < width; ++i)
        {
          const int zx = std::min(viewportWidth - 1, static_cast<int>(i * this->ImageSampleDistance));
          const int zy = std::min(viewportHeight - 1, static_cast<int>(j * this->ImageSampleDistance));
          const double depth = z[std::size_t(zy) * viewportWidth + zx];
          if (depth >= 1.0)
            continue; // background
          const double ndcX = x0 + 2.0 * i / width, ndcY = y0 + 2.0 * j / height;
          // (both ends less the data's centre, as the rays were made)
          double hit[3], near[3];
          projection.unproject(ndcX, ndcY, 2.0 * depth - 1.0, hit);
          double distance = 0;
          if (request.parallel)
          {
            projection.unproject(ndcX, ndcY, -1.0, near);
            for (int a = 0; a < 3; ++a)
              distance += (hit[a] - near[a]) * request.viewDirection[a];
          }
          else
          {
            for (int a = 0; a < 3; ++a)
              distance += (hit[a] - eyeCentred[a]) * (hit[a] - eyeCentred[a]);
            distance = std::sqrt(distance);
          }
          impl.Depth[std::size_t(j) * width + i] = static_cast<float>(distance);
        }
      delete[] z;
      request.maxDistance = impl.Depth.data();
    }
  }

  impl.Image.resize(std::size_t(width) * height);
  if (impl.PlainTime.GetMTime() > internals.MeshTime.GetMTime())
    request.coherent = false;
  // The render calls' own time, for the budget below: their preparation and the marcher's launches.
  double renderCalls = 0;
  try
  {
    const rqv::Stopwatch rendering;
    try
    {
      internals.Scene->render(internals.ResolvedMethod, request, impl.Image.data());
    }
    catch (const rqv::OverSharedFace& e)
    {
      // Duplicate or overlapping cells: the coherent walk across faces cannot be built, the plain marcher
      // (a point query a sample) needs none; the shared-face methods need the faces themselves.
      if (!request.coherent || internals.ResolvedMethod == rqv::Method::SharedFaces ||
        internals.ResolvedMethod == rqv::Method::SharedBilinearFaces)
        throw;
      vtkWarningMacro(<< e.what() << ": rendered by the plain marcher, without the walk across faces");
      impl.PlainTime.Modified();
      request.coherent = false;
      internals.Scene->render(internals.ResolvedMethod, request, impl.Image.data());
    }
    impl.TracedFraction = double(internals.Scene->lastRenderRays()) / double(impl.Image.size());
    renderCalls = rendering.seconds();
  }
  catch (const std::exception& e)
  {
    return fail(e.what());
  }
  if (ren->GetRenderWindow()->GetAbortRender())
  {
    this->ImageSampleDistance = oldImageSampleDistance;
    return;
  }
  // The quad's depth: the nearest of the volume's bounds when geometry is intermixed (the rays already
  // stopped at it), else the volume's centre, as VTK's ray casters place their image.
  double depth = this->IntermixIntersectingGeometry ? minimumBoundsDepth(ren, vol) : -1.0;
  if (!(depth > 0.0 && depth <= 1.0))
  {
    const double* centre = vol->GetCenter();
    ren->SetWorldPoint(centre[0], centre[1], centre[2], 1.0);
    ren->WorldToDisplay();
    depth = std::clamp(ren->GetDisplayPoint()[2], 0.0, 1.0);
  }
  impl.Display.Draw(ren, impl.Image.data(), width, height, static_cast<float>(2.0 * depth - 1.0));
  this->TimeToDraw = impl.Timer.seconds();
  // The budget's time leaves out what the render call prepared (the marcher's structures: paid once), so
  // that a slow first frame does not make the frames after it coarser; a frame that compiled a kernel (in
  // its first launch, on lavapipe) tells nothing of a frame's cost, and the next starts from the finest.
  if (internals.Scene->lastRenderCompiled())
    impl.RenderTimes.erase(timeKey);
  else
  {
    const double prepared = std::max(0.0, renderCalls - internals.Scene->lastKernelSeconds());
    impl.RenderTimes[timeKey] = std::max(0.0, marchTimer.seconds() - prepared);
  }
}

void vtkUnstructuredGridVolumeRayQueryMapper::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "Method: " << (this->Method ? this->Method : "(none)") << "\n";
  os << indent << "ResolvedMethod: " << this->GetResolvedMethod() << "\n";
  os << indent << "SampleDistance: " << this->SampleDistance << " (effective " << this->EffectiveSampleDistance << ")\n";
  os << indent << "ImageSampleDistance: " << this->ImageSampleDistance << " (" << this->MinimumImageSampleDistance
     << " to " << this->MaximumImageSampleDistance << ", auto adjust " << (this->AutoAdjustSampleDistances ? "on" : "off")
     << ")\n";
  os << indent << "AdaptiveBlockSize: " << this->AdaptiveBlockSize << "\n";
  os << indent << "AdaptiveTolerance: " << this->AdaptiveTolerance << "\n";
  os << indent << "Coherent: " << (this->Coherent ? "On" : "Off") << "\n";
  os << indent << "IntermixIntersectingGeometry: " << (this->IntermixIntersectingGeometry ? "On" : "Off") << "\n";
  os << indent << "AverageIPScalarRange: " << this->AverageIPScalarRange[0] << ", " << this->AverageIPScalarRange[1] << "\n";
  os << indent << "UseRegion: " << (this->UseRegion ? "On" : "Off") << "\n";
  os << indent << "UseWholeBounds: " << (this->UseWholeBounds ? "On" : "Off") << ", WholeMeanCellSize: " << this->WholeMeanCellSize << "\n";
  os << indent << "VectorMode: " << this->VectorMode << "\n";
  os << indent << "VectorComponent: " << this->VectorComponent << "\n";
  os << indent << "JitterSeed: " << this->JitterSeed << "\n";
  os << indent << "LastRenderTime: " << this->TimeToDraw << "\n";
}

// rqv-demo: the embedded default scene. A generated mixed mesh (hexahedra, wedges, pyramids,
// tetrahedra) with a smooth field, volume rendered to demo.png (or the path given with --output); then
// random points located and sampled by every method, with timings, memory, and a check that they agree.
//   rqv-demo [--output demo.png] [--size 1024] [--resolution 24] [--points 200000]
#include "vtkRayQueryLocator.h"
#include "vtkRayQueryMeshSource.h"

#include "vtkUnstructuredGridVolumeRayQueryMapper.h"

#include <vtkCamera.h>
#include <vtkColorTransferFunction.h>
#include <vtkFloatArray.h>
#include <vtkPNGWriter.h>
#include <vtkPointData.h>
#include <vtkDataArray.h>
#include <vtkPiecewiseFunction.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkVolume.h>
#include <vtkVolumeProperty.h>
#include <vtkWindowToImageFilter.h>
#include <vtkIdTypeArray.h>
#include <vtkNew.h>
#include <vtkPoints.h>
#include <vtkUnstructuredGrid.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

namespace
{

// The picture: the field through a rainbow transfer function, half-transparent, from above one corner.
double renderDemo(vtkUnstructuredGrid* grid, int size, const std::string& output, std::string& method)
{
  vtkNew<vtkPiecewiseFunction> opacity;
  double range[2];
  grid->GetPointData()->GetArray("field")->GetRange(range);
  const double lo = range[0], span = range[1] - range[0];
  opacity->AddPoint(lo, 0.0);
  opacity->AddPoint(lo + 0.15 * span, 0.0);
  opacity->AddPoint(lo + 0.3 * span, 0.08);
  opacity->AddPoint(lo + 0.6 * span, 0.5);
  opacity->AddPoint(lo + span, 1.0);
  vtkNew<vtkColorTransferFunction> colour;
  colour->AddRGBPoint(lo, 0.05, 0.05, 0.35);
  colour->AddRGBPoint(lo + 0.3 * span, 0.1, 0.6, 0.9);
  colour->AddRGBPoint(lo + 0.55 * span, 0.2, 0.85, 0.3);
  colour->AddRGBPoint(lo + 0.8 * span, 1.0, 0.75, 0.1);
  colour->AddRGBPoint(lo + span, 0.9, 0.1, 0.1);
  vtkNew<vtkVolumeProperty> property;
  property->SetColor(colour);
  property->SetScalarOpacity(opacity);
  property->SetScalarOpacityUnitDistance(0.1);
  property->SetInterpolationTypeToLinear();
  vtkNew<vtkUnstructuredGridVolumeRayQueryMapper> mapper;
  mapper->SetInputData(grid);
  mapper->SetScalarModeToUsePointFieldData();
  mapper->SelectScalarArray("field");
  vtkNew<vtkVolume> volume;
  volume->SetMapper(mapper);
  volume->SetProperty(property);
  vtkNew<vtkRenderer> renderer;
  renderer->AddVolume(volume);
  renderer->SetBackground(0.08, 0.08, 0.1);
  vtkNew<vtkRenderWindow> window;
  window->SetOffScreenRendering(1);
  window->SetSize(size, size);
  window->AddRenderer(renderer);
  renderer->ResetCamera();
  renderer->GetActiveCamera()->Azimuth(35);
  renderer->GetActiveCamera()->Elevation(25);
  renderer->GetActiveCamera()->Zoom(1.0);
  renderer->ResetCameraClippingRange();
  window->Render(); // the first frame prepares the method
  const double first = mapper->GetLastRenderTime();
  window->Render();
  method = mapper->GetResolvedMethod();
  if (*mapper->GetLastError())
  {
    std::fprintf(stderr, "rqv-demo: %s\n", mapper->GetLastError());
    return -1;
  }
  vtkNew<vtkWindowToImageFilter> grab;
  grab->SetInput(window);
  grab->ReadFrontBufferOff();
  vtkNew<vtkPNGWriter> png;
  png->SetInputConnection(grab->GetOutputPort());
  png->SetFileName(output.c_str());
  png->Write();
  const double frame = mapper->GetLastRenderTime();
  std::printf("rendered %s: %dx%d, method %s, first frame %.2f s (with preparation), then %.3f s a frame\n",
    output.c_str(), size, size, method.c_str(), first, frame);
  // The same view with adaptive sampling (not written): what it costs and how many rays it traces.
  mapper->SetAdaptiveBlockSize(16);
  mapper->SetAdaptiveTolerance(0.3);
  renderer->GetActiveCamera()->Azimuth(1e-3); // a new frame, not the last one's image
  window->Render();
  std::printf("adaptive sampling (AdaptiveBlockSize 16, AdaptiveTolerance 0.3): %.3f s a frame, %.1f %% of the rays\n",
    mapper->GetLastRenderTime(), 100.0 * mapper->GetLastTracedFraction());
  return frame;
}

} // namespace

int main(int argc, char** argv)
{
  std::string output = "demo.png";
  int size = 1024, resolution = 24;
  long count = 200000;
  for (int i = 1; i + 1 < argc; i += 2)
  {
    const std::string a = argv[i];
    if (a == "--output")
      output = argv[i + 1];
    else if (a == "--size")
      size = std::atoi(argv[i + 1]);
    else if (a == "--resolution")
      resolution = std::atoi(argv[i + 1]);
    else if (a == "--points")
      count = std::atol(argv[i + 1]);
    else
    {
      std::fprintf(stderr, "usage: rqv-demo [--output demo.png] [--size 1024] [--resolution 24] [--points 200000]\n");
      return 2;
    }
  }
  vtkNew<vtkRayQueryMeshSource> source;
  source->SetShape("mixed");
  source->SetResolution(resolution);
  source->Update();
  vtkUnstructuredGrid* grid = source->GetOutput();
  std::printf("scene: mixed mesh, %lld cells, %lld points, smooth point field\n",
    static_cast<long long>(grid->GetNumberOfCells()), static_cast<long long>(grid->GetNumberOfPoints()));
  std::string method;
  if (size > 0 && renderDemo(grid, size, output, method) < 0)
    return 1;

  vtkNew<vtkPoints> points;
  points->SetDataTypeToDouble();
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-0.05, 1.05);
  for (long i = 0; i < count; ++i)
    points->InsertNextPoint(u(rng), u(rng), u(rng));

  vtkNew<vtkRayQueryLocator> locator;
  locator->SetDataSet(grid);
  const std::string device = locator->GetDeviceDescription();
  if (device.empty())
  {
    std::fprintf(stderr, "rqv-demo: %s\n", locator->GetLastError());
    return 1;
  }
  std::printf("device: %s\n\n", device.c_str());
  std::printf("%-22s %9s %10s %12s %12s %14s\n", "method", "inside", "mean", "locate M/s", "sample M/s", "bytes/cell");
  std::vector<long long> reference;
  long differing = 0;
  for (const char* method : { "bvh", "rt-bvh", "rep-faces", "shared-faces", "shared-bilinear-faces", "host" })
  {
    locator->SetMethod(method);
    vtkNew<vtkIdTypeArray> cells;
    vtkNew<vtkFloatArray> values;
    locator->FindCells(points, cells); // the first call prepares the method
    if (!locator->FindCells(points, cells) || !locator->SampleScalars(points, values))
    {
      std::printf("%-22s %s\n", method, locator->GetLastError());
      continue;
    }
    const double locateSeconds = locator->GetLastKernelSeconds();
    locator->SampleScalars(points, values);
    const double sampleSeconds = locator->GetLastKernelSeconds();
    long inside = 0;
    double sum = 0;
    for (long i = 0; i < count; ++i)
      if (cells->GetValue(i) >= 0)
      {
        ++inside;
        sum += values->GetValue(i);
      }
    std::vector<long long> ids(count);
    for (long i = 0; i < count; ++i)
      ids[i] = cells->GetValue(i);
    if (reference.empty())
      reference = ids;
    for (long i = 0; i < count; ++i)
      differing += ids[i] != reference[i];
    const double perCell = double(locator->GetMemoryFinalBytes()) / double(grid->GetNumberOfCells());
    std::printf("%-22s %9ld %10.6f %12.2f %12.2f %14.1f\n", method, inside, inside ? sum / inside : 0.0,
      count / locateSeconds / 1e6, count / sampleSeconds / 1e6, perCell);
  }
  // Points within the inside tolerance (1e-5 of a cell) of a shared face belong to both cells, and
  // methods that visit candidates in another order may pick the other one.
  std::printf("\npoints where a method picked another cell than bvh: %ld of %ld\n", differing, count);
  return differing * 1000 > count ? 1 : 0;
}

// rqv-demo: the embedded default scene. A generated mixed mesh (hexahedra, wedges, pyramids,
// tetrahedra) with a smooth field; random points located and sampled by every method, with timings,
// memory, and a check that all methods agree.
#include "vtkRayQueryLocator.h"
#include "vtkRayQueryMeshSource.h"

#include <vtkFloatArray.h>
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

int main(int argc, char** argv)
{
  const int resolution = argc > 1 ? std::atoi(argv[1]) : 24;
  const long count = argc > 2 ? std::atol(argv[2]) : 200000;
  vtkNew<vtkRayQueryMeshSource> source;
  source->SetShape("mixed");
  source->SetResolution(resolution);
  source->Update();
  vtkUnstructuredGrid* grid = source->GetOutput();
  std::printf("scene: mixed mesh, %lld cells, %lld points, smooth point field\n",
    static_cast<long long>(grid->GetNumberOfCells()), static_cast<long long>(grid->GetNumberOfPoints()));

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
  for (const char* method : { "bvh", "rt-bvh", "rep-faces", "shared-faces", "shared-bilinear-faces" })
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

// rqv-query: point queries against a mesh file from the command line.
//   rqv-query MESH [--method M] [--array NAME] [--cell-data] (--point X,Y,Z ... | --points FILE | --random N)
// (--points: one point a line, X Y Z or X,Y,Z; # comments and blank lines skipped)
// Prints one line per point: x y z cell value (value only when the mesh has the array); the device,
// the method, memory and timings go to standard error.
#include "ReadGrid.h"
#include "vtkRayQueryLocator.h"

#include <vtkDataObject.h>
#include <vtkFloatArray.h>
#include <vtkIdTypeArray.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkCellData.h>
#include <vtkPoints.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <random>
#include <sstream>
#include <string>

namespace
{

int usage(const char* why)
{
  if (why)
    std::cerr << "rqv-query: " << why << "\n";
  std::cerr << "usage: rqv-query MESH [--method M] [--array NAME] [--cell-data]\n"
               "                 (--point X,Y,Z ... | --points FILE | --random N [--seed S])\n"
               "  MESH     .vtk, .vtu, .ex2 or .exo unstructured grid\n"
               "  M        "
            << vtkRayQueryLocator::GetMethodNames()
            << " (default auto)\n"
               "  FILE     three numbers a line\n"
               "  --random N points uniform in the mesh's bounding box grown by 10 %\n";
  return 2;
}

// A whole number of `what`, all of the text (std::stol takes "1e3" as 1 and says "stol" for "abc").
long wholeNumber(const std::string& text, const char* what)
{
  std::size_t used = 0;
  long value = -1;
  try
  {
    value = std::stol(text, &used);
  }
  catch (const std::exception&)
  {
    used = 0;
  }
  if (used == 0 || used != text.size() || value < 0)
    throw std::invalid_argument(std::string(what) + " wants a whole number, not '" + text + "'");
  return value;
}

// X Y Z (or X,Y,Z) on one line: false for anything else.
bool parsePoint(std::string line, double p[3])
{
  for (char& c : line)
    if (c == ',' || c == '\t')
      c = ' ';
  std::istringstream in(line);
  std::string rest;
  return static_cast<bool>(in >> p[0] >> p[1] >> p[2]) && !(in >> rest);
}

} // namespace

int main(int argc, char** argv)
{
  if (argc < 2)
    return usage(nullptr);
  std::string meshPath, method = "auto", arrayName, pointsFile;
  bool cellData = false;
  long randomCount = -1;
  unsigned seed = 1;
  vtkNew<vtkPoints> points;
  points->SetDataTypeToDouble();
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc)
        throw std::invalid_argument(a + " needs a value");
      return argv[++i];
    };
    try
    {
      if (a == "--method")
        method = next();
      else if (a == "--array")
        arrayName = next();
      else if (a == "--cell-data")
        cellData = true;
      else if (a == "--points")
        pointsFile = next();
      else if (a == "--random")
        randomCount = wholeNumber(next(), "--random");
      else if (a == "--seed")
        seed = static_cast<unsigned>(wholeNumber(next(), "--seed"));
      else if (a == "--point")
      {
        double p[3];
        if (!parsePoint(next(), p))
          return usage("--point wants X,Y,Z");
        points->InsertNextPoint(p);
      }
      else if (a == "-h" || a == "--help")
        return usage(nullptr);
      else if (!a.empty() && a[0] == '-')
        return usage(("unknown option " + a).c_str());
      else
        meshPath = a;
    }
    catch (const std::exception& e)
    {
      return usage(e.what());
    }
  }
  if (meshPath.empty())
    return usage("no mesh given");

  std::string error;
  vtkSmartPointer<vtkUnstructuredGrid> grid = rqvReadGrid(meshPath, error);
  if (!grid)
  {
    std::cerr << "rqv-query: " << error << "\n";
    return 1;
  }
  if (!pointsFile.empty())
  {
    std::ifstream in(pointsFile);
    if (!in)
    {
      std::cerr << "rqv-query: cannot read " << pointsFile << "\n";
      return 1;
    }
    // One point a line (X Y Z or X,Y,Z); blank lines and lines starting with # are skipped.
    std::string line;
    for (long number = 1; std::getline(in, line); ++number)
    {
      const std::size_t start = line.find_first_not_of(" \t\r");
      if (start == std::string::npos || line[start] == '#')
        continue;
      double p[3];
      if (!parsePoint(line.substr(start), p))
      {
        std::cerr << "rqv-query: " << pointsFile << ":" << number << ": not a point (X Y Z or X,Y,Z): " << line << "\n";
        return 1;
      }
      points->InsertNextPoint(p);
    }
  }
  if (randomCount > 0)
  {
    double b[6];
    grid->GetBounds(b);
    std::mt19937_64 rng(seed);
    for (long i = 0; i < randomCount; ++i)
    {
      double p[3];
      for (int k = 0; k < 3; ++k)
      {
        const double grow = 0.1 * (b[2 * k + 1] - b[2 * k]);
        p[k] = std::uniform_real_distribution<double>(b[2 * k] - grow, b[2 * k + 1] + grow)(rng);
      }
      points->InsertNextPoint(p);
    }
  }
  if (points->GetNumberOfPoints() == 0)
    return usage("no query points (--point, --points or --random)");

  vtkNew<vtkRayQueryLocator> locator;
  locator->SetDataSet(grid);
  locator->SetMethod(method.c_str());
  const int association =
    cellData ? vtkDataObject::FIELD_ASSOCIATION_CELLS : vtkDataObject::FIELD_ASSOCIATION_POINTS;
  locator->SetScalarAssociation(association);
  if (!arrayName.empty())
    locator->SetScalarArrayName(arrayName.c_str());
  const bool haveArray = !arrayName.empty()
    ? (cellData ? grid->GetCellData()->GetArray(arrayName.c_str()) : grid->GetPointData()->GetArray(arrayName.c_str())) !=
      nullptr
    : (grid->GetPointData()->GetScalars() || grid->GetCellData()->GetScalars());
  if (!arrayName.empty() && !haveArray)
  {
    std::cerr << "rqv-query: the mesh has no " << (cellData ? "cell" : "point") << " array named " << arrayName << "\n";
    return 1;
  }

  const std::string device = locator->GetDeviceDescription();
  if (device.empty())
  {
    std::cerr << "rqv-query: " << locator->GetLastError() << "\n";
    return 1;
  }
  vtkNew<vtkIdTypeArray> cells;
  if (!locator->FindCells(points, cells))
  {
    std::cerr << "rqv-query: " << locator->GetLastError() << "\n";
    return 1;
  }
  const double locateSeconds = locator->GetLastKernelSeconds();
  vtkNew<vtkFloatArray> values;
  if (haveArray && !locator->SampleScalars(points, values))
  {
    std::cerr << "rqv-query: " << locator->GetLastError() << "\n";
    return 1;
  }
  std::cerr << "device: " << device << "\nmethod: " << locator->GetResolvedMethod() << "\nkernel: "
            << locator->GetSpecialisation(haveArray ? vtkRayQueryLocator::SCALAR : vtkRayQueryLocator::CELL_ID)
            << "\nmemory: " << locator->GetMemoryReport() << "\n"
            << points->GetNumberOfPoints() << " points located in " << locateSeconds << " s\n"
            << locator->GetWarnings();
  for (vtkIdType i = 0; i < points->GetNumberOfPoints(); ++i)
  {
    double p[3];
    points->GetPoint(i, p);
    std::printf("%.9g %.9g %.9g %lld", p[0], p[1], p[2], static_cast<long long>(cells->GetValue(i)));
    if (haveArray)
      std::printf(" %.9g", double(values->GetValue(i)));
    std::printf("\n");
  }
  return 0;
}

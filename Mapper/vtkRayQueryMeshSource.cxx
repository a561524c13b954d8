#include "vtkRayQueryMeshSource.h"

#include "Data/Procedural/ProceduralMeshes.h"

#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkCellType.h>
#include <vtkFloatArray.h>
#include <vtkInformation.h>
#include <vtkInformationVector.h>
#include <vtkNew.h>
#include <vtkObjectFactory.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkUnstructuredGrid.h>

#include <string>

vtkStandardNewMacro(vtkRayQueryMeshSource);

vtkRayQueryMeshSource::vtkRayQueryMeshSource()
{
  this->SetNumberOfInputPorts(0);
  this->SetShape("mixed");
}

vtkRayQueryMeshSource::~vtkRayQueryMeshSource()
{
  this->SetShape(nullptr);
}

int vtkRayQueryMeshSource::RequestData(vtkInformation*, vtkInformationVector**, vtkInformationVector* outputVector)
{
  vtkUnstructuredGrid* output = vtkUnstructuredGrid::GetData(outputVector, 0);
  namespace proc = rqv::procedural;
  const std::string shape = this->Shape ? this->Shape : "";
  const auto seed = static_cast<unsigned>(this->Seed);
  rqv::Mesh mesh;
  if (shape == "tetra")
    mesh = proc::singleCell(rqv::CellType::Tetra);
  else if (shape == "pyramid")
    mesh = proc::singleCell(rqv::CellType::Pyramid);
  else if (shape == "wedge")
    mesh = proc::singleCell(rqv::CellType::Wedge);
  else if (shape == "hexahedron")
    mesh = proc::singleCell(rqv::CellType::Hexahedron);
  else if (shape == "tet-grid")
    mesh = proc::tetGrid(this->Resolution, this->Jitter, seed);
  else if (shape == "hex-grid")
    mesh = proc::hexGrid(this->Resolution, this->Resolution, this->Resolution, this->Twist, this->Jitter, seed);
  else if (shape == "mixed")
    mesh = proc::mixedMesh(std::max(4, this->Resolution));
  else if (shape == "wedge-layers")
    mesh = proc::wedgeLayers(this->Resolution, this->Layers, this->Unevenness, seed);
  else
  {
    vtkErrorMacro(<< "unknown Shape '" << shape
                  << "'; shapes are tetra, pyramid, wedge, hexahedron, tet-grid, hex-grid, mixed, wedge-layers");
    return 0;
  }

  vtkNew<vtkPoints> points;
  points->SetDataTypeToDouble();
  points->SetNumberOfPoints(vtkIdType(mesh.pointCount()));
  for (std::size_t i = 0; i < mesh.pointCount(); ++i)
    points->SetPoint(vtkIdType(i), mesh.points.data() + 3 * i);
  output->SetPoints(points);
  output->Allocate(vtkIdType(mesh.cellCount()));
  vtkIdType ids[8];
  for (std::size_t c = 0; c < mesh.cellCount(); ++c)
  {
    const auto n = mesh.cellSize(c);
    const int type = n == 4 ? VTK_TETRA : n == 5 ? VTK_PYRAMID : n == 6 ? VTK_WEDGE : VTK_HEXAHEDRON;
    for (std::int64_t k = 0; k < n; ++k)
      ids[k] = vtkIdType(mesh.cellPoints(c)[k]);
    output->InsertNextCell(type, vtkIdType(n), ids);
  }

  proc::addPointField(mesh, proc::smoothField);
  vtkNew<vtkFloatArray> field;
  field->SetName("field");
  field->SetNumberOfTuples(vtkIdType(mesh.pointCount()));
  std::copy(mesh.scalars.begin(), mesh.scalars.end(), field->GetPointer(0));
  output->GetPointData()->SetScalars(field);

  proc::addCellField(mesh, proc::smoothField);
  vtkNew<vtkFloatArray> cellField;
  cellField->SetName("cellField");
  cellField->SetNumberOfTuples(vtkIdType(mesh.cellCount()));
  std::copy(mesh.scalars.begin(), mesh.scalars.end(), cellField->GetPointer(0));
  output->GetCellData()->AddArray(cellField);
  return 1;
}

void vtkRayQueryMeshSource::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "Shape: " << (this->Shape ? this->Shape : "(none)") << "\n";
  os << indent << "Resolution: " << this->Resolution << "\n";
  os << indent << "Layers: " << this->Layers << "\n";
  os << indent << "Jitter: " << this->Jitter << "\n";
  os << indent << "Twist: " << this->Twist << "\n";
  os << indent << "Unevenness: " << this->Unevenness << "\n";
  os << indent << "Seed: " << this->Seed << "\n";
}

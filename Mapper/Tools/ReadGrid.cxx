#include "ReadGrid.h"

#include <vtkCompositeDataSet.h>
#include <vtkExodusIIReader.h>
#include <vtkAppendFilter.h>
#include <vtkDataObjectTreeIterator.h>
#include <vtkMultiBlockDataSet.h>
#include <vtkNew.h>
#include <vtkUnstructuredGridReader.h>
#include <vtkXMLUnstructuredGridReader.h>

#include <fstream>

namespace
{

bool endsWith(const std::string& s, const std::string& suffix)
{
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

} // namespace

vtkSmartPointer<vtkUnstructuredGrid> rqvReadGrid(const std::string& path, std::string& error)
{
  if (!std::ifstream(path).good())
  {
    error = "cannot read " + path;
    return nullptr;
  }
  vtkSmartPointer<vtkUnstructuredGrid> grid;
  if (endsWith(path, ".vtu"))
  {
    vtkNew<vtkXMLUnstructuredGridReader> reader;
    reader->SetFileName(path.c_str());
    reader->Update();
    grid = reader->GetOutput();
  }
  else if (endsWith(path, ".ex2") || endsWith(path, ".exo") || endsWith(path, ".e") || endsWith(path, ".g"))
  {
    vtkNew<vtkExodusIIReader> reader;
    reader->SetFileName(path.c_str());
    reader->UpdateInformation();
    reader->SetAllArrayStatus(vtkExodusIIReader::NODAL, 1);
    reader->SetAllArrayStatus(vtkExodusIIReader::ELEM_BLOCK, 1);
    reader->SetAllArrayStatus(vtkExodusIIReader::ELEM_BLOCK_ELEM_CONN, 1);
    reader->Update();
    // Blocks come with their own copies of shared points: merge them so faces between blocks match.
    vtkNew<vtkAppendFilter> append;
    append->MergePointsOn();
    auto* blocks = vtkCompositeDataSet::SafeDownCast(reader->GetOutputDataObject(0));
    vtkSmartPointer<vtkCompositeDataIterator> it;
    it.TakeReference(blocks->NewIterator());
    for (it->InitTraversal(); !it->IsDoneWithTraversal(); it->GoToNextItem())
      if (auto* block = vtkDataSet::SafeDownCast(it->GetCurrentDataObject()))
        append->AddInputData(block);
    append->Update();
    grid = append->GetOutput();
  }
  else if (endsWith(path, ".vtk"))
  {
    vtkNew<vtkUnstructuredGridReader> reader;
    reader->SetFileName(path.c_str());
    reader->ReadAllScalarsOn();
    reader->ReadAllVectorsOn();
    reader->ReadAllFieldsOn();
    reader->Update();
    grid = reader->GetOutput();
  }
  else
  {
    error = path + ": unknown format (expected .vtk, .vtu, .ex2, .exo)";
    return nullptr;
  }
  if (!grid || grid->GetNumberOfCells() == 0)
  {
    error = path + ": no unstructured grid with cells in it";
    return nullptr;
  }
  return grid;
}

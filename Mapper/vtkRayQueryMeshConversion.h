// VTK -> kernel adapter: a vtkUnstructuredGrid becomes an rqv::Mesh (linear cells of 4/5/6/8 points in
// VTK order) plus the VTK id of each kept cell. Not wrapped: internal to the module.
#ifndef vtkRayQueryMeshConversion_h
#define vtkRayQueryMeshConversion_h

#include "Kernels/Mesh.h"

#include <vtkSmartPointer.h>
#include <vtkType.h>
#include <vtkWeakPointer.h>

#include <string>
#include <vector>

class vtkDataArray;
class vtkDataObject;
class vtkUnstructuredGrid;

struct vtkRayQueryConvertedMesh
{
  rqv::Mesh Mesh;
  std::vector<vtkIdType> VTKCellIds; // VTK cell id of each mesh cell (2D/1D cells are skipped)
  std::vector<std::string> Warnings; // quadratic cells linearised, lower-dimensional cells ignored
  std::string Error;                 // non-empty: the grid cannot be used (names the cell types at fault)
};

// Converts cells and points. Voxels become hexahedra (VTK's pixel ordering reordered); quadratic and
// higher-order cells keep their linear corners (one warning); polyhedra and pentagonal and hexagonal prisms
// become VTK's tetrahedra of them, each naming the original cell (one warning); other 3D types are an
// error naming the type and count; tets of zero volume and 2D, 1D and 0D cells are ignored (warning).
vtkRayQueryConvertedMesh vtkRayQueryConvertGrid(vtkUnstructuredGrid* grid);

// Copies one component (or the magnitude when component is -1 and the array has several; every
// component, interleaved, when it is vtkRayQueryAllComponents) as float. NaN stays NaN. `association` is the mesh's: points, or cells (then mapped through VTKCellIds).
// `tuples`: the grid's number of points or cells; an array of another length is an error naming it.
constexpr int vtkRayQueryAllComponents = -2;
bool vtkRayQueryConvertScalars(vtkDataArray* array, int component, rqv::ScalarAssociation association,
  vtkIdType tuples, const std::vector<vtkIdType>& vtkCellIds, std::vector<float>& out, std::string& error);

// A composite dataset (vtkMultiBlockDataSet, vtkPartitionedDataSetCollection, ...) as one grid: its
// leaves with cells appended, coincident points merged (vtkAppendFilter), kept until the composite or a
// leaf changes. What the mapper renders and the probe filter probes when handed blocks.
class vtkRayQueryCompositeMerge
{
public:
  // Null where `object` is not composite or has no leaf with cells. solidOnly: only the leaves with 3D
  // cells (the mapper's: it renders nothing else, and a surface block would take away the arrays it lacks).
  vtkUnstructuredGrid* Merge(vtkDataObject* object, bool solidOnly = false);

private:
  vtkSmartPointer<vtkUnstructuredGrid> Merged;
  vtkWeakPointer<vtkDataObject> MergedFrom;
  vtkMTimeType MergedTime = 0;
};

#endif

#include "vtkRayQueryMeshConversion.h"
#include "vtkRayQueryCellTypes.h"

#include <vtkAppendFilter.h>
#include <vtkCellType.h>
#include <vtkCellTypes.h>
#include <vtkCompositeDataIterator.h>
#include <vtkCompositeDataSet.h>
#include <vtkDataSet.h>
#include <vtkGenericCell.h>
#include <vtkIdList.h>
#include <vtkMath.h>
#include <vtkNew.h>
#include <vtkDataArray.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkUnstructuredGrid.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

namespace
{

// How many leading points of a VTK cell type are its linear corners (0: not a type the kernels take).
// Higher-order VTK cells list their corners first.
int linearCorners(int type, bool& higherOrder)
{
  higherOrder = rqv_cells::higherOrder(type);
  return rqv_cells::cornerCount(rqv_cells::linearType(type));
}

// Whether a tet's corners lie in a plane (or closer): six times its volume against the product of the
// three edges it is computed from. VTK's locators never return such a cell; kept, float rounding would let the kernels' test accept
// points near it (its barycentric coordinates are then meaningless).
bool flatTetra(const rqv::Mesh& mesh, const std::int64_t* ids)
{
  const double* p[4];
  for (int k = 0; k < 4; ++k)
    p[k] = mesh.points.data() + 3 * ids[k];
  // From the corner whose three edges have the smallest product: the determinant's tightest bound, and the
  // scale of its rounding there (from a corner of long edges a thin but sound tet of a graded mesh would
  // drown in it).
  double e[3][3], bound = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 4; ++i)
  {
    double edges[3][3], product = 1;
    for (int j = 0, k = 0; j < 4; ++j)
      if (j != i)
      {
        vtkMath::Subtract(p[j], p[i], edges[k]);
        product *= vtkMath::Norm(edges[k++]);
      }
    if (product < bound)
    {
      bound = product;
      std::copy_n(&edges[0][0], 9, &e[0][0]);
    }
  }
  const double volume6 = vtkMath::Determinant3x3(e[0], e[1], e[2]);
  return !(std::abs(volume6) > 1e-12 * bound);
}

// 3D cells the kernels do not take as they are, decomposed into tetrahedra by VTK's own Triangulate:
// the prisms of five and six sides and polyhedra.
bool decomposed(int type)
{
  return type == VTK_PENTAGONAL_PRISM || type == VTK_HEXAGONAL_PRISM || type == VTK_POLYHEDRON;
}

// Whether a tet's centroid lies in the VTK cell (by the cell's own EvaluatePosition).
bool centroidInside(vtkGenericCell* cell, const rqv::Mesh& mesh, const std::int64_t* ids)
{
  double c[3] = { 0, 0, 0 }, closest[3], pcoords[3], dist2 = 0;
  for (int k = 0; k < 4; ++k)
    for (int a = 0; a < 3; ++a)
      c[a] += 0.25 * mesh.points[3 * ids[k] + a];
  std::vector<double> weights(std::size_t(cell->GetNumberOfPoints()) + 1);
  int sub = 0;
  return cell->EvaluatePosition(c, closest, sub, pcoords, dist2, weights.data()) == 1;
}

std::string typeName(int type)
{
  const char* name = vtkCellTypes::GetClassNameFromTypeId(type);
  return name ? name : "type " + std::to_string(type);
}

} // namespace

vtkRayQueryConvertedMesh vtkRayQueryConvertGrid(vtkUnstructuredGrid* grid)
{
  vtkRayQueryConvertedMesh result;
  if (!grid || grid->GetNumberOfCells() == 0)
  {
    result.Error = "the unstructured grid is empty (no cells)";
    return result;
  }
  rqv::Mesh& mesh = result.Mesh;
  vtkPoints* points = grid->GetPoints();
  const vtkIdType nPoints = points ? points->GetNumberOfPoints() : 0;
  mesh.points.resize(3 * std::size_t(nPoints));
  for (vtkIdType i = 0; i < nPoints; ++i)
    points->GetPoint(i, mesh.points.data() + 3 * i);

  std::map<int, vtkIdType> unsupported, linearised, ignored, split;
  vtkIdType flat = 0;
  vtkNew<vtkGenericCell> generic;
  vtkNew<vtkIdList> tetIds;
  vtkNew<vtkPoints> tetPoints;
  const vtkIdType nCells = grid->GetNumberOfCells();
  mesh.cellOffsets.reserve(std::size_t(nCells) + 1);
  mesh.connectivity.reserve(std::size_t(nCells) * 4);
  result.VTKCellIds.reserve(std::size_t(nCells));
  vtkIdType npts = 0;
  const vtkIdType* ids = nullptr;
  std::int64_t corner[8];
  for (vtkIdType c = 0; c < nCells; ++c)
  {
    const int type = grid->GetCellType(c);
    bool higherOrder = false;
    const int corners = linearCorners(type, higherOrder);
    if (corners == 0 && decomposed(type))
    {
      // Tets that name the original cell: its answers, and its values where the probe filter interpolates
      // them with VTK's own functions of the cell.
      grid->GetCell(c, generic);
      tetIds->Reset();
      if (!generic->Triangulate(0, tetIds, tetPoints) || tetIds->GetNumberOfIds() % 4 != 0 ||
        tetIds->GetNumberOfIds() == 0)
      {
        ++unsupported[type];
        continue;
      }
      for (vtkIdType k = 0; k < tetIds->GetNumberOfIds(); k += 4)
      {
        for (int j = 0; j < 4; ++j)
          corner[j] = tetIds->GetId(k + j);
        if (flatTetra(mesh, corner))
          continue; // a sliver of the decomposition: the cell's volume is in its other tets
        if (type == VTK_POLYHEDRON && !centroidInside(generic, mesh, corner))
          continue; // VTK triangulates a polyhedron's convex hull: a tet in a concavity is not the cell's
        mesh.addCell(corner, 4);
        result.VTKCellIds.push_back(c);
      }
      ++split[type];
      continue;
    }
    if (corners == 0)
    {
      if (vtkCellTypes::GetDimension(type) < 3 && type != VTK_POLYHEDRON)
        ++ignored[type];
      else
        ++unsupported[type];
      continue;
    }
    if (higherOrder)
      ++linearised[type];
    grid->GetCellPoints(c, npts, ids);
    if (npts < corners || (!higherOrder && npts != corners))
    {
      // A cell of the wrong size for its type: what a file with corrupt cell offsets reads as.
      std::ostringstream s;
      s << "cell " << c << " is a " << typeName(type) << " of " << npts << " points (it has " << corners
        << (higherOrder ? " corners or more" : "") << "): the grid's cell offsets or connectivity are corrupt";
      result.Error = s.str();
      return result;
    }
    for (int k = 0; k < corners; ++k)
      corner[k] = ids[k];
    if (type == VTK_VOXEL) // voxel points go in x-fastest lattice order; a hexahedron goes around
    {
      std::swap(corner[2], corner[3]);
      std::swap(corner[6], corner[7]);
    }
    if (corners == 4 && flatTetra(mesh, corner))
    {
      ++flat; // holds no point
      continue;
    }
    mesh.addCell(corner, std::size_t(corners));
    result.VTKCellIds.push_back(c);
  }
  if (!unsupported.empty())
  {
    std::ostringstream s;
    s << "unsupported cells:";
    for (const auto& [type, count] : unsupported)
      s << " " << count << " " << typeName(type);
    s << "; supported are tetra, pyramid, wedge, hexahedron and voxel cells (and quadratic or higher-order"
         " forms of them, by their corners)";
    result.Error = s.str();
    return result;
  }
  for (const auto& [type, count] : split)
    result.Warnings.push_back(std::to_string(count) + " " + typeName(type) +
      " cells are decomposed into tetrahedra (linear in each, for rendering and location alike)");
  for (const auto& [type, count] : linearised)
    result.Warnings.push_back(std::to_string(count) + " " + typeName(type) +
      " cells are taken by their linear corners (their curved sides straightened, for rendering and "
      "location alike)");
  for (const auto& [type, count] : ignored)
    result.Warnings.push_back(std::to_string(count) + " " + typeName(type) + " cells (not 3D) are ignored");
  if (flat)
    result.Warnings.push_back(std::to_string(flat) + " tetrahedra of zero volume are ignored (they hold no point)");
  {
    // A point no cell of the grid uses may hold anything (some writers leave NaN there): a non-finite one
    // is put on a used point, where it changes no bounds, and said; a used one stays the mesh's error
    // (validate; the cells it makes flat or ignored count as using it).
    std::vector<char> used(std::size_t(nPoints), 0);
    for (vtkIdType c = 0; c < grid->GetNumberOfCells(); ++c)
    {
      vtkIdType count = 0;
      const vtkIdType* cellIds = nullptr;
      grid->GetCellPoints(c, count, cellIds);
      for (vtkIdType k = 0; k < count; ++k)
        if (cellIds[k] >= 0 && cellIds[k] < nPoints)
          used[std::size_t(cellIds[k])] = 1;
    }
    const auto firstUsed = std::find(used.begin(), used.end(), 1);
    vtkIdType moved = 0;
    for (vtkIdType i = 0; firstUsed != used.end() && i < nPoints; ++i)
    {
      double* p = mesh.points.data() + 3 * i;
      if (used[std::size_t(i)] || (std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2])))
        continue;
      std::copy_n(mesh.points.data() + 3 * (firstUsed - used.begin()), 3, p);
      ++moved;
    }
    if (moved)
      result.Warnings.push_back(moved == 1
          ? std::string("1 point that no cell uses has non-finite coordinates: it is ignored")
          : std::to_string(moved) + " points that no cell uses have non-finite coordinates: they are ignored");
  }
  if (mesh.cellCount() == 0)
    result.Error = flat ? "the unstructured grid has no 3D cells of positive volume (" + std::to_string(flat) +
        " tetrahedra of zero volume)"
                        : "the unstructured grid has no 3D cells";
  return result;
}

bool vtkRayQueryConvertScalars(vtkDataArray* array, int component, rqv::ScalarAssociation association,
  vtkIdType tuples, const std::vector<vtkIdType>& vtkCellIds, std::vector<float>& out, std::string& error)
{
  if (!array)
  {
    error = "no scalar array";
    return false;
  }
  const char* what = association == rqv::ScalarAssociation::Cells ? "cell" : "point";
  if (array->GetNumberOfTuples() != tuples)
  {
    std::ostringstream s;
    s << what << " array " << (array->GetName() ? array->GetName() : "(unnamed)") << " has "
      << array->GetNumberOfTuples() << " tuples for " << tuples << " " << what << "s";
    error = s.str();
    return false;
  }
  const int components = array->GetNumberOfComponents();
  if (component >= components)
  {
    error = std::string("array ") + (array->GetName() ? array->GetName() : "") + " has no component " +
      std::to_string(component);
    return false;
  }
  auto value = [&](vtkIdType tuple) -> float {
    if (components == 1)
      return static_cast<float>(array->GetComponent(tuple, 0));
    if (component >= 0)
      return static_cast<float>(array->GetComponent(tuple, component));
    double sum = 0;
    for (int k = 0; k < components; ++k)
    {
      const double v = array->GetComponent(tuple, k);
      sum += v * v;
    }
    return static_cast<float>(std::sqrt(sum));
  };
  const bool all = component == vtkRayQueryAllComponents;
  const std::size_t stride = all ? std::size_t(components) : 1;
  auto copy = [&](std::size_t to, vtkIdType tuple) {
    if (!all)
      out[to] = value(tuple);
    else
      for (int k = 0; k < components; ++k)
        out[to * stride + std::size_t(k)] = static_cast<float>(array->GetComponent(tuple, k));
  };
  if (association == rqv::ScalarAssociation::Cells)
  {
    out.resize(vtkCellIds.size() * stride);
    for (std::size_t c = 0; c < vtkCellIds.size(); ++c)
      copy(c, vtkCellIds[c]);
  }
  else
  {
    out.resize(std::size_t(array->GetNumberOfTuples()) * stride);
    for (vtkIdType i = 0; i < array->GetNumberOfTuples(); ++i)
      copy(std::size_t(i), i);
  }
  return true;
}

vtkUnstructuredGrid* vtkRayQueryCompositeMerge::Merge(vtkDataObject* object, bool solidOnly)
{
  auto* composite = vtkCompositeDataSet::SafeDownCast(object);
  if (!composite)
    return nullptr;
  vtkMTimeType time = composite->GetMTime();
  std::vector<vtkDataSet*> leaves;
  vtkSmartPointer<vtkCompositeDataIterator> it = vtk::TakeSmartPointer(composite->NewIterator());
  for (it->InitTraversal(); !it->IsDoneWithTraversal(); it->GoToNextItem())
    if (auto* ds = vtkDataSet::SafeDownCast(it->GetCurrentDataObject()))
    {
      time = std::max(time, ds->GetMTime());
      if (ds->GetNumberOfCells() == 0)
        continue;
      bool solid = !solidOnly;
      if (solidOnly && !vtkPolyData::SafeDownCast(ds))
      {
        vtkNew<vtkCellTypes> types;
        ds->GetCellTypes(types);
        for (vtkIdType t = 0; t < types->GetNumberOfTypes() && !solid; ++t)
          solid = vtkCellTypes::GetDimension(types->GetCellType(t)) == 3;
      }
      if (solid)
        leaves.push_back(ds);
    }
  if (this->Merged && this->MergedFrom == object && this->MergedTime == time)
    return this->Merged;
  this->Merged = nullptr;
  if (leaves.empty())
    return nullptr;
  vtkNew<vtkAppendFilter> append;
  append->MergePointsOn();
  for (vtkDataSet* ds : leaves)
    append->AddInputData(ds);
  append->Update();
  this->Merged = vtkSmartPointer<vtkUnstructuredGrid>::New();
  this->Merged->ShallowCopy(append->GetOutput());
  this->MergedFrom = object;
  this->MergedTime = time;
  return this->Merged;
}

#include "vtkRayQueryLocator.h"

#include "vtkRayQueryLocatorInternals.h"

#include <vtkAppendFilter.h>
#include <vtkBoundingBox.h>
#include <vtkGenericCell.h>
#include <vtkOutlineSource.h>
#include <vtkPolyData.h>
#include <vtkCellData.h>
#include <vtkSMPTools.h>
#include <vtkCommand.h>
#include <vtkDataObject.h>
#include <vtkDoubleArray.h>
#include <vtkFloatArray.h>
#include <vtkIdTypeArray.h>
#include <vtkObjectFactory.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkUnstructuredGrid.h>

#include "Kernels/MethodChoice.h"

#include <mutex>
#include <sstream>

vtkStandardNewMacro(vtkRayQueryLocator);

vtkObjectBase* vtkRayQueryLocator::NewInstanceInternal() const
{
  vtkRayQueryLocator* other = vtkRayQueryLocator::New();
  other->SetMethod(this->Method);
  other->SetScalarArrayName(this->ScalarArrayName);
  other->SetScalarAssociation(this->ScalarAssociation);
  other->SetScalarComponent(this->ScalarComponent);
  return other;
}

vtkRayQueryLocator::vtkRayQueryLocator()
  : ScalarAssociation(vtkDataObject::FIELD_ASSOCIATION_POINTS)
  , Impl(new Internals)
{
  this->SetMethod("auto");
}

vtkRayQueryLocator::~vtkRayQueryLocator()
{
  this->SetDataSet(nullptr);
  this->SetMethod(nullptr);
  this->SetScalarArrayName(nullptr);
}

void vtkRayQueryLocator::SetDataSet(vtkDataSet* dataSet)
{
  if (dataSet != this->DataSet)
    this->Impl->DataSetTime.Modified();
  this->Superclass::SetDataSet(dataSet);
}

vtkUnstructuredGrid* vtkRayQueryLocator::Grid()
{
  if (auto* grid = vtkUnstructuredGrid::SafeDownCast(this->DataSet))
    return grid;
  Internals& impl = *this->Impl;
  if (!this->DataSet)
    return nullptr;
  if (!impl.Converted || impl.ConvertedTime.GetMTime() < impl.DataSetTime.GetMTime() ||
    impl.ConvertedTime.GetMTime() < this->DataSet->GetMTime())
  {
    vtkNew<vtkAppendFilter> append; // the same cells in the same order: ids are the data set's
    append->AddInputData(this->DataSet);
    append->Update();
    impl.Converted = append->GetOutput();
    impl.ConvertedTime.Modified();
  }
  return impl.Converted;
}

void vtkRayQueryLocator::BuildLocator()
{
  if (!this->TryBuildLocator())
    vtkErrorMacro(<< this->Impl->LastError);
  else
    this->BuildTime.Modified();
}

void vtkRayQueryLocator::ForceBuildLocator()
{
  this->FreeSearchStructure();
  this->BuildLocator();
}

void vtkRayQueryLocator::FreeSearchStructure()
{
  Internals& impl = *this->Impl;
  impl.Scene.reset();
  impl.Reference.reset();
  impl.Host.reset();
  impl.CheckReference.reset();
  impl.CheckHost.reset();
  impl.CheckMesh = rqv::Mesh();
  impl.Mesh = rqv::Mesh();
  impl.Scalars.Valid = false;
  impl.HasResolvedMethod = false;
}

void vtkRayQueryLocator::GenerateRepresentation(int, vtkPolyData* pd)
{
  if (!pd || !this->DataSet)
    return;
  vtkNew<vtkOutlineSource> outline;
  outline->SetBounds(this->DataSet->GetBounds());
  outline->Update();
  pd->ShallowCopy(outline->GetOutput());
}

vtkIdType vtkRayQueryLocator::FindCell(
  double x[3], double vtkNotUsed(tol2), vtkGenericCell* cell, int& subId, double pcoords[3], double* weights)
{
  Internals& impl = *this->Impl;
  {
    // Built once, before any query of many threads (VTK's filters call BuildLocator first; this covers
    // a caller that did not).
    std::lock_guard<std::mutex> lock(impl.PointMutex);
    vtkUnstructuredGrid* grid = this->Grid();
    if (!impl.CheckReference || !grid || impl.MeshStale(grid) || impl.CheckMeshTime.GetMTime() < impl.MeshTime.GetMTime())
    {
      // Said once per data set: a filter calls FindCell for every point.
      if (grid && impl.FindCellFailed.GetMTime() > impl.DataSetTime.GetMTime() &&
        impl.FindCellFailed.GetMTime() > grid->GetMTime())
        return -1;
      // FindCell answers on the host whatever the method: where the method's own structures fail (a
      // kernel's float range, say) the converted mesh still answers.
      this->TryBuildLocator();
      try
      {
        if (!grid || impl.MeshStale(grid))
          throw std::runtime_error(impl.LastError);
        impl.EnsureCheckMesh(grid);
        impl.CheckReference = std::make_unique<rqv::reference::ReferenceLocator>(impl.CheckMesh);
      }
      catch (const std::exception& e)
      {
        impl.FindCellFailed.Modified();
        vtkErrorMacro(<< "FindCell: " << e.what());
        return -1;
      }
    }
  }
  const rqv::reference::CellLocation where = impl.CheckReference->locate(x);
  if (where.cell < 0)
    return -1;
  const vtkIdType id = impl.VTKCell(where.cell);
  thread_local vtkNew<vtkGenericCell> own;
  vtkGenericCell* generic = cell ? cell : own.GetPointer();
  this->DataSet->GetCell(id, generic);
  double closest[3], dist2 = 0, w[VTK_CELL_SIZE];
  generic->EvaluatePosition(x, closest, subId, pcoords, dist2, weights ? weights : w);
  return id;
}

const char* vtkRayQueryLocator::GetMethodNames()
{
  return "auto, bvh, rt-bvh, rep-faces, shared-faces, shared-bilinear-faces, host, reference";
}

bool vtkRayQueryIsMethodName(const std::string& name)
{
  const std::string names = std::string(", ") + vtkRayQueryLocator::GetMethodNames() + ",";
  return names.find(", " + name + ",") != std::string::npos;
}

namespace
{

std::string noDeviceWarning(const std::string& error)
{
  return "no usable Vulkan device (" + error + "): auto locates and samples with host";
}

vtkDataArray* selectArray(vtkUnstructuredGrid* grid, const char* name, int requested, rqv::ScalarAssociation& association)
{
  if (name && *name)
  {
    if (requested == vtkDataObject::FIELD_ASSOCIATION_CELLS)
    {
      association = rqv::ScalarAssociation::Cells;
      return grid->GetCellData()->GetArray(name);
    }
    association = rqv::ScalarAssociation::Points;
    return grid->GetPointData()->GetArray(name);
  }
  if (vtkDataArray* a = grid->GetPointData()->GetScalars())
  {
    association = rqv::ScalarAssociation::Points;
    return a;
  }
  association = rqv::ScalarAssociation::Cells;
  return grid->GetCellData()->GetScalars();
}

} // namespace

int vtkRayQueryLocator::TryBuildLocator()
{
  Internals& impl = *this->Impl;
  impl.LastError.clear();
  vtkUnstructuredGrid* grid = this->Grid();
  if (!grid)
  {
    impl.LastError = "no data set";
    return 0;
  }
  try
  {
    std::string name = this->Method ? this->Method : "auto";
    if (!vtkRayQueryIsMethodName(name))
    {
      impl.LastError = "unknown method '" + name + "'; methods are " + GetMethodNames();
      return 0;
    }
    if (name == "auto" && impl.AutoRunsHost()) // no device: warned with the grid's conversion warnings below
      name = "host";
    impl.UseReference = name == "reference";
    impl.UseHost = name == "host";
    if (impl.MeshStale(grid))
    {
      impl.Scene.reset();
      impl.Reference.reset();
      impl.Host.reset();
      impl.Mesh = rqv::Mesh();
      impl.Scalars.Valid = false;
      impl.HasResolvedMethod = false;
    }
    const bool needMesh = (impl.UseReference && !impl.Reference) || (impl.UseHost && !impl.Host) ||
      (!impl.OnHost() && !impl.Scene);
    if (needMesh && impl.Mesh.cellCount() == 0)
    {
      this->InvokeEvent(vtkCommand::StartEvent);
      vtkRayQueryConvertedMesh converted = vtkRayQueryConvertGrid(grid);
      if (!converted.Error.empty())
      {
        impl.LastError = converted.Error;
        return 0;
      }
      impl.Warnings.clear();
      if (!impl.DeviceError.empty())
        converted.Warnings.insert(converted.Warnings.begin(), noDeviceWarning(impl.DeviceError));
      for (const std::string& w : converted.Warnings)
      {
        impl.Warnings += w + "\n";
        vtkWarningMacro(<< w);
      }
      impl.VTKCellIds = std::move(converted.VTKCellIds);
      impl.IdentityCells = true;
      for (std::size_t c = 0; impl.IdentityCells && c < impl.VTKCellIds.size(); ++c)
        impl.IdentityCells = impl.VTKCellIds[c] == vtkIdType(c);
      impl.Mesh = std::move(converted.Mesh);
      impl.MeshTime.Modified();
      this->InvokeEvent(vtkCommand::EndEvent);
    }
    if (impl.UseReference)
    {
      if (!impl.Reference)
      {
        impl.Mesh.validate();
        impl.Reference = std::make_unique<rqv::reference::ReferenceLocator>(impl.Mesh);
      }
      impl.ResolvedName = "reference";
      impl.HasResolvedMethod = true;
      return 1;
    }
    if (impl.UseHost)
    {
      if (!impl.Host)
      {
        impl.Mesh.validate();
        impl.Host = std::make_unique<rqv::HostLocator>(impl.Mesh);
      }
      impl.ResolvedName = "host";
      impl.HasResolvedMethod = true;
      return 1;
    }
    if (!impl.Scene)
    {
      if (!impl.Device)
        impl.Device = rqv::Device::shared();
      impl.Scene = std::make_unique<rqv::Scene>(impl.Device, impl.Mesh);
      impl.Scene->setProgress([this](double fraction, const char*) {
        double f = fraction;
        this->InvokeEvent(vtkCommand::ProgressEvent, &f);
      });
      impl.Scalars.Valid = false;
      if (!impl.Reference && !impl.Host)
        impl.Mesh = rqv::Mesh(); // the scene holds its own copy
    }
    impl.ResolvedMethod = name == "auto" ? rqv::kAutoMethod : rqv::parseMethod(name);
    impl.ResolvedName = rqv::methodName(impl.ResolvedMethod);
    // A shared-face method asked for by name on a scene where it cannot be exact: say so once (those two
    // share the faces anyway; rep-faces would have to share them only to find out).
    std::string inexact;
    if (impl.ResolvedMethod == rqv::Method::SharedFaces || impl.ResolvedMethod == rqv::Method::SharedBilinearFaces)
      inexact = rqv::whyInexact(*impl.Scene, impl.ResolvedMethod);
    inexact = inexact.empty() ? "" : impl.ResolvedName + " is not exact on this mesh: " + inexact;
    if (inexact != impl.MethodWarning && !inexact.empty())
      vtkWarningMacro(<< inexact);
    impl.MethodWarning = inexact;
    impl.HasResolvedMethod = true;
    return 1;
  }
  catch (const std::exception& e)
  {
    impl.LastError = e.what();
    return 0;
  }
}

const char* vtkRayQueryLocator::GetResolvedMethod()
{
  return this->Impl->HasResolvedMethod ? this->Impl->ResolvedName.c_str() : "";
}

namespace
{

std::vector<double> pointsToDoubles(vtkPoints* points)
{
  const vtkIdType n = points->GetNumberOfPoints();
  std::vector<double> xyz(3 * std::size_t(n));
  for (vtkIdType i = 0; i < n; ++i)
    points->GetPoint(i, xyz.data() + 3 * i);
  return xyz;
}

} // namespace

void vtkRayQueryLocator::Internals::EnsureCheckMesh(vtkUnstructuredGrid* grid)
{
  if (this->CheckMesh.cellCount() > 0 && this->CheckMeshTime.GetMTime() > this->MeshTime.GetMTime())
    return;
  vtkRayQueryConvertedMesh converted = vtkRayQueryConvertGrid(grid);
  if (!converted.Error.empty())
    throw std::runtime_error(converted.Error);
  this->CheckReference.reset(); // it refers to the mesh replaced here
  this->CheckHost.reset();
  this->CheckMesh = std::move(converted.Mesh);
  this->CheckMeshTime.Modified();
  this->CheckMeshHasScalars = false;
  // The degenerate-cell rule once per cell, not once per answer (the checks then solve directly).
  this->CheckDegenerate.assign(this->CheckMesh.cellCount(), 0);
  vtkSMPTools::For(0, vtkIdType(this->CheckMesh.cellCount()), [&](vtkIdType b, vtkIdType e) {
    for (vtkIdType c = b; c < e; ++c)
      this->CheckDegenerate[std::size_t(c)] = rqv::reference::isDegenerate(this->CheckMesh, std::size_t(c)) ? 1 : 0;
  });
  vtkBoundingBox box;
  for (std::size_t i = 0; i < this->CheckMesh.pointCount(); ++i)
    box.AddPoint(this->CheckMesh.points.data() + 3 * i);
  box.GetBounds(this->CheckBox);
}

void vtkRayQueryLocator::Internals::CorrectAnswers(vtkUnstructuredGrid* grid, const double* xyz, std::size_t n,
  std::int64_t* cells, double* pcoords, float* values)
{
  this->LastCorrected = 0;
  this->LastChecked = 0;
  this->LastCheckSeconds = 0;
  if (!this->Correct || this->OnHost() || n == 0)
    return;
  const rqv::Stopwatch watch;
  this->EnsureCheckMesh(grid);
  const rqv::Mesh& mesh = this->CheckMesh;
  const double* box = this->CheckBox;
  auto inBox = [box](const double* p) {
    return p[0] >= box[0] && p[0] <= box[1] && p[1] >= box[2] && p[1] <= box[3] && p[2] >= box[4] && p[2] <= box[5];
  };
  // Suspects: an answer the double test rejects, or no answer inside the box.
  std::vector<unsigned char> suspect(n, 0);
  vtkSMPTools::For(0, vtkIdType(n), [&](vtkIdType b, vtkIdType e) {
    for (vtkIdType i = b; i < e; ++i)
    {
      const double* p = xyz + 3 * i;
      if (cells[i] < 0)
      {
        suspect[i] = inBox(p) ? 1 : 0;
        continue;
      }
      rqv::reference::CellLocation where;
      const std::size_t c = std::size_t(cells[i]);
      // The kernel's coordinates start Newton where it has one (hexes, wedges, pyramids).
      if (!this->CheckDegenerate[c] &&
        rqv::reference::evaluateSoundPosition(mesh, c, p, where, pcoords ? pcoords + 3 * i : nullptr))
      {
        if (pcoords)
          std::copy_n(where.pcoords, 3, pcoords + 3 * i);
      }
      else
        suspect[i] = 1;
    }
  });
  std::vector<std::size_t> again;
  for (std::size_t i = 0; i < n; ++i)
    if (suspect[i])
      again.push_back(i);
  if (!again.empty())
  {
    if (!this->CheckHost)
      this->CheckHost = std::make_unique<rqv::HostLocator>(mesh);
    std::vector<double> points(3 * again.size()), found(pcoords ? 3 * again.size() : 0);
    std::vector<std::int64_t> ids(again.size());
    for (std::size_t j = 0; j < again.size(); ++j)
      std::copy_n(xyz + 3 * again[j], 3, points.data() + 3 * j);
    this->CheckHost->locate(points.data(), again.size(), ids.data(), pcoords ? found.data() : nullptr);
    for (std::size_t j = 0; j < again.size(); ++j)
    {
      const std::size_t i = again[j];
      this->LastCorrected += ids[j] != cells[i] ? 1 : 0;
      cells[i] = ids[j];
      if (pcoords)
        std::copy_n(found.data() + 3 * j, 3, pcoords + 3 * i);
    }
  }
  if (values && pcoords) // (values are asked for with the coordinates they are interpolated at)
  {
    if (!this->CheckMeshHasScalars)
    {
      this->CheckMesh.scalars = this->CheckScalars;
      this->CheckMesh.association = this->CheckAssociation;
      this->CheckMeshHasScalars = true;
    }
    // The values in double from the (checked) cells: the kernels' own are float.
    vtkSMPTools::For(0, vtkIdType(n), [&](vtkIdType b, vtkIdType e) {
      for (vtkIdType i = b; i < e; ++i)
      {
        rqv::reference::CellLocation where;
        where.cell = cells[i];
        if (where.cell >= 0)
        {
          std::copy_n(pcoords + 3 * i, 3, where.pcoords);
          rqv::reference::shapeFunctions(mesh.cellType(std::size_t(where.cell)), where.pcoords, where.weights);
        }
        values[i] = static_cast<float>(rqv::reference::interpolateScalars(mesh, where));
      }
    });
  }
  this->LastChecked = static_cast<std::int64_t>(n);
  this->LastCheckSeconds = watch.seconds();
}

#define RQV_TRY(body)                                                                                        \
  try                                                                                                        \
  {                                                                                                          \
    body                                                                                                     \
  }                                                                                                          \
  catch (const std::exception& e)                                                                            \
  {                                                                                                          \
    this->Impl->LastError = e.what();                                                                        \
    vtkErrorMacro(<< e.what());                                                                              \
    return 0;                                                                                                \
  }

namespace
{
// The batch calls' arguments: the error that a missing one makes, or empty.
std::string missingArgument(const void* points, const void* cellIds, bool pcoordsMissing)
{
  return !points ? "no points given" : !cellIds ? "no array for the cell ids given"
    : pcoordsMissing ? "no array for the parametric coordinates given" : "";
}
} // namespace

int vtkRayQueryLocator::FindCells(vtkPoints* points, vtkIdTypeArray* cellIds)
{
  const std::string missing = missingArgument(points, cellIds, false);
  if (missing.empty())
    return this->LocatePoints(points, cellIds, nullptr);
  this->Impl->LastError = "FindCells: " + missing;
  vtkErrorMacro(<< this->Impl->LastError);
  return 0;
}

int vtkRayQueryLocator::FindCellsAndParametricCoordinates(
  vtkPoints* points, vtkIdTypeArray* cellIds, vtkDoubleArray* pcoords)
{
  const std::string missing = missingArgument(points, cellIds, !pcoords);
  if (missing.empty())
    return this->LocatePoints(points, cellIds, pcoords);
  this->Impl->LastError = "FindCellsAndParametricCoordinates: " + missing;
  vtkErrorMacro(<< this->Impl->LastError);
  return 0;
}

int vtkRayQueryLocator::LocatePoints(vtkPoints* points, vtkIdTypeArray* cellIds, vtkDoubleArray* pcoords)
{
  if (!this->TryBuildLocator())
  {
    vtkErrorMacro(<< this->Impl->LastError);
    return 0;
  }
  RQV_TRY({
    Internals& impl = *this->Impl;
    const std::vector<double> xyz = pointsToDoubles(points);
    const std::size_t n = xyz.size() / 3;
    std::vector<std::int64_t> cells(n);
    double* pc = nullptr;
    if (pcoords)
    {
      pcoords->SetNumberOfComponents(3);
      pcoords->SetNumberOfTuples(vtkIdType(n));
      pc = pcoords->GetPointer(0);
    }
    if (impl.OnHost())
      impl.HostQuery(xyz.data(), n, cells.data(), pc, nullptr);
    else
    {
      if (pc)
        impl.Scene->locateParametric(impl.ResolvedMethod, xyz.data(), n, cells.data(), pc);
      else
        impl.Scene->locate(impl.ResolvedMethod, xyz.data(), n, cells.data());
      impl.CorrectAnswers(this->Grid(), xyz.data(), n, cells.data(), pc);
    }
    cellIds->SetNumberOfComponents(1);
    cellIds->SetNumberOfTuples(vtkIdType(n));
    for (std::size_t i = 0; i < n; ++i)
      cellIds->SetValue(vtkIdType(i), impl.VTKCell(cells[i]));
  })
  return 1;
}

int vtkRayQueryLocator::UpdateScalars(vtkDataArray* array, int requestedAssociation)
{
  if (!this->TryBuildLocator())
    return 0;
  Internals& impl = *this->Impl;
  if (!array)
  {
    impl.LastError = "no scalar array";
    return 0;
  }
  const rqv::ScalarAssociation association = requestedAssociation == vtkDataObject::FIELD_ASSOCIATION_CELLS
    ? rqv::ScalarAssociation::Cells
    : rqv::ScalarAssociation::Points;
  RQV_TRY({
    // The scalars live in the scene for the kernels and in the mesh for the host methods: kept while the
    // same array (unchanged since), association, component and holder.
    auto& kept = impl.Scalars;
    if (kept.Valid && kept.Array == array && kept.Association == int(association) &&
      kept.Component == this->ScalarComponent && kept.OnHost == impl.OnHost() &&
      array->GetMTime() < kept.Time.GetMTime())
      return 1;
    std::vector<float> scalars;
    std::string error;
    const vtkIdType tuples = association == rqv::ScalarAssociation::Cells ? this->Grid()->GetNumberOfCells()
                                                                          : this->Grid()->GetNumberOfPoints();
    if (!vtkRayQueryConvertScalars(array, this->ScalarComponent, association, tuples, impl.VTKCellIds, scalars, error))
    {
      impl.LastError = error;
      vtkErrorMacro(<< error);
      return 0;
    }
    const bool all = this->ScalarComponent == vtkRayQueryAllComponents;
    if (all && impl.OnHost())
    {
      impl.LastError = "every component of an array: for the Vulkan marcher only";
      return 0;
    }
    if (!all && !impl.OnHost())
    {
      impl.CheckScalars = scalars; // the corrected samples' values (CorrectAnswers)
      impl.CheckAssociation = association;
      impl.CheckMeshHasScalars = false;
    }
    if (all)
      impl.Scene->setScalars(std::move(scalars), association, static_cast<std::uint32_t>(array->GetNumberOfComponents()));
    else if (impl.OnHost())
    {
      impl.Mesh.scalars = std::move(scalars);
      impl.Mesh.association = association;
    }
    else
      impl.Scene->setScalars(std::move(scalars), association);
    kept.Array = array;
    kept.Association = int(association);
    kept.Component = this->ScalarComponent;
    kept.OnHost = impl.OnHost();
    kept.Valid = true;
    kept.Time.Modified();
  })
  return 1;
}

int vtkRayQueryLocator::SampleScalars(vtkPoints* points, vtkFloatArray* values)
{
  if (!(points && values))
  {
    this->Impl->LastError =
      std::string("SampleScalars: ") + (points ? "no array for the values given" : "no points given");
    vtkErrorMacro(<< this->Impl->LastError);
    return 0;
  }
  if (!this->TryBuildLocator())
  {
    vtkErrorMacro(<< this->Impl->LastError);
    return 0;
  }
  Internals& impl = *this->Impl;
  rqv::ScalarAssociation association = rqv::ScalarAssociation::Points;
  vtkDataArray* array = selectArray(this->Grid(), this->ScalarArrayName, this->ScalarAssociation, association);
  if (!array)
  {
    impl.LastError = std::string("no scalar array") +
      (this->ScalarArrayName ? std::string(" named ") + this->ScalarArrayName : std::string());
    vtkErrorMacro(<< impl.LastError);
    return 0;
  }
  if (!this->UpdateScalars(array,
        association == rqv::ScalarAssociation::Cells ? vtkDataObject::FIELD_ASSOCIATION_CELLS
                                                     : vtkDataObject::FIELD_ASSOCIATION_POINTS))
    return 0;
  RQV_TRY({
    const std::vector<double> xyz = pointsToDoubles(points);
    const std::size_t n = xyz.size() / 3;
    values->SetNumberOfComponents(1);
    values->SetNumberOfTuples(vtkIdType(n));
    if (impl.OnHost())
      impl.HostQuery(xyz.data(), n, nullptr, nullptr, values->GetPointer(0));
    else if (!impl.Correct)
      impl.Scene->sample(impl.ResolvedMethod, xyz.data(), n, values->GetPointer(0));
    else
    {
      // The cells and coordinates by the kernels, checked; the values in double from them.
      std::vector<std::int64_t> cells(n);
      std::vector<double> pcoords(3 * n);
      impl.Scene->locateParametric(impl.ResolvedMethod, xyz.data(), n, cells.data(), pcoords.data());
      impl.CorrectAnswers(this->Grid(), xyz.data(), n, cells.data(), pcoords.data(), values->GetPointer(0));
    }
  })
  return 1;
}

vtkIdType vtkRayQueryLocator::GetLastCorrectedCount()
{
  return static_cast<vtkIdType>(this->Impl->LastCorrected);
}

double vtkRayQueryLocator::GetLastCorrectionSeconds()
{
  return this->Impl->LastCheckSeconds;
}

const char* vtkRayQueryLocator::GetLastError()
{
  return this->Impl->LastError.c_str();
}

const char* vtkRayQueryLocator::GetWarnings()
{
  Internals& impl = *this->Impl;
  impl.AllWarnings = impl.Warnings + (impl.MethodWarning.empty() ? "" : impl.MethodWarning + "\n");
  return impl.AllWarnings.c_str();
}

const char* vtkRayQueryLocator::GetMemoryReport()
{
  Internals& impl = *this->Impl;
  impl.MemoryText.clear();
  if (!impl.HasResolvedMethod) // a getter reports the last build and builds nothing
    return impl.MemoryText.c_str();
  if (impl.OnHost())
  {
    // Host memory, not device memory: the host locator's copy of the mesh, grid, neighbours and flags.
    impl.Memory = rqv::MemoryReport{};
    if (impl.Host)
    {
      impl.Memory.finalBytes = impl.Memory.peakBytes = impl.Host->memoryBytes();
      impl.MemoryText = "host memory: " + std::to_string(impl.Host->memoryBytes()) + " bytes";
    }
    return impl.MemoryText.c_str();
  }
  try
  {
    const rqv::Output output = !impl.Scalars.Valid ? rqv::Output::CellId : rqv::Output::Scalar;
    impl.Memory = impl.Scene->memory(impl.ResolvedMethod, output);
    impl.MemoryText = impl.Memory.describe();
  }
  catch (const std::exception& e)
  {
    impl.LastError = e.what();
  }
  return impl.MemoryText.c_str();
}

vtkTypeUInt64 vtkRayQueryLocator::GetMemoryFinalBytes()
{
  this->GetMemoryReport();
  return this->Impl->Memory.finalBytes;
}

vtkTypeUInt64 vtkRayQueryLocator::GetMemoryPeakBytes()
{
  this->GetMemoryReport();
  return this->Impl->Memory.peakBytes;
}

const char* vtkRayQueryLocator::GetSpecialisation(int output)
{
  Internals& impl = *this->Impl;
  impl.SpecialisationText.clear();
  if (!impl.HasResolvedMethod) // a getter reports the last build and builds nothing
    return impl.SpecialisationText.c_str();
  if (impl.OnHost())
  {
    impl.SpecialisationText = impl.UseHost
      ? "no kernel: host, C++ on " + std::to_string(impl.Host ? impl.Host->threadCount() : 0) + " threads"
      : std::string("no kernel: reference, C++ on one thread");
    return impl.SpecialisationText.c_str();
  }
  const rqv::Output o = output == SCALAR ? rqv::Output::Scalar
    : output == PARAMETRIC               ? rqv::Output::Parametric
                                         : rqv::Output::CellId;
  impl.SpecialisationText = impl.Scene->specialisation(impl.ResolvedMethod, o).describe();
  return impl.SpecialisationText.c_str();
}

const char* vtkRayQueryLocator::GetDeviceDescription()
{
  Internals& impl = *this->Impl;
  impl.DeviceText.clear();
  if (impl.AcquireDevice())
    impl.DeviceText = impl.Device->info().describe() + ", " + rqv::rayPathName(impl.Device->rayPath());
  else
    impl.LastError = impl.DeviceError;
  return impl.DeviceText.c_str();
}

double vtkRayQueryLocator::GetLastKernelSeconds()
{
  if (this->Impl->OnHost())
    return this->Impl->HostSeconds;
  return this->Impl->Scene ? this->Impl->Scene->lastKernelSeconds() : 0.0;
}

void vtkRayQueryLocator::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "DataSet: " << this->DataSet << "\n";
  os << indent << "Method: " << (this->Method ? this->Method : "(none)") << "\n";
  os << indent << "ResolvedMethod: " << this->GetResolvedMethod() << "\n";
  os << indent << "ScalarArrayName: " << (this->ScalarArrayName ? this->ScalarArrayName : "(active)") << "\n";
  os << indent << "ScalarAssociation: " << this->ScalarAssociation << "\n";
  os << indent << "ScalarComponent: " << this->ScalarComponent << "\n";
}

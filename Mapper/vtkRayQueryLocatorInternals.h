// Internal to the module (not wrapped): what the mapper and the probe filter share with the locator.
#ifndef vtkRayQueryLocatorInternals_h
#define vtkRayQueryLocatorInternals_h

#include "Kernels/Scene.h"
#include "Kernels/Stopwatch.h"
#include "Kernels/host/HostLocator.h"
#include "Kernels/reference/CpuReference.h"
#include "vtkRayQueryMeshConversion.h"

#include <vtkDataArray.h>
#include <vtkSmartPointer.h>
#include <vtkTimeStamp.h>
#include <vtkType.h>
#include <vtkUnstructuredGrid.h>
#include <vtkWeakPointer.h>

#include <memory>
#include <mutex>
#include <string>

// Whether `name` is one of vtkRayQueryLocator::GetMethodNames() (the locator's and the mapper's check).
bool vtkRayQueryIsMethodName(const std::string& name);

struct vtkRayQueryLocator::Internals
{
  std::shared_ptr<rqv::Device> Device;
  std::string DeviceError; // why no Vulkan device could be made ("auto" then runs host)
  bool Rendering = false;  // set by the mapper: its "auto" must be a kernel (the marcher is one)

  // Whether "auto" means host: where there is no Vulkan device, and for point queries where the only one is
  // a CPU (lavapipe: every ray-query method is slower there than host; BENCHMARKS.md, "Host locator").
  bool AutoRunsHost() { return !this->AcquireDevice() || (!this->Rendering && this->Device->info().isCpu); }

  // The process's Vulkan device, made on first use; false (DeviceError says why) where there is none. A
  // failure is kept: the device is not sought again.
  bool AcquireDevice()
  {
    if (!this->Device && this->DeviceError.empty())
    {
      try
      {
        this->Device = rqv::Device::shared();
      }
      catch (const std::exception& e)
      {
        this->DeviceError = e.what();
      }
    }
    return this->Device != nullptr;
  }
  std::unique_ptr<rqv::Scene> Scene;
  // Methods on the host, no Vulkan: "reference" (the double-precision CPU reference: tests) and "host"
  // (Kernels/host: the reference's tests, walked across faces on every thread; fast on CPU-only machines).
  rqv::Mesh Mesh; // the converted grid, kept only while a host method needs it
  std::unique_ptr<rqv::reference::ReferenceLocator> Reference;
  std::unique_ptr<rqv::HostLocator> Host;
  bool UseReference = false, UseHost = false;
  bool OnHost() const { return this->UseReference || this->UseHost; }
  double HostSeconds = 0; // wall time of the last host method's location (its "kernel")
  std::vector<vtkIdType> VTKCellIds; // mesh cell -> VTK cell
  bool IdentityCells = false;         // VTKCellIds[c] == c for every c (no cells skipped): no read needed
  // Cached state by build time, as VTK's locators keep it: the mesh is stale once the locator names another
  // data set (SetDataSet) or the grid changes after the mesh was converted from it.
  vtkTimeStamp DataSetTime; // SetDataSet named another data set
  vtkTimeStamp FindCellFailed; // FindCell could not prepare (said once, until the data set changes)
  vtkTimeStamp MeshTime;    // Mesh, VTKCellIds (and the scene or host structures) converted from the grid
  bool MeshStale(vtkUnstructuredGrid* grid) const
  {
    return this->MeshTime.GetMTime() < this->DataSetTime.GetMTime() || this->MeshTime.GetMTime() < grid->GetMTime();
  }
  // The scalars the scene (kernels) or the mesh (host methods) holds: from which array, association and
  // component, and when they were converted; Valid false while none are.
  struct ScalarSource
  {
    vtkWeakPointer<vtkDataArray> Array;
    int Association = -1, Component = 0;
    bool OnHost = false, Valid = false;
    vtkTimeStamp Time;
  } Scalars;
  rqv::Method ResolvedMethod = rqv::Method::Bvh;
  bool HasResolvedMethod = false;
  std::string LastError, Warnings, MemoryText, SpecialisationText, DeviceText, ResolvedName;
  std::string MethodWarning, AllWarnings; // the method's own warning (whyInexact); Warnings and it together
  rqv::MemoryReport Memory;

  // The kernels' answers are float (and the face methods' approximate): each one is checked in double by
  // the cell's own test (rqv::reference::evaluatePosition), and each point whose answer fails it, or that
  // no cell took though it lies in the mesh's box, is located again by the host method, so that the
  // locator's answers are the host's (exact). Correct is on for users; measurements of the kernels alone
  // turn it off (this header is internal).
  bool Correct = true;
  std::int64_t LastCorrected = 0;   // answers the last call's check changed
  std::int64_t LastChecked = 0;     // points it checked
  double LastCheckSeconds = 0;
  rqv::Mesh CheckMesh;              // the converted grid (and scalars) for the checks, made on first use
  std::vector<unsigned char> CheckDegenerate; // per cell of CheckMesh: of no volume (holds no point)
  vtkTimeStamp CheckMeshTime;       // CheckMesh converted
  double CheckBox[6] = { 0, 0, 0, 0, 0, 0 };
  std::unique_ptr<rqv::HostLocator> CheckHost; // made when a first answer fails
  std::unique_ptr<rqv::reference::ReferenceLocator> CheckReference; // FindCell's, on CheckMesh
  std::mutex PointMutex;            // FindCell's first call builds CheckReference
  vtkSmartPointer<vtkUnstructuredGrid> Converted; // a data set of another type, as a grid
  vtkTimeStamp ConvertedTime;       // Converted made from the data set
  // CheckMesh made (or remade, where the grid changed) from `grid`.
  void EnsureCheckMesh(vtkUnstructuredGrid* grid);
  std::vector<float> CheckScalars;  // the kernels' scalars (one component), for corrected samples
  rqv::ScalarAssociation CheckAssociation = rqv::ScalarAssociation::None;
  bool CheckMeshHasScalars = false; // CheckScalars copied into CheckMesh
  // Checks and corrects the kernels' answers for the n points xyz in place (mesh cell ids; pcoords may be
  // null, else refined to the double solve); values (may be null; needs pcoords): interpolated again in
  // double from the check's scalars for every point.
  void CorrectAnswers(vtkUnstructuredGrid* grid, const double* xyz, std::size_t n, std::int64_t* cells,
    double* pcoords, float* values = nullptr);

  // The VTK cell of a mesh cell (-1 stays -1).
  vtkIdType VTKCell(std::int64_t meshCell) const
  {
    return meshCell < 0 ? -1 : this->IdentityCells ? vtkIdType(meshCell) : this->VTKCellIds[static_cast<std::size_t>(meshCell)];
  }

  // A host method's answers in the same form as the kernels' (mesh cell ids; any output may be null), timed
  // into HostSeconds. spatialOrder: the points are already in Morton order (host does not sort them again).
  // localCells (may be null; host only, else every entry kNoCell): the host locator's own cell of each
  // answer (rqv::HostLocator::locate).
  void HostQuery(const double* xyz, std::size_t n, std::int64_t* cells, double* pcoords, float* values,
    bool spatialOrder = false, std::uint32_t* localCells = nullptr)
  {
    const rqv::Stopwatch watch;
    if (this->UseHost)
    {
      // Cell data needs only the cell: no parametric coordinates (so no Newton where the walk is sure).
      const bool interpolate = values && this->Mesh.association == rqv::ScalarAssociation::Points;
      std::vector<std::int64_t> found(cells ? 0 : n);
      std::vector<double> parametric(pcoords || !interpolate ? 0 : 3 * n);
      std::int64_t* c = cells ? cells : found.data();
      double* pc = pcoords ? pcoords : interpolate ? parametric.data() : nullptr;
      this->Host->locate(xyz, n, c, pc, spatialOrder, localCells);
      for (std::size_t i = 0; values && i < n; ++i)
      {
        rqv::reference::CellLocation where;
        where.cell = c[i];
        if (where.cell >= 0 && interpolate)
          rqv::reference::shapeFunctions(this->Mesh.cellType(std::size_t(where.cell)), pc + 3 * i, where.weights);
        values[i] = static_cast<float>(rqv::reference::interpolateScalars(this->Mesh, where));
      }
    }
    else
      for (std::size_t i = 0; i < n; ++i)
      {
        if (localCells)
          localCells[i] = rqv::HostLocator::kNoCell;
        const rqv::reference::CellLocation where = this->Reference->locate(&xyz[3 * i]);
        if (cells)
          cells[i] = where.cell;
        if (pcoords)
          for (int a = 0; a < 3; ++a)
            pcoords[3 * i + a] = where.pcoords[a];
        if (values)
          values[i] = static_cast<float>(this->Reference->interpolate(where));
      }
    this->HostSeconds = watch.seconds();
  }
};

#endif

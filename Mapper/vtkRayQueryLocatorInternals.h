// Internal to the module (not wrapped): what the mapper and the probe filter share with the locator.
#ifndef vtkRayQueryLocatorInternals_h
#define vtkRayQueryLocatorInternals_h

#include "Kernels/Scene.h"
#include "Kernels/reference/CpuReference.h"
#include "vtkRayQueryMeshConversion.h"

#include <vtkType.h>

#include <memory>
#include <string>

struct vtkRayQueryLocator::Internals
{
  std::shared_ptr<rqv::Device> Device;
  std::unique_ptr<rqv::Scene> Scene;
  // Method "reference": the double-precision CPU reference, no Vulkan (tests; a fallback without a device).
  rqv::Mesh Mesh; // the converted grid, kept only while the reference needs it
  std::unique_ptr<rqv::reference::ReferenceLocator> Reference;
  bool UseReference = false;
  std::vector<vtkIdType> VTKCellIds; // mesh cell -> VTK cell
  vtkMTimeType GridTime = 0;          // grid MTime the scene was built from
  vtkUnstructuredGrid* GridBuiltFrom = nullptr;
  std::string ScalarKey;              // array + association + component + array MTime of the scalars
  rqv::Method ResolvedMethod = rqv::Method::Bvh;
  bool HasResolvedMethod = false;
  std::string LastError, Warnings, MemoryText, SpecialisationText, DeviceText, ResolvedName;
  rqv::MemoryReport Memory;

  // The reference's answers in the same form as the kernels' (mesh cell ids; any output may be null).
  void ReferenceQuery(const std::vector<double>& xyz, std::int64_t* cells, double* pcoords, float* values) const
  {
    const std::size_t n = xyz.size() / 3;
    for (std::size_t i = 0; i < n; ++i)
    {
      const rqv::reference::CellLocation where = this->Reference->locate(&xyz[3 * i]);
      if (cells)
        cells[i] = where.cell;
      if (pcoords)
        for (int a = 0; a < 3; ++a)
          pcoords[3 * i + a] = where.pcoords[a];
      if (values)
        values[i] = static_cast<float>(this->Reference->interpolate(where));
    }
  }
};

#endif

// Internal to the module (not wrapped): what the mapper and the probe filter share with the locator.
#ifndef vtkRayQueryLocatorInternals_h
#define vtkRayQueryLocatorInternals_h

#include "Kernels/Scene.h"
#include "vtkRayQueryMeshConversion.h"

#include <vtkType.h>

#include <memory>
#include <string>

struct vtkRayQueryLocator::Internals
{
  std::shared_ptr<rqv::Device> Device;
  std::unique_ptr<rqv::Scene> Scene;
  std::vector<vtkIdType> VTKCellIds; // mesh cell -> VTK cell
  vtkMTimeType GridTime = 0;          // grid MTime the scene was built from
  vtkUnstructuredGrid* GridBuiltFrom = nullptr;
  std::string ScalarKey;              // array + association + component + array MTime of the scalars
  rqv::Method ResolvedMethod = rqv::Method::Bvh;
  bool HasResolvedMethod = false;
  std::string LastError, Warnings, MemoryText, SpecialisationText, DeviceText, ResolvedName;
  rqv::MemoryReport Memory;
};

#endif

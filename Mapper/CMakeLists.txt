# Mapper/: the VTK module (ParaView 5.11's VTK), Python-wrapped as the package `rayqueryvolume`.
set(classes
  vtkRayQueryLocator
  vtkRayQueryMeshSource
  vtkRayQueryProbeFilter
  vtkUnstructuredGridVolumeRayQueryMapper)
set(private_sources
  vtkRayQueryImageDisplay.cxx
  vtkRayQueryMeshConversion.cxx
  vtkRayQueryProbeCells.cxx)
set(private_headers
  vtkRayQueryImageDisplay.h
  vtkRayQueryLocatorInternals.h
  vtkRayQueryCellTypes.h
  vtkRayQueryMeshConversion.h
  vtkRayQueryProbeCells.h
  vtkRayQueryProbeJobs.h)

vtk_module_add_module(RayQueryVolume::RayQueryVolume
  CLASSES ${classes}
  SOURCES ${private_sources}
  PRIVATE_HEADERS ${private_headers})
vtk_module_link(RayQueryVolume::RayQueryVolume PRIVATE rqv_kernels rqv_host rqv_procedural)
vtk_module_include(RayQueryVolume::RayQueryVolume PRIVATE "${PROJECT_SOURCE_DIR}")

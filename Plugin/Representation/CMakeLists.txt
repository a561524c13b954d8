# The representation's VTK module, built by paraview_add_plugin (Plugin/CMakeLists.txt), which also
# ClientServer-wraps it and compiles the proxy XML attached here into the plugin.
vtk_module_add_module(RayQueryVolume::RayQueryVolumeRepresentation
  CLASSES vtkRayQueryVolumeRepresentation)
paraview_add_server_manager_xmls(
  XMLS RayQueryVolumeRepresentation.xml)

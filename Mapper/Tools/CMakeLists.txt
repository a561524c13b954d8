# Command-line tools over the VTK module.
add_executable(rqv-query rqv-query.cxx ReadGrid.cxx)
target_link_libraries(rqv-query PRIVATE RayQueryVolume::RayQueryVolume
  VTK::IOLegacy VTK::IOXML VTK::IOExodus VTK::FiltersCore)
add_executable(rqv-demo rqv-demo.cxx)
target_link_libraries(rqv-demo PRIVATE RayQueryVolume::RayQueryVolume VTK::RenderingCore VTK::RenderingOpenGL2
  VTK::RenderingVolumeOpenGL2 VTK::IOImage)
# The OpenGL implementations register by VTK's object factories: initialised in the executable, as VTK's
# own applications do (the module's library leaves that to whoever links it; Python's vtkmodules and
# ParaView do it themselves).
vtk_module_autoinit(TARGETS rqv-demo MODULES VTK::RenderingOpenGL2 VTK::RenderingVolumeOpenGL2)

# Command-line tools over the VTK module.
add_executable(rqv-query rqv-query.cxx ReadGrid.cxx)
target_link_libraries(rqv-query PRIVATE RayQueryVolume::RayQueryVolume
  VTK::IOLegacy VTK::IOXML VTK::IOExodus VTK::FiltersCore)
add_executable(rqv-demo rqv-demo.cxx)
target_link_libraries(rqv-demo PRIVATE RayQueryVolume::RayQueryVolume VTK::RenderingCore VTK::RenderingOpenGL2
  VTK::RenderingVolumeOpenGL2 VTK::IOImage)

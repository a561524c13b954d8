# The ParaView 5.11 plugin (ParaView's Examples/Plugins/Representation layout: this folder holds
# paraview.plugin and is added by paraview_plugin_build in cmake/VTK.cmake).
#
# MODULES names two VTK modules, and paraview_add_plugin ClientServer-wraps both and registers the
# wrappers when the plugin loads (its generated <plugin>_client_server_initialize):
# - RayQueryVolume::RayQueryVolumeRepresentation (Representation/), built here from MODULE_FILES: the
#   representation subclass and its proxy XML;
# - RayQueryVolume::RayQueryVolume (Mapper/), built by cmake/VTK.cmake for Python and the tools and only
#   named here. Its classes need ClientServer bindings for the "Ray Query Probe" proxy (vtkRayQueryProbeFilter
#   and what its methods return). Wrapping the module itself (vtk_module_wrap_client_server, which
#   paraview_add_plugin calls for every module it is given; the module scan ignores names that are not in
#   MODULE_FILES) gives the plugin bindings for the real class, one library for ParaView, pvpython and the
#   rayqueryvolume Python package, and no thin subclass whose name would differ from the class users know.
#   The bindings are a static library linked into the plugin only; the module's own library stays free of
#   ParaView's ClientServer code.
paraview_add_plugin(RayQueryVolumePlugin
  VERSION "${PROJECT_VERSION}"
  MODULES RayQueryVolume::RayQueryVolumeRepresentation RayQueryVolume::RayQueryVolume
  MODULE_FILES "${CMAKE_CURRENT_SOURCE_DIR}/Representation/vtk.module"
  MODULE_ARGS LICENSE_DESTINATION share/licenses/RayQueryVolume
  SERVER_MANAGER_XML RayQueryProbeFilter.xml
  XML_DOCUMENTATION OFF)

# Where the plugin library is: printed by every build of it, and written to
# <build>/paraview-plugin-path.txt for ./rqv pvpython and ./rqv paraview.
file(GENERATE OUTPUT "${CMAKE_BINARY_DIR}/paraview-plugin-path.txt"
  CONTENT "$<TARGET_FILE:RayQueryVolumePlugin>\n")
add_custom_command(TARGET RayQueryVolumePlugin POST_BUILD
  COMMAND "${CMAKE_COMMAND}" -E echo "RayQueryVolume ParaView plugin: $<TARGET_FILE:RayQueryVolumePlugin>"
  VERBATIM)

# rqv_expat_reparse_fix (see its source): preloaded by ./rqv pvpython / paraview and the ParaView tests,
# where this system's expat has reparse deferral (which VTK 9.2's XML parsing does not survive).
include(CheckSymbolExists)
find_package(EXPAT QUIET)
if (EXPAT_FOUND)
  set(CMAKE_REQUIRED_INCLUDES ${EXPAT_INCLUDE_DIRS})
  set(CMAKE_REQUIRED_LIBRARIES ${EXPAT_LIBRARIES})
  check_symbol_exists(XML_SetReparseDeferralEnabled "expat.h" RQV_EXPAT_HAS_REPARSE_DEFERRAL)
  unset(CMAKE_REQUIRED_INCLUDES)
  unset(CMAKE_REQUIRED_LIBRARIES)
endif ()
if (RQV_EXPAT_HAS_REPARSE_DEFERRAL)
  add_library(rqv_expat_reparse_fix SHARED rqv_expat_reparse_fix.c)
  target_link_libraries(rqv_expat_reparse_fix PRIVATE EXPAT::EXPAT ${CMAKE_DL_LIBS})
  set_target_properties(rqv_expat_reparse_fix PROPERTIES
    LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/lib")
  file(GENERATE OUTPUT "${CMAKE_BINARY_DIR}/paraview-preload.txt"
    CONTENT "$<TARGET_FILE:rqv_expat_reparse_fix>\n")
  install(TARGETS rqv_expat_reparse_fix LIBRARY DESTINATION "${CMAKE_INSTALL_LIBDIR}")
else ()
  file(WRITE "${CMAKE_BINARY_DIR}/paraview-preload.txt" "")
endif ()

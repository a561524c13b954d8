# ParaView 5.11 carries its own VTK 9.2: the module, its Python wrapping and the plugin are all built
# against that one VTK (never Debian's libvtk9, which cannot share a process with it).
find_package(Python3 3.11 REQUIRED COMPONENTS Interpreter Development.Module)
# RemotingViews only: a bare find_package(ParaView) asks for Qt development files.
find_package(ParaView 5.11 REQUIRED COMPONENTS RemotingViews)
find_package(VTK REQUIRED
  COMPONENTS CommonCore CommonDataModel CommonExecutionModel CommonSystem RenderingCore RenderingVolume
             RenderingOpenGL2 RenderingVolumeOpenGL2 WrappingPythonCore Python
             IOLegacy IOXML IOExodus IOImage FiltersCore
  PATHS "${ParaView_DIR}/vtk" NO_DEFAULT_PATH)
set(BUILD_SHARED_LIBS ON)

vtk_module_scan(
  MODULE_FILES "${PROJECT_SOURCE_DIR}/Mapper/vtk.module"
  REQUEST_MODULES RayQueryVolume::RayQueryVolume
  PROVIDES_MODULES rqv_vtk_modules
  ENABLE_TESTS OFF)
vtk_module_build(
  MODULES ${rqv_vtk_modules}
  INSTALL_HEADERS OFF
  LIBRARY_DESTINATION "${CMAKE_INSTALL_LIBDIR}"
  ARCHIVE_DESTINATION "${CMAKE_INSTALL_LIBDIR}"
  RUNTIME_DESTINATION "${CMAKE_INSTALL_BINDIR}"
  LICENSE_DESTINATION "${CMAKE_INSTALL_DATADIR}/licenses/RayQueryVolume"
  CMAKE_DESTINATION "${CMAKE_INSTALL_LIBDIR}/cmake/RayQueryVolume")

# `import rayqueryvolume` with build/python on sys.path (./rqv python sets that up).
set(RQV_PYTHON_DIR "${CMAKE_BINARY_DIR}/python")
vtk_module_wrap_python(
  MODULES ${rqv_vtk_modules}
  PYTHON_PACKAGE rayqueryvolume
  MODULE_DESTINATION python
  LIBRARY_DESTINATION lib
  BUILD_STATIC OFF
  INSTALL_HEADERS OFF
  TARGET RayQueryVolume::RayQueryVolumePythonModules)
file(WRITE "${RQV_PYTHON_DIR}/rayqueryvolume/__init__.py"
  "\"\"\"RayQueryVolume: point location and volume rendering of unstructured grids by ray queries.\"\"\"\n"
  "import vtkmodules.all  # noqa: F401  (ParaView's VTK: registers the types our classes derive from)\n"
  "from .vtkRayQueryVolume import *  # noqa: F401,F403\n")
install(FILES "${RQV_PYTHON_DIR}/rayqueryvolume/__init__.py" DESTINATION python/rayqueryvolume)

add_subdirectory(Mapper/Tools)
# The ParaView plugin: Plugin/paraview.plugin, built in Plugin/ (paraview_add_plugin), as in ParaView's
# Examples/Plugins (paraview_plugin_build adds the folder holding paraview.plugin as a subdirectory, so the
# file cannot sit beside this project's top-level CMakeLists.txt). The library lands in
# lib/${PARAVIEW_PLUGIN_SUBDIR}/RayQueryVolumePlugin/, in the build and in an install.
paraview_plugin_scan(
  PLUGIN_FILES "${PROJECT_SOURCE_DIR}/Plugin/paraview.plugin"
  PROVIDES_PLUGINS rqv_paraview_plugins
  ENABLE_BY_DEFAULT ON
  HIDE_PLUGINS_FROM_CACHE ON)
paraview_plugin_build(
  PLUGINS ${rqv_paraview_plugins}
  HEADERS_DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}"
  RUNTIME_DESTINATION "${CMAKE_INSTALL_BINDIR}"
  LIBRARY_DESTINATION "${CMAKE_INSTALL_LIBDIR}"
  LIBRARY_SUBDIRECTORY "${PARAVIEW_PLUGIN_SUBDIR}"
  ADD_INSTALL_RPATHS ON
  INSTALL_HEADERS OFF
  DISABLE_XML_DOCUMENTATION ON)

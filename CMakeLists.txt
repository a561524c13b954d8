cmake_minimum_required(VERSION 3.16)
project(RayQueryVolume VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if (NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif ()
# Installed (cmake --install build --prefix P): the libraries in P/lib, found from each other by RPATH, and the
# plugin in P/lib/paraview-5.11/plugins/RayQueryVolumePlugin, which stock paraview and pvpython load.
include(GNUInstallDirs)
set(CMAKE_INSTALL_RPATH "$ORIGIN")
set(CMAKE_INSTALL_RPATH_USE_LINK_PATH ON) # ParaView's VTK where it lies (not on the loader's path)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin")
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/lib")
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/lib")

# The Vulkan kernels, and the VTK/ParaView layers over them. Both are on for users; switching them off
# leaves the plain-C++ parts (mesh, procedural meshes, CPU reference) for quick work on those.
option(RQV_WITH_VULKAN "Build the Vulkan kernel library" ON)
option(RQV_WITH_VTK "Build the VTK module, its Python wrapping and the ParaView plugin" ON)

# The real VTK datasets live beside the checkout, never inside it.
get_filename_component(_rqv_default_data "${CMAKE_SOURCE_DIR}/../shared/data/vtk-data" ABSOLUTE)
if (DEFINED ENV{RQV_DATA_DIR})
  set(_rqv_default_data "$ENV{RQV_DATA_DIR}")
endif ()
set(RQV_DATA_DIR "${_rqv_default_data}" CACHE PATH "VTK's example datasets and baselines")

# GLM: the host side of the structures the kernels share (Kernels/shaders/shared.h) and the host's vector math.
find_package(glm REQUIRED)

enable_testing()

add_subdirectory(Kernels)
add_subdirectory(Data)
if (RQV_WITH_VTK)
  if (NOT RQV_WITH_VULKAN)
    message(FATAL_ERROR "RQV_WITH_VTK needs RQV_WITH_VULKAN")
  endif ()
  include(cmake/VTK.cmake)
endif ()
add_subdirectory(Testing)

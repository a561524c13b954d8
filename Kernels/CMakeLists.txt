# Kernels/: plain C++17 + Vulkan + GLM + OpenMesh. No VTK header may appear here.

add_library(rqv_mesh STATIC Mesh.cpp CellTopology.cpp)
target_include_directories(rqv_mesh PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/..")
target_compile_features(rqv_mesh PUBLIC cxx_std_17)
target_link_libraries(rqv_mesh PUBLIC glm::glm)

add_subdirectory(reference)
add_subdirectory(host)

if (RQV_WITH_VULKAN)
  include(cmake/Vulkan.cmake)
endif ()

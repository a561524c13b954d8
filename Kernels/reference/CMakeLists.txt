# The double-precision CPU reference: ground truth for the GPU kernels' tests. Plain C++17, no VTK.
add_library(rqv_reference STATIC CpuReference.cpp)
target_link_libraries(rqv_reference PUBLIC rqv_mesh)

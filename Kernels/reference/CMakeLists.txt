# The double-precision CPU reference: ground truth for the GPU kernels' tests. Plain C++17, no VTK.
add_library(rqv_reference STATIC CpuReference.cpp)
find_package(Threads REQUIRED)
target_link_libraries(rqv_reference PUBLIC rqv_mesh Threads::Threads) # the grid is built on threads

# Benchmarks: tools that measure (run by ./rqv bench), never timed tests.
add_executable(rqv-bench-kernels rqv-bench-kernels.cpp)
target_link_libraries(rqv-bench-kernels PRIVATE rqv_kernels rqv_procedural)

# Benchmarks: tools that measure (run by ./rqv bench), never timed tests.
add_executable(rqv-bench-kernels rqv-bench-kernels.cpp)
target_link_libraries(rqv-bench-kernels PRIVATE rqv_kernels rqv_host rqv_procedural)

# The benchmark's smoke run (tiny procedural meshes, 48x48 frames, no gmsh), into the build folder: it keeps
# ./rqv bench from rotting. The real runs are not tests. Frames need an X display (./rqv test starts Xvfb);
# without one the driver skips them and says so.
if (RQV_WITH_VTK)
  add_test(NAME bench.smoke
    COMMAND "${Python3_EXECUTABLE}" "${CMAKE_CURRENT_SOURCE_DIR}/run_benchmarks.py" --quick
            --out "${CMAKE_CURRENT_BINARY_DIR}/bench-smoke")
  set_tests_properties(bench.smoke PROPERTIES
    ENVIRONMENT "PYTHONPATH=${RQV_PYTHON_DIR};RQV_BUILD_DIR=${CMAKE_BINARY_DIR};RQV_DATA_DIR=${RQV_DATA_DIR};XDG_RUNTIME_DIR=/tmp;RQV_BENCH_CACHE=${CMAKE_CURRENT_BINARY_DIR}/bench-smoke/cache"
    LABELS "bench" TIMEOUT 120)
endif ()
add_executable(rqv-bench-render rqv-bench-render.cpp)
target_link_libraries(rqv-bench-render PRIVATE rqv_kernels rqv_procedural)

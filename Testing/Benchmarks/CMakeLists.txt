# Benchmarks: tools that measure (run by ./rqv bench), never timed tests.
add_executable(rqv-bench-kernels rqv-bench-kernels.cpp)
target_link_libraries(rqv-bench-kernels PRIVATE rqv_kernels rqv_host rqv_procedural rqv_reference)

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
  # The probe-filter and host-locator benchmarks at toy sizes: each must print its host row.
  add_test(NAME bench.smoke_probe
    COMMAND "${Python3_EXECUTABLE}" "${CMAKE_CURRENT_SOURCE_DIR}/bench_probe.py" --points 3000
            --meshes tet-grid:4,mixed:4 --methods host,bvh --repeat 1)
  add_test(NAME bench.smoke_host
    COMMAND "${Python3_EXECUTABLE}" "${CMAKE_CURRENT_SOURCE_DIR}/bench_host.py" --datasets tets:6,mixed:6
            --methods host,bvh --repeat 1)
  set_tests_properties(bench.smoke_probe bench.smoke_host PROPERTIES
    ENVIRONMENT "PYTHONPATH=${RQV_PYTHON_DIR};RQV_BUILD_DIR=${CMAKE_BINARY_DIR};RQV_DATA_DIR=${RQV_DATA_DIR};XDG_RUNTIME_DIR=/tmp;RQV_BENCH_CACHE=${CMAKE_CURRENT_BINARY_DIR}/bench-smoke/cache"
    LABELS "bench" TIMEOUT 120)
  set_tests_properties(bench.smoke_probe PROPERTIES PASS_REGULAR_EXPRESSION "vtkRayQueryProbeFilter host \\|")
  set_tests_properties(bench.smoke_host PROPERTIES PASS_REGULAR_EXPRESSION "\\| mixed \\| [0-9,]+ \\| host \\|")
endif ()
# The options the GPU runs use (Testing/Benchmarks/gpu/run.sh) at a toy size: a random batch in the query
# order, both point sets in the order given and in the query order by turns (--both-orders), bvh without
# its start grid, the kernel stopped after each of its stages (--stages).
add_test(NAME bench.smoke_gpu_options
  COMMAND rqv-bench-kernels --mesh tets --size 12 --methods bvh,rt-bvh --repeat 1 --warmup 0 --both-orders
          --no-bvh-start-grid --stages)
set_tests_properties(bench.smoke_gpu_options PROPERTIES ENVIRONMENT "XDG_RUNTIME_DIR=/tmp" LABELS "bench" TIMEOUT 120
  PASS_REGULAR_EXPRESSION "\"method\": \"bvh\".*\"random_boxes_gpu_ids_per_s\": [1-9].*\"method\": \"rt-bvh\".*\"random_ordered\": true.*\"uniform_ordered_ids_per_s\": [1-9].*\"random_given_ids_per_s\": [1-9]")
# The query order's pass timestamps (RQV_GPU_MARKS): each submission's passes are printed (stderr, before
# the row), the order's among them.
add_test(NAME bench.smoke_gpu_marks
  COMMAND rqv-bench-kernels --mesh tets --size 12 --methods bvh --repeat 1 --warmup 0)
set_tests_properties(bench.smoke_gpu_marks PROPERTIES ENVIRONMENT "XDG_RUNTIME_DIR=/tmp;RQV_GPU_MARKS=1" LABELS "bench" TIMEOUT 120
  PASS_REGULAR_EXPRESSION "rqv gpu marks \\(ms\\): order fill [0-9.]+; order count [0-9.]+;.*order scatter [0-9.]+; query kernel [0-9.]+; rest [0-9.]+; total [0-9.]+")
# bvh's traversal replayed on the host (--bvh-visits), over pairs and over the wide tree: from the start
# grid every cell centre is still found.
foreach (width 2 4)
  add_test(NAME bench.smoke_bvh_visits_width${width}
    COMMAND rqv-bench-kernels --mesh mixed --size 6 --methods "" --bvh-leaf 2 --bvh-width ${width} --bvh-visits)
  set_tests_properties(bench.smoke_bvh_visits_width${width} PROPERTIES ENVIRONMENT "XDG_RUNTIME_DIR=/tmp" LABELS "bench" TIMEOUT 120
    PASS_REGULAR_EXPRESSION "\"bvh_visits\": \"uniform\", \"order\": \"given\", \"bvh_leaf\": 2, \"bvh_width\": ${width}, \"bvh_start_grid\": true, \"grid_cells\": 4, \"pairs_per_query\": [0-9.]+, \"cells_per_query\": [0-9.]+, \"pushes_per_query\": [0-9.]+, \"found\": 1.0000")
endforeach ()
# The wide tree's queries with every uniform query at one point, a workgroup of 128 and the tets' own
# corners, each stage timed, and two batch sizes timed (--batches).
add_test(NAME bench.smoke_wide_same_point
  COMMAND rqv-bench-kernels --mesh tets --size 8 --methods bvh --repeat 1 --warmup 0 --bvh-width 4 --same-point
          --workgroup 128 --tet-corners --stages --batches 100,1000)
set_tests_properties(bench.smoke_wide_same_point PROPERTIES ENVIRONMENT "XDG_RUNTIME_DIR=/tmp" LABELS "bench" TIMEOUT 120
  PASS_REGULAR_EXPRESSION "\"bvh_width\": 4, \"bvh_start_grid\": true, \"tet_corners\": true, \"workgroup\": 128, \"same_point\": true.*\"uniform_boxes_gpu_ids_per_s\": [1-9].*\"batches\": \\[{\"points\": 100, \"uniform_full_s\": [0-9.e-]+, \"uniform_boxes_s\": [0-9.e-]+, \"same_full_s\": [0-9.e-]+, \"same_boxes_s\": [0-9.e-]+}, {\"points\": 1000")
# The queries launched four times a submission (--launches): the row checks its own
# answers. Every uniform id must be its cell, and no random id wrong (one may differ: a point within a
# float's rounding of a face, in the neighbour as the device sees it); the scalars within 1e-6 of the
# field's range of the mesh's own interpolation in double.
add_test(NAME bench.smoke_launches
  COMMAND rqv-bench-kernels --mesh tets --size 8 --methods bvh,rt-bvh --repeat 1 --warmup 0 --launches 4)
set_tests_properties(bench.smoke_launches PROPERTIES ENVIRONMENT "XDG_RUNTIME_DIR=/tmp" LABELS "bench" TIMEOUT 120
  PASS_REGULAR_EXPRESSION "\"method\": \"bvh\".*\"launches\": 4, \"uniform_ids_differ\": 0, \"uniform_ids_wrong\": 0, \"uniform_worst_margin\": 0, \"random_ids_differ\": [0-9]+, \"random_ids_wrong\": 0,.*\"uniform_scalar_error\": (0|[0-9.]+e-0[7-9]|[0-9.]+e-[1-9][0-9]), \"random_scalar_error\": (0|[0-9.]+e-0[7-9]|[0-9.]+e-[1-9][0-9])[,}].*\"method\": \"rt-bvh\".*\"launches\": 4, \"uniform_ids_differ\": 0, \"uniform_ids_wrong\": 0, \"uniform_worst_margin\": 0, \"random_ids_differ\": [0-9]+, \"random_ids_wrong\": 0,.*\"uniform_scalar_error\": (0|[0-9.]+e-0[7-9]|[0-9.]+e-[1-9][0-9]), \"random_scalar_error\": (0|[0-9.]+e-0[7-9]|[0-9.]+e-[1-9][0-9])[,}]")
# The face-sharing preprocess timed, with a hash of the faces it makes (rqv-bench-faces): the smoke test
# holds the hash of a mixed mesh of 90 k cells, above the size where it runs on every core, so that the
# threads must make the faces in the order one thread made them when the hash was recorded (commit 3aa77d9).
add_executable(rqv-bench-faces rqv-bench-faces.cpp)
target_link_libraries(rqv-bench-faces PRIVATE rqv_kernels rqv_procedural)
add_test(NAME bench.smoke_faces COMMAND rqv-bench-faces --mesh mixed --size 24 --repeat 1)
set_tests_properties(bench.smoke_faces PROPERTIES LABELS "bench" TIMEOUT 120
  PASS_REGULAR_EXPRESSION "\"cells\": 90144, \"faces\": 191316, .*\"hash\": \"4444f80042c17846\"")
add_executable(rqv-bench-render rqv-bench-render.cpp)
target_link_libraries(rqv-bench-render PRIVATE rqv_kernels rqv_procedural)

# The GPU section's generator on the stored GPU runs (docs/benchmarks/gpu): it must still read them.
if (Python3_EXECUTABLE)
  add_test(NAME bench.gpu_report
    COMMAND "${Python3_EXECUTABLE}" "${CMAKE_CURRENT_SOURCE_DIR}/gpu/report.py"
            "${PROJECT_SOURCE_DIR}/docs/benchmarks/gpu/2026-12-25-h200-966304e"
            "${PROJECT_SOURCE_DIR}/docs/benchmarks/gpu/2026-12-25-h200-a42f0dc"
            "${PROJECT_SOURCE_DIR}/docs/benchmarks/gpu/2026-12-25-h100-65e87c3"
            "${PROJECT_SOURCE_DIR}/docs/benchmarks/gpu/2026-12-24-h100-38ac726"
            "${PROJECT_SOURCE_DIR}/docs/benchmarks/gpu/2026-12-24-h200-d1ec71a")
  set_tests_properties(bench.gpu_report PROPERTIES LABELS "bench" TIMEOUT 30
    PASS_REGULAR_EXPRESSION "Goals \\(the GPU issue\\): 100 M cells at 60 FPS kept busy: (not )?met \\(best [0-9]+ FPS")
endif ()

# Python (VTK) tests: /usr/bin/python3 with ParaView's VTK and the rayqueryvolume package.
set(_rqv_python_env
  "PYTHONPATH=${RQV_PYTHON_DIR}:${CMAKE_CURRENT_SOURCE_DIR}"
  "RQV_DATA_DIR=${RQV_DATA_DIR}"
  "XDG_RUNTIME_DIR=/tmp")

# rqv_add_python_test(MODULE [LABELS ...]): one ctest entry running `python3 -m unittest MODULE`.
function (rqv_add_python_test module)
  cmake_parse_arguments(arg "" "" "LABELS" ${ARGN})
  add_test(NAME python.${module}
    COMMAND "${Python3_EXECUTABLE}" -m unittest -v ${module}
    WORKING_DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}")
  set_tests_properties(python.${module} PROPERTIES ENVIRONMENT "${_rqv_python_env}" LABELS "python;${arg_LABELS}")
endfunction ()

rqv_add_python_test(test_real_meshes)
rqv_add_python_test(test_bad_input)
rqv_add_python_test(test_hostile)
rqv_add_python_test(test_images LABELS rendering)
rqv_add_python_test(test_vtk_baselines LABELS rendering)
rqv_add_python_test(test_probe_filter)
rqv_add_python_test(test_cell_locator)
rqv_add_python_test(test_blend_clip)
rqv_add_python_test(test_transform LABELS rendering)

# No Vulkan driver at all: the tool says so and exits non-zero, it does not crash.
add_test(NAME cli.no_vulkan_device
  COMMAND "${CMAKE_COMMAND}" -E env VK_DRIVER_FILES=/nonexistent VK_ICD_FILENAMES=/nonexistent
          $<TARGET_FILE:rqv-query> "${RQV_DATA_DIR}/hexa.vtk" --random 3)
set_tests_properties(cli.no_vulkan_device PROPERTIES
  PASS_REGULAR_EXPRESSION "no instance could be created|no physical device"
  FAIL_REGULAR_EXPRESSION "Segmentation|Aborted|terminate")
add_test(NAME cli.query_disk_out_ref
  COMMAND $<TARGET_FILE:rqv-query> "${RQV_DATA_DIR}/disk_out_ref.ex2" --array Temp --method bvh --point 0,0,0
          --point 100,0,0)
set_tests_properties(cli.query_disk_out_ref PROPERTIES
  ENVIRONMENT "XDG_RUNTIME_DIR=/tmp"
  PASS_REGULAR_EXPRESSION "0 0 0 [0-9]+ [0-9.]+\n100 0 0 -1 -inf")
# rqv-query's input: one point a line (a short line is an error naming it, not merged with the next),
# whole-number counts, an array that is not there.
file(WRITE "${CMAKE_CURRENT_BINARY_DIR}/short-line-points.txt" "1.5 1.5\n2 2 2\n")
add_test(NAME cli.query_short_point_line
  COMMAND $<TARGET_FILE:rqv-query> "${RQV_DATA_DIR}/hexa.vtk" --points "${CMAKE_CURRENT_BINARY_DIR}/short-line-points.txt")
add_test(NAME cli.query_random_not_whole
  COMMAND $<TARGET_FILE:rqv-query> "${RQV_DATA_DIR}/hexa.vtk" --random 1e3)
# A legacy file whose cell offsets are corrupt: its hexahedron reads as 7 points.
file(WRITE "${CMAKE_CURRENT_BINARY_DIR}/corrupt-offsets.vtk" "# vtk DataFile Version 5.1\ncorrupt offsets\nASCII\n"
  "DATASET UNSTRUCTURED_GRID\nPOINTS 9 float\n0 0 0 1 0 0 1 1 0 0 1 0 0 0 1 1 0 1 1 1 1 0 1 1 2 0 0\n"
  "CELLS 3 12\nOFFSETS vtktypeint64\n0 7 12\nCONNECTIVITY vtktypeint64\n0 1 2 3 4 5 6 7 1 8 2 5\n"
  "CELL_TYPES 2\n12\n10\n")
add_test(NAME cli.query_corrupt_offsets
  COMMAND $<TARGET_FILE:rqv-query> "${CMAKE_CURRENT_BINARY_DIR}/corrupt-offsets.vtk" --point 0.5,0.5,0.5)
set_tests_properties(cli.query_corrupt_offsets PROPERTIES ENVIRONMENT "XDG_RUNTIME_DIR=/tmp"
  PASS_REGULAR_EXPRESSION "cell 0 is a vtkHexahedron of 7 points \\(it has 8\\): the grid's cell offsets or connectivity are corrupt")
add_test(NAME cli.query_missing_array
  COMMAND $<TARGET_FILE:rqv-query> "${RQV_DATA_DIR}/hexa.vtk" --array nope --point 0,0,0)
set_tests_properties(cli.query_short_point_line PROPERTIES ENVIRONMENT "XDG_RUNTIME_DIR=/tmp"
  PASS_REGULAR_EXPRESSION "short-line-points.txt:1: not a point")
set_tests_properties(cli.query_random_not_whole PROPERTIES ENVIRONMENT "XDG_RUNTIME_DIR=/tmp"
  PASS_REGULAR_EXPRESSION "--random wants a whole number, not '1e3'")
set_tests_properties(cli.query_missing_array PROPERTIES ENVIRONMENT "XDG_RUNTIME_DIR=/tmp"
  PASS_REGULAR_EXPRESSION "the mesh has no point array named nope")
add_test(NAME demo.runs COMMAND $<TARGET_FILE:rqv-demo> --output ${CMAKE_CURRENT_BINARY_DIR}/demo-smoke.png
  --size 256 --resolution 8 --points 20000)
set_tests_properties(demo.runs PROPERTIES ENVIRONMENT "XDG_RUNTIME_DIR=/tmp"
  PASS_REGULAR_EXPRESSION "rendered .*demo-smoke.png.*adaptive sampling .*: [0-9.]+ s a frame, [0-9.]+ % of the rays.*points where a method picked another cell than bvh: [0-9]+ of 20000")

# The ray-tracing-pipeline path (what a GPU without ray queries runs), forced on lavapipe: the marcher's
# ray-generation shaders must give the images the compute path gives.
add_test(NAME python.test_images_pipeline_path
  COMMAND "${Python3_EXECUTABLE}" -m unittest -v test_images.VtkScene test_images.OwnBaselines.test_mixed_mesh_every_method
  WORKING_DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}")
set_tests_properties(python.test_images_pipeline_path PROPERTIES
  ENVIRONMENT "${_rqv_python_env};RQV_DISPATCH=pipeline" LABELS "python;rendering")

# The ParaView plugin: pvpython / pvbatch load it from RQV_PARAVIEW_PLUGIN and render offscreen on the X display
# ctest inherits (./rqv test starts Xvfb). LD_PRELOAD: Plugin/rqv_expat_reparse_fix.c, where the build made it
# (as ./rqv pvpython does; the MPI test passes it to the ranks itself).
if (TARGET RayQueryVolumePlugin)
  find_program(RQV_PVPYTHON pvpython HINTS /usr/bin)
  find_program(RQV_PVBATCH pvbatch HINTS /usr/bin)
  find_program(RQV_MPIEXEC NAMES mpirun mpiexec HINTS /usr/bin)
  set(_rqv_paraview_preload "")
  if (TARGET rqv_expat_reparse_fix)
    set(_rqv_paraview_preload "$<TARGET_FILE:rqv_expat_reparse_fix>")
  endif ()
  set(_rqv_paraview_env ${_rqv_python_env} "RQV_PARAVIEW_PLUGIN=$<TARGET_FILE:RayQueryVolumePlugin>")
  foreach (_rqv_test IN ITEMS plugin probe)
    add_test(NAME paraview.${_rqv_test}
      COMMAND "${RQV_PVPYTHON}" --force-offscreen-rendering "${CMAKE_CURRENT_SOURCE_DIR}/test_paraview_${_rqv_test}.py"
      WORKING_DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}")
    set_tests_properties(paraview.${_rqv_test} PROPERTIES
      ENVIRONMENT "${_rqv_paraview_env};LD_PRELOAD=${_rqv_paraview_preload}"
      LABELS "python;paraview;rendering")
  endforeach ()
  set_tests_properties(paraview.probe PROPERTIES LABELS "python;paraview")
  # The ParaView interaction benchmark (BENCHMARKS.md) on a toy mesh: it must still run and print its table.
  add_test(NAME bench.smoke_paraview
    COMMAND "${RQV_PVPYTHON}" --force-offscreen-rendering "${PROJECT_SOURCE_DIR}/Testing/Benchmarks/bench_paraview.py"
            --mesh tet-grid:6 --size 96 --turns 3
    WORKING_DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}")
  set_tests_properties(bench.smoke_paraview PROPERTIES
    ENVIRONMENT "${_rqv_paraview_env};LD_PRELOAD=${_rqv_paraview_preload}"
    LABELS "bench;paraview" TIMEOUT 120
    PASS_REGULAR_EXPRESSION "\\| Ray Query Volume \\(`bvh`\\) \\| [0-9.]+ \\| [0-9.]+ \\| [0-9.]+ / [0-9.]+ \\| 1\\.0 \\|")
  # An install (cmake --install into <build>/install-test): stock pvpython loads the plugin from the prefix.
  add_test(NAME install.plugin
    COMMAND "${Python3_EXECUTABLE}" -m unittest -v test_install
    WORKING_DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}")
  set_tests_properties(install.plugin PROPERTIES
    ENVIRONMENT "RQV_BUILD_DIR=${CMAKE_BINARY_DIR};RQV_PVPYTHON=${RQV_PVPYTHON};RQV_CMAKE=${CMAKE_COMMAND};XDG_RUNTIME_DIR=/tmp"
    LABELS "paraview;rendering")
  # The README's Python blocks, verbatim, from the data folder (VTK ones with python3, ParaView's with pvpython).
  add_test(NAME readme.snippets
    COMMAND "${Python3_EXECUTABLE}" -m unittest -v test_readme
    WORKING_DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}")
  set_tests_properties(readme.snippets PROPERTIES
    ENVIRONMENT "${_rqv_paraview_env};RQV_PVPYTHON=${RQV_PVPYTHON};RQV_PARAVIEW_PRELOAD=${_rqv_paraview_preload}"
    LABELS "python;paraview;rendering")
  if (RQV_PVBATCH AND RQV_MPIEXEC)
    add_test(NAME paraview.mpi
      COMMAND "${Python3_EXECUTABLE}" -m unittest -v test_paraview_mpi
      WORKING_DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}")
    set_tests_properties(paraview.mpi PROPERTIES
      ENVIRONMENT "${_rqv_paraview_env};RQV_PVBATCH=${RQV_PVBATCH};RQV_MPIEXEC=${RQV_MPIEXEC};RQV_PARAVIEW_PRELOAD=${_rqv_paraview_preload}"
      PROCESSORS 2
      LABELS "python;paraview;rendering;mpi")
  endif ()
endif ()

# The stability suite's cases (STABILITY.md) through the probe filter; rqv-stiff-cases writes them.
if (TARGET rqv-stiff-cases)
  rqv_add_python_test(test_stability)
  set_tests_properties(python.test_stability PROPERTIES
    ENVIRONMENT "${_rqv_python_env};RQV_STIFF_CASES=$<TARGET_FILE:rqv-stiff-cases>")
endif ()

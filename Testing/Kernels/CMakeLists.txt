# Kernels tests
if (RQV_WITH_VULKAN)
  add_library(rqv_kernel_test_support STATIC KernelTestSupport.cpp)
  # GTest: the support registers an environment that releases its test devices when the tests end.
  target_link_libraries(rqv_kernel_test_support PUBLIC rqv_kernels rqv_procedural GTest::gtest)
  rqv_add_gtest(TestMethods TestMethods.cpp LIBS rqv_kernel_test_support)
endif ()
rqv_add_gtest(TestCpuReference TestCpuReference.cpp LIBS rqv_reference rqv_procedural)
rqv_add_gtest(TestProcedural TestProcedural.cpp LIBS rqv_procedural rqv_reference)
rqv_add_gtest(TestHostLocator TestHostLocator.cpp LIBS rqv_host rqv_procedural)
if (RQV_WITH_VULKAN)
  rqv_add_gtest(TestScene TestScene.cpp TestSceneBvh.cpp TestSceneRender.cpp TestSceneQueryOrder.cpp
    LIBS rqv_kernel_test_support)
  # The same tests with the query buffers staged as on a discrete GPU (RQV_STAGED_IO: the points through
  # a kept upload buffer, the answers through a kept readback buffer), on lavapipe.
  add_test(NAME TestScene.staged_io COMMAND TestScene)
  # After TestScene, not beside it: on a fresh machine both would compile the same kernels at once (Mesa's
  # shader cache keeps them for the second).
  set_tests_properties(TestScene.staged_io PROPERTIES
    ENVIRONMENT "RQV_DATA_DIR=${RQV_DATA_DIR};XDG_RUNTIME_DIR=/tmp;RQV_STAGED_IO=1" LABELS "kernels"
    DEPENDS TestScene)
endif ()
if (RQV_WITH_VULKAN)
  rqv_add_gtest(TestBilinear TestBilinear.cpp LIBS rqv_kernel_test_support)
endif ()
if (RQV_WITH_VULKAN)
  rqv_add_gtest(TestGrazing TestGrazing.cpp LIBS rqv_kernel_test_support)
endif ()
if (RQV_WITH_VULKAN)
  # The numerical-stability suite (STABILITY.md): stiff cases, every method; the cases as files for Python.
  add_library(rqv_stiff_meshes STATIC StiffMeshes.cpp)
  target_link_libraries(rqv_stiff_meshes PUBLIC rqv_kernel_test_support)
  rqv_add_gtest(TestStability TestStability.cpp LIBS rqv_stiff_meshes)
  # Hostile meshes at the library's level (STABILITY.md, "Hostile input").
  rqv_add_gtest(TestHostile TestHostile.cpp LIBS rqv_kernel_test_support rqv_host)
  add_executable(rqv-stiff-cases StiffCasesTool.cpp)
  target_link_libraries(rqv-stiff-cases PRIVATE rqv_stiff_meshes)
endif ()

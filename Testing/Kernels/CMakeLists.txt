# Kernels tests
if (RQV_WITH_VULKAN)
  add_library(rqv_kernel_test_support STATIC KernelTestSupport.cpp)
  target_link_libraries(rqv_kernel_test_support PUBLIC rqv_kernels rqv_procedural)
  rqv_add_gtest(TestMethods TestMethods.cpp LIBS rqv_kernel_test_support)
endif ()
rqv_add_gtest(TestCpuReference TestCpuReference.cpp LIBS rqv_reference rqv_procedural)
rqv_add_gtest(TestProcedural TestProcedural.cpp LIBS rqv_procedural rqv_reference)

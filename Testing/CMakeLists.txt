find_package(GTest REQUIRED)

# rqv_add_gtest(NAME src... [LIBS lib...] [LABELS label...]): one gtest executable, one ctest entry.
function (rqv_add_gtest name)
  cmake_parse_arguments(arg "" "" "LIBS;LABELS" ${ARGN})
  add_executable(${name} ${arg_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE GTest::gtest GTest::gtest_main ${arg_LIBS})
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES
    ENVIRONMENT "RQV_DATA_DIR=${RQV_DATA_DIR};XDG_RUNTIME_DIR=/tmp"
    LABELS "kernels;${arg_LABELS}")
endfunction ()

add_subdirectory(Kernels)
if (RQV_WITH_VULKAN)
  add_subdirectory(Benchmarks)
endif ()

if (RQV_WITH_VTK)
  add_subdirectory(Python)
endif ()

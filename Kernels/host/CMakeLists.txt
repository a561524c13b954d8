# Point location on the host's threads (no Vulkan): the locator's "host" method. Plain C++17, no VTK.
find_package(Threads REQUIRED)
add_library(rqv_host STATIC HostLocator.cpp HostLocatorBuild.cpp)
target_link_libraries(rqv_host PUBLIC rqv_reference Threads::Threads)
# Linked into the VTK module's shared library: calls between the walk's own functions would otherwise go
# through the PLT there (-fPIC lets any of them be interposed), one indirect call a step.
if (CMAKE_CXX_COMPILER_ID STREQUAL "GNU" OR CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  target_compile_options(rqv_host PRIVATE -fno-semantic-interposition)
endif()

# Point location on the host's threads (no Vulkan): the locator's "host" method. Plain C++17, no VTK.
find_package(Threads REQUIRED)
add_library(rqv_host STATIC HostLocator.cpp)
target_link_libraries(rqv_host PUBLIC rqv_reference Threads::Threads)

# Procedural test volumes: deterministic meshes, fields and query points for tests, demo and benchmarks.
add_library(rqv_procedural STATIC ProceduralMeshes.cpp)
target_include_directories(rqv_procedural PUBLIC "${PROJECT_SOURCE_DIR}")
target_link_libraries(rqv_procedural PUBLIC rqv_mesh rqv_reference)

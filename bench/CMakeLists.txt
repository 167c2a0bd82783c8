# Benchmarks (not tests): built with -DGLINT_BUILD_BENCH=ON, run by scripts/bench.
find_path(OSMESA_INCLUDE_DIR GL/osmesa.h)
find_library(OSMESA_LIBRARY OSMesa)
if(OSMESA_INCLUDE_DIR AND OSMESA_LIBRARY)
  add_executable(raster_vs_llvmpipe raster_vs_llvmpipe.cpp)
  target_compile_definitions(raster_vs_llvmpipe PRIVATE GL_GLEXT_PROTOTYPES)
  target_include_directories(raster_vs_llvmpipe PRIVATE ${OSMESA_INCLUDE_DIR})
  target_link_libraries(raster_vs_llvmpipe PRIVATE glint_core ${OSMESA_LIBRARY})
else()
  message(STATUS "OSMesa not found: the llvmpipe comparison is not built (apt-get install libosmesa6-dev)")
endif()

add_executable(reference_vs_embree reference_vs_embree.cpp)
target_link_libraries(reference_vs_embree PRIVATE glint_core)

find_package(benchmark CONFIG REQUIRED)
add_executable(micro micro.cpp)
target_link_libraries(micro PRIVATE glint_core benchmark::benchmark)
target_compile_definitions(micro PRIVATE GLINT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(scaling scaling.cpp)
target_link_libraries(scaling PRIVATE glint_core)

add_executable(envmap_conversions envmap_conversions.cpp)
target_link_libraries(envmap_conversions PRIVATE glint_core)

add_executable(cascades cascades.cpp)
target_link_libraries(cascades PRIVATE glint_core)
target_compile_definitions(cascades PRIVATE GLINT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_executable(soft_shadows soft_shadows.cpp)
target_link_libraries(soft_shadows PRIVATE glint_core)
target_compile_definitions(soft_shadows PRIVATE GLINT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_executable(metrics metrics.cpp)
target_link_libraries(metrics PRIVATE glint_core)
target_compile_definitions(metrics PRIVATE GLINT_SOURCE_DIR="${PROJECT_SOURCE_DIR}" GLINT_BUILD_DIR="${PROJECT_BINARY_DIR}"
  GLINT_BINARY="$<TARGET_FILE:glint>")
add_dependencies(metrics glint)

find_package(GTest CONFIG REQUIRED)
include(GoogleTest)

add_executable(glint_tests
  unit/test_helpers.cpp
  unit/test_shading.cpp
  unit/test_raster.cpp
  unit/test_interpolation.cpp
  unit/test_msaa.cpp
  unit/test_parser.cpp
  unit/test_gltf.cpp
  unit/test_render.cpp
  unit/test_cli.cpp
  unit/test_reference.cpp
  unit/test_compare.cpp
  unit/test_extreme.cpp
  unit/test_texture.cpp
  unit/test_direct_decode.cpp
  unit/test_environment.cpp
  unit/test_shadows.cpp
  unit/test_shadow_volumes.cpp
  unit/test_lightmap.cpp
  unit/test_shade_batch.cpp
  unit/test_security.cpp
  unit/test_gltf_materials.cpp
  unit/test_alpha.cpp
  unit/test_techniques.cpp
  unit/test_pcf_acne.cpp
  unit/test_cascades.cpp
  unit/test_soft_shadows.cpp
  unit/test_diff_gate.cpp
  unit/test_report.cpp
  unit/test_outputs.cpp
  unit/test_scale_out.cpp
  unit/test_png_rows.cpp
  unit/test_libm_lanes.cpp
)
# Debian's libchealpix: the reference for HEALPix pixel indices (tests only).
find_library(CHEALPIX_LIBRARY chealpix REQUIRED)
find_path(CHEALPIX_INCLUDE_DIR chealpix.h REQUIRED)
target_link_libraries(glint_tests PRIVATE glint_core OpenImageIO::OpenImageIO GTest::gtest GTest::gtest_main ${CHEALPIX_LIBRARY})
target_include_directories(glint_tests PRIVATE ${CHEALPIX_INCLUDE_DIR})
target_compile_definitions(glint_tests PRIVATE
  GLINT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  GLINT_TEST_OUTPUT_DIR="${PROJECT_BINARY_DIR}/test-output"
  GLINT_EXE="$<TARGET_FILE:glint>"
  GLINT_BIN="$<TARGET_FILE:glint-bin>"
  GLINT_IMAGEIO_MODULE="$<TARGET_FILE:glint_imageio>")
add_dependencies(glint_tests glint)
gtest_discover_tests(glint_tests WORKING_DIRECTORY ${PROJECT_BINARY_DIR} DISCOVERY_TIMEOUT 120 PROPERTIES TIMEOUT 600)

# The schema is checked with a real JSON Schema validator (Debian's python3-jsonschema).
add_test(NAME schema.validates_scenes_and_rejects_broken
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/schema_test.py ${PROJECT_SOURCE_DIR})
# The stages of src/ include one way, and no function is over 100 lines (docs/ARCHITECTURE.md).
add_test(NAME architecture.layers_and_function_length
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/architecture/layers_test.py ${PROJECT_SOURCE_DIR}/src)
# Each lane loop's AVX2 clone is vector code: GCC's vectoriser in an optimised build only.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_BUILD_TYPE MATCHES "Rel")
  add_test(NAME architecture.lane_loops_are_vectorised
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/architecture/lane_clones_test.py $<TARGET_FILE:glint-bin>)
endif()
add_test(NAME docs.format_md_is_generated_from_schema
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/gen_format_doc.py --check)
add_test(NAME docs.format_md_lists_every_schema_key
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/format_doc_test.py ${PROJECT_SOURCE_DIR})
# report.html in a real browser: headless Chromium from Debian.
add_test(NAME report.renders_in_chromium
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/report_browser_test.py $<TARGET_FILE:glint> ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/test-output)
set_tests_properties(report.renders_in_chromium PROPERTIES TIMEOUT 300)

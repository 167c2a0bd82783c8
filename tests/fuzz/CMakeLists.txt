# libFuzzer targets (scripts/fuzz runs them for a bounded time in CI).
foreach(target fuzz_scene fuzz_gltf fuzz_overrides fuzz_render fuzz_image)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE glint_core OpenImageIO::OpenImageIO)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(${target} PRIVATE GLINT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()

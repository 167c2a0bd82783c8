cmake_minimum_required(VERSION 3.25)
project(glint VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(GLINT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(GLINT_BUILD_TESTS "Build the test suite" ON)
option(GLINT_BUILD_BENCH "Build the benchmarks in bench/" OFF)
option(GLINT_FUZZ "Build the libFuzzer targets in tests/fuzz/ (clang; scripts/fuzz)" OFF)

if(GLINT_SANITIZE)
  # GLINT_SANITIZED: tests that cap a child's address space skip the cap (ASan reserves terabytes).
  add_compile_definitions(GLINT_SANITIZED=1)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(GLINT_FUZZ)
  # Coverage instrumentation for every library the targets link, ASan+UBSan to turn bad memory
  # accesses and undefined behaviour into findings.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
add_compile_options(-Wall -Wextra -Wno-missing-field-initializers)
# No multiply-add fused into an FMA: the lane loops' AVX-512, AVX2 and portable clones (core/lanes.h)
# and the scalar paths they are tested against must round alike. (GCC's ISO mode already does
# this; said here so that no compiler or mode changes it.)
add_compile_options(-ffp-contract=off)

# Debian's OpenImageIO config names /usr/include/opencv4 as an include dir; scripts/ install
# libopencv-core-dev so that it exists.
find_package(OpenImageIO CONFIG REQUIRED)
find_package(OpenEXR CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
find_package(TinyGLTF CONFIG REQUIRED)
find_package(TBB CONFIG REQUIRED)
find_package(glm CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(fmt CONFIG REQUIRED)
find_package(embree 3 CONFIG REQUIRED)
find_package(ZLIB REQUIRED)
# PNG and JPEG textures are decoded with libpng and libjpeg directly (texture/direct_decode.h).
find_package(PNG REQUIRED)
find_package(JPEG REQUIRED)
# Debian's OpenColorIO CMake config sits directly in /usr/share/cmake, where find_package does not
# look; its pkg-config file is found normally.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OpenColorIO REQUIRED IMPORTED_TARGET OpenColorIO)

add_subdirectory(src)
if(GLINT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(GLINT_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(GLINT_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

cmake_minimum_required(VERSION 3.25)
project(demlab VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(DEMLAB_WERROR "Treat warnings as errors (on in CI)" OFF)
option(DEMLAB_ASSERTS "Keep DEMLAB_ASSERT active in release builds (on in CI)" OFF)
option(DEMLAB_NATIVE "Tune for the build machine (-march=native): the binaries then run only on CPUs like it" OFF)
# the x86-64 level of a portable build (-march=...): x86-64-v3 = AVX2, FMA, BMI2 (Intel Haswell, AMD Zen and
# later); every executable checks at start that its CPU has them (common/util/cpu_check.cpp)
set(DEMLAB_ARCH "x86-64-v3" CACHE STRING "-march level when DEMLAB_NATIVE is off (empty: the compiler's default)")
option(DEMLAB_BUILD_TESTS "Build the test suite" ON)

add_compile_options(-Wall -Wextra -Wpedantic)
# GCC 12 false positives: -Wrestrict on std::string concatenation at -O3 (GCC bug 105329) and
# -Wmaybe-uninitialized inside the AVX-512 intrinsics Eigen uses with -march=native (GCC bug 105593)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  add_compile_options(-Wno-restrict -Wno-maybe-uninitialized)
endif()
# -Wpsabi: GCC's note that a 256-bit vector argument changes the calling convention without AVX. The
# lanes' vector helpers are inline within the engine, never passed across a library boundary, so a
# build below x86-64-v3 (the plain fallback of core/contact/hertz_mindlin_lanes.hpp) is unaffected
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  add_compile_options(-Wno-psabi)
endif()
if(DEMLAB_WERROR)
  add_compile_options(-Werror)
endif()
if(DEMLAB_ASSERTS)
  add_compile_definitions(DEMLAB_ENABLE_ASSERTS)
endif()
if(DEMLAB_NATIVE)
  add_compile_options(-march=native)
elseif(DEMLAB_ARCH)
  add_compile_options(-march=${DEMLAB_ARCH})
endif()
# keep IEEE semantics (no -ffast-math) and no fused multiply-adds: bitwise repeatability, results that do
# not depend on the build machine's CPU, and the LIGGGHTS cross-checks (Debian's LIGGGHTS has no FMA) rely on it
add_compile_options($<$<CONFIG:Release>:-O3> -ffp-contract=off)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(PkgConfig REQUIRED)
# JSON and command lines: Debian nlohmann-json3-dev and libcli11-dev (scripts/install-deps.sh), header-only
find_package(nlohmann_json 3.11 REQUIRED)
find_package(CLI11 2.1 REQUIRED)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)

add_subdirectory(proto)
add_subdirectory(common)
add_subdirectory(solver)
add_subdirectory(controller)
add_subdirectory(analyzer)
add_subdirectory(gap)
add_subdirectory(benchmarks)
add_subdirectory(dashboard)
add_subdirectory(cli)

if(DEMLAB_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

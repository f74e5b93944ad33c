find_package(GTest REQUIRED)
include(GoogleTest)

# demlab_add_test(NAME SOURCES... LIBS ...): one gtest executable, discovered into ctest.
function(demlab_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    DEMLAB_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    DEMLAB_LIGGGHTS_DATA_DIR="${CMAKE_SOURCE_DIR}/tests/data/liggghts")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${T_LABELS}")
endfunction()

file(GLOB DEMLAB_UNIT_CORE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/dem_core/*_test.cpp)
if(DEMLAB_UNIT_CORE_TESTS)
  demlab_add_test(unit_dem_core SOURCES ${DEMLAB_UNIT_CORE_TESTS} LIBS dem_core LABELS unit)
endif()

# No heap allocation in a step once the buffers have grown (core/step.hpp): its own executable, since
# it replaces the global operator new to count.
demlab_add_test(alloc_tests SOURCES alloc/no_allocation_test.cpp LIBS dem_core LABELS unit)
target_include_directories(alloc_tests PRIVATE ${CMAKE_SOURCE_DIR})
# the replaced operator delete frees with free(): GCC cannot see that the replaced new is malloc()
target_compile_options(alloc_tests PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-mismatched-new-delete>)

file(GLOB DEMLAB_PHYSICS_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/physics/*_test.cpp)
if(DEMLAB_PHYSICS_TESTS)
  demlab_add_test(physics_tests SOURCES ${DEMLAB_PHYSICS_TESTS} LIBS dem_core LABELS physics)
endif()

file(GLOB DEMLAB_GOLDEN_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/golden/*_test.cpp)
if(DEMLAB_GOLDEN_TESTS)
  demlab_add_test(golden_tests SOURCES ${DEMLAB_GOLDEN_TESTS} LIBS dem_core LABELS golden)
endif()

if(TARGET dem_scenario)
  file(GLOB DEMLAB_UNIT_SCENARIO_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/dem_scenario/*_test.cpp)
  if(DEMLAB_UNIT_SCENARIO_TESTS)
    demlab_add_test(unit_dem_scenario SOURCES ${DEMLAB_UNIT_SCENARIO_TESTS} LIBS dem_scenario LABELS unit)
  endif()
endif()

if(TARGET demlab_gap)
  file(GLOB DEMLAB_UNIT_GAP_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/gap/*_test.cpp)
  if(DEMLAB_UNIT_GAP_TESTS)
    demlab_add_test(unit_gap SOURCES ${DEMLAB_UNIT_GAP_TESTS} LIBS demlab_gap LABELS unit)
  endif()
  file(GLOB DEMLAB_UNIT_GAP_LIBRARY_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/gap_library/*_test.cpp)
  demlab_add_test(unit_gap_library SOURCES ${DEMLAB_UNIT_GAP_LIBRARY_TESTS} LIBS demlab_gap_library LABELS unit)
endif()

# Integration: the real demlab binary, run as a user runs it.
file(GLOB DEMLAB_INTEGRATION_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/integration/*_test.cpp)
if(DEMLAB_INTEGRATION_TESTS)
  demlab_add_test(integration_tests SOURCES ${DEMLAB_INTEGRATION_TESTS} LIBS demlab_util demlab_bus demlab_h5 demlab_gap LABELS integration)
  target_compile_definitions(integration_tests PRIVATE DEMLAB_BINARY="$<TARGET_FILE:demlab>"
    DEMLAB_SOLVER_BIN="$<TARGET_FILE:dem-solver>" DEMLAB_CONTROLLER_BIN="$<TARGET_FILE:load-controller>"
    DEMLAB_ANALYZER_BIN="$<TARGET_FILE:analyzer>")
  add_dependencies(integration_tests demlab dem-solver load-controller analyzer)
endif()

# Co-simulation libraries, each alone (no sockets): controller logic, chain analysis, wire protocol.
demlab_add_test(unit_controller SOURCES unit/controller/failure_test.cpp LIBS ctl_core LABELS unit)
demlab_add_test(unit_analyzer SOURCES unit/analyzer/chains_test.cpp LIBS ana_core LABELS unit)
demlab_add_test(unit_bus SOURCES unit/bus/protocol_test.cpp unit/bus/curve_test.cpp LIBS demlab_bus LABELS unit)
demlab_add_test(unit_util SOURCES unit/util/files_test.cpp unit/util/args_test.cpp unit/util/json_test.cpp LIBS demlab_util LABELS unit)

# Scripts: turning a LIGGGHTS footing run into observations (scripts/liggghts-observations.py).
find_package(Python3 REQUIRED COMPONENTS Interpreter)   # scripts/install-deps.sh installs python3
add_test(NAME LiggghtsObservationsScript.CaseAAndBadInput
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/scripts/liggghts_observations_test.py
                 ${CMAKE_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/tests/data/liggghts)
set_tests_properties(LiggghtsObservationsScript.CaseAAndBadInput PROPERTIES LABELS unit)
# A clone stands alone: no path outside the repository, its links resolve, the LIGGGHTS data is
# committed, and the tests that read it pass with the project folder beside the source tree hidden
# (tests/scripts/standalone_clone_test.py).
add_test(NAME StandaloneClone.NoPathOutsideAndDataTestsPassWithoutShared
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/scripts/standalone_clone_test.py
                 ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR} $<TARGET_FILE:demlab>)
set_tests_properties(StandaloneClone.NoPathOutsideAndDataTestsPassWithoutShared PROPERTIES
                     LABELS "integration;standalone" SKIP_RETURN_CODE 77 TIMEOUT 900)
# The services in containers: a Debian 12 base image from debootstrap, podman build, podman-compose
# to failure on quick.toml, compared with `demlab run` (tests/scripts/containers_test.py). Alone:
# ctest -L container
add_test(NAME Containers.ComposeRunMatchesDemlabRun
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/scripts/containers_test.py
                 ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR} $<TARGET_FILE:demlab>)
set_tests_properties(Containers.ComposeRunMatchesDemlabRun PROPERTIES
                     LABELS "integration;container" SKIP_RETURN_CODE 77 TIMEOUT 900)
# The README's command table against `demlab --help` and each command's own --help.
add_test(NAME ReadmeCommands.TableMatchesDemlabHelp
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/scripts/readme_commands_test.py
                 ${CMAKE_SOURCE_DIR}/README.md $<TARGET_FILE:demlab>)
set_tests_properties(ReadmeCommands.TableMatchesDemlabHelp PROPERTIES LABELS unit)
# A photoelastic photograph and a DIC export into an observation's fields.h5 (scripts/photo-to-fields.py,
# scripts/dic-to-fields.py), read back by
# `demlab gap observations`. Debian's interpreter, where python3-h5py lives (scripts/install-deps.sh).
add_test(NAME PhotoToFieldsScript.PixelsRegionsAndBadInput
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/scripts/photo_to_fields_test.py ${CMAKE_SOURCE_DIR} $<TARGET_FILE:demlab>)
set_tests_properties(PhotoToFieldsScript.PixelsRegionsAndBadInput PROPERTIES LABELS integration)
add_test(NAME DicToFieldsScript.CellsComponentsAndBadInput
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/scripts/dic_to_fields_test.py ${CMAKE_SOURCE_DIR} $<TARGET_FILE:demlab>)
set_tests_properties(DicToFieldsScript.CellsComponentsAndBadInput PROPERTIES LABELS integration)
# A selftest split with --only, scored as one (scripts/selftest-merge.py), checked against the
# selftest.json files demlab wrote (docs/runs/).
add_test(NAME SelftestMergeScript.ScoresAsTheSelftestAndRefusesOtherDraws
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/scripts/selftest_merge_test.py ${CMAKE_SOURCE_DIR})
set_tests_properties(SelftestMergeScript.ScoresAsTheSelftestAndRefusesOtherDraws PROPERTIES LABELS unit)

# Fuzzing: the seed-corpus writer is built always; the libFuzzer target only with clang and
# -DDEMLAB_FUZZ=ON (scripts/fuzz.sh, run by scripts/test.sh).
add_executable(make_fuzz_corpus fuzz/make_fuzz_corpus.cpp)
target_link_libraries(make_fuzz_corpus PRIVATE demlab_bus)
option(DEMLAB_FUZZ "Build the libFuzzer targets (clang only)" OFF)
if(DEMLAB_FUZZ)
  add_executable(envelope_fuzzer fuzz/envelope_fuzzer.cpp)
  target_compile_options(envelope_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(envelope_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(envelope_fuzzer PRIVATE demlab_bus)
endif()

# The live dashboard: its library alone (unit), then in a real browser against real runs (browser:
# Debian's chromium driven over chromedriver; screenshots in build/test-artefacts/dashboard/).
if(TARGET demlab_dashboard)
  file(GLOB DEMLAB_UNIT_DASHBOARD_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/dashboard/*_test.cpp)
  demlab_add_test(unit_dashboard SOURCES ${DEMLAB_UNIT_DASHBOARD_TESTS} LIBS demlab_dashboard LABELS unit)
  add_executable(browser_tests browser/dashboard_browser_test.cpp)
  target_link_libraries(browser_tests PRIVATE demlab_util PkgConfig::HTTPLIB GTest::gtest GTest::gtest_main)
  target_include_directories(browser_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(browser_tests PRIVATE DEMLAB_SOURCE_DIR="${CMAKE_SOURCE_DIR}" DEMLAB_BUILD_DIR="${CMAKE_BINARY_DIR}"
    DEMLAB_BINARY="$<TARGET_FILE:demlab>")
  add_dependencies(browser_tests demlab dem-solver load-controller analyzer)
  gtest_discover_tests(browser_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS browser TIMEOUT 400)
endif()

# demlab_gap: the sim-to-real gap diagnosis without processes: observations, observable vectors, the
# candidate catalogue and the statistics (docs/gap.md). driver/ (below) runs the DEM cases.
add_library(demlab_gap STATIC core/observations.cpp core/noise.cpp core/catalogue.cpp core/stats.cpp core/fields.cpp core/photoelastic.cpp)
target_include_directories(demlab_gap PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(demlab_gap PUBLIC demlab_util demlab_h5 dem_scenario Eigen3::Eigen)

# demlab_gap_driver: the diagnosis's simulation driver (the run cache, the search, the writers and the
# selftest): it runs `demlab run` case folders through demlab_exec and feeds their results to core/.
add_library(demlab_gap_driver STATIC driver/diagnosis.cpp driver/writers.cpp driver/selftest.cpp)
target_include_directories(demlab_gap_driver PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(demlab_gap_driver PUBLIC DEMLAB_VERSION="${PROJECT_VERSION}")
target_link_libraries(demlab_gap_driver PUBLIC demlab_gap demlab_exec dem_scenario)

# demlab_gap_library: the response library (library/): its plan, its files, and its build through the
# driver's run cache.
add_library(demlab_gap_library STATIC library/plan.cpp library/store.cpp library/build.cpp library/info.cpp library/observe.cpp library/diagnose.cpp library/validate.cpp library/selftest.cpp library/report.cpp library/runs.cpp library/confirm.cpp library/fields.cpp)
target_include_directories(demlab_gap_library PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(demlab_gap_library PUBLIC demlab_gap_driver demlab_gap_emulator demlab_gap nlohmann_json::nlohmann_json)

# demlab_gap_emulator: the library's emulator and the evidence over it (emulator/, inference/): pure
# statistics on rows, tested on made-up libraries.
add_library(demlab_gap_emulator STATIC emulator/shrinkage.cpp emulator/pchip.cpp emulator/emulator.cpp inference/evidence.cpp)
target_include_directories(demlab_gap_emulator PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(demlab_gap_emulator PUBLIC demlab_gap)

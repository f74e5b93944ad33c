add_executable(demlab demlab_main.cpp commands.cpp pack.cpp run.cpp monitor.cpp dashboard.cpp sweep.cpp gap.cpp plot.cpp)
target_include_directories(demlab PRIVATE ${CMAKE_SOURCE_DIR})
target_compile_definitions(demlab PRIVATE DEMLAB_VERSION="${PROJECT_VERSION}" DEMLAB_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_link_libraries(demlab PRIVATE dem_scenario demlab_bench dem_core demlab_bus demlab_gap demlab_gap_driver demlab_gap_library demlab_exec demlab_dashboard)
# the services demlab run starts
add_dependencies(demlab dem-solver load-controller analyzer)

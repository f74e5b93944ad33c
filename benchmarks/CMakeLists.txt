# Benchmarks are subcommands of `demlab` (demlab bench); this library holds their code.
add_library(demlab_bench STATIC bench.cpp bench_cosim.cpp)
target_include_directories(demlab_bench PUBLIC ${CMAKE_SOURCE_DIR})
target_compile_definitions(demlab_bench PRIVATE DEMLAB_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_link_libraries(demlab_bench PUBLIC dem_core dem_solver_service ana_core demlab_bus)

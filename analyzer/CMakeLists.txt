# ana_core: particle stress, Peters force chains, strong network, statistics (Eigen only).
add_library(ana_core STATIC core/chains.cpp)
target_include_directories(ana_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ana_core PUBLIC Eigen3::Eigen)

# analyzer: SUB to snapshots, PUB chain reports.
add_library(ana_service STATIC service/analyzer_service.cpp)
target_include_directories(ana_service PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ana_service PUBLIC ana_core demlab_bus)
add_executable(analyzer service/main.cpp)
target_link_libraries(analyzer PRIVATE ana_service)

add_executable(demlab demlab_main.cpp pack.cpp)
target_include_directories(demlab PRIVATE ${CMAKE_SOURCE_DIR})
target_compile_definitions(demlab PRIVATE DEMLAB_VERSION="${PROJECT_VERSION}" DEMLAB_GIT_COMMIT="${DEMLAB_GIT_COMMIT}")
target_link_libraries(demlab PRIVATE dem_scenario demlab_bench dem_core)

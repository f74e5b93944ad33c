# demlab_gap: the sim-to-real gap diagnosis without processes: observations, observable vectors, the
# candidate catalogue and the statistics (docs/gap.md). cli/gap.cpp runs the DEM cases.
add_library(demlab_gap STATIC core/observations.cpp core/catalogue.cpp core/stats.cpp core/fields.cpp core/photoelastic.cpp)
target_include_directories(demlab_gap PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(demlab_gap PUBLIC demlab_util demlab_h5 dem_scenario Eigen3::Eigen)

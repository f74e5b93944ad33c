# dem_core: the physics core. Depends on Eigen and OpenMP only (no bus, no storage, no TOML).
add_library(dem_core STATIC
  core/materials.cpp
  core/model.cpp
  core/state.cpp
  core/contact/registry.cpp
  core/neighbor/verlet_list.cpp
  core/forces.cpp
  core/pair_rows_lanes.cpp
  core/step.cpp
  core/measures.cpp
  core/packing.cpp
  core/checkpoint.cpp
  core/hold.cpp
)
target_include_directories(dem_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(dem_core PUBLIC demlab_util Eigen3::Eigen OpenMP::OpenMP_CXX)

# dem_scenario: TOML scenario files -> Model and initial State (toml++).
add_library(dem_scenario STATIC scenario/scenario.cpp scenario/build.cpp scenario/prepare.cpp scenario/sweep.cpp scenario/pack_job.cpp)
target_include_directories(dem_scenario PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(dem_scenario PUBLIC dem_core PRIVATE PkgConfig::TOMLPP)

# dem_solver_service + dem-solver: the engine behind a ROUTER (control) and a PUB (data) socket.
add_library(dem_solver_service STATIC service/solver_service.cpp service/snapshot.cpp)
target_include_directories(dem_solver_service PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(dem_solver_service PRIVATE DEMLAB_VERSION="${PROJECT_VERSION}")
target_link_libraries(dem_solver_service PUBLIC dem_scenario dem_core demlab_bus)
add_executable(dem-solver service/main.cpp)
target_link_libraries(dem-solver PRIVATE dem_solver_service)

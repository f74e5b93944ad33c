# ctl_core: loading program record and failure detection (no bus, no storage).
add_library(ctl_core STATIC core/loading.cpp)
target_include_directories(ctl_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ctl_core PUBLIC demlab_util)

# ctl_service + load-controller: the run's owner, over DEALER (control) and SUB (heartbeats, chains).
add_library(ctl_service STATIC service/controller_service.cpp)
target_include_directories(ctl_service PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(ctl_service PRIVATE DEMLAB_VERSION="${PROJECT_VERSION}")
target_link_libraries(ctl_service PUBLIC ctl_core dem_scenario demlab_bus demlab_h5)
add_executable(load-controller service/main.cpp)
target_link_libraries(load-controller PRIVATE ctl_service)

# ctl_core: loading program record and failure detection (no bus, no storage).
add_library(ctl_core STATIC core/loading.cpp)
target_include_directories(ctl_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ctl_core PUBLIC demlab_util)

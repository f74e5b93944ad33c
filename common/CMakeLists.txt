# demlab_util: errors and small helpers shared by every target (no third-party headers).
add_library(demlab_util STATIC util/errors.cpp)
target_include_directories(demlab_util PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

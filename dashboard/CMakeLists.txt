# demlab_dashboard: the live web page (`demlab dashboard`, `demlab run --dashboard`): a bus subscriber
# and an HTTP + Server-Sent Events server (Debian's cpp-httplib). The page's files (web/) are compiled
# in, so the program serves them itself, offline.
find_package(Threads REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET GLOBAL cpp-httplib)
set(DEMLAB_WEB_FILES ${CMAKE_CURRENT_SOURCE_DIR}/web/index.html ${CMAKE_CURRENT_SOURCE_DIR}/web/app.js ${CMAKE_CURRENT_SOURCE_DIR}/web/style.css)
set(DEMLAB_WEB_SOURCE ${CMAKE_CURRENT_BINARY_DIR}/generated/web_assets.cpp)
add_custom_command(OUTPUT ${DEMLAB_WEB_SOURCE}
  COMMAND ${CMAKE_COMMAND} -DIN_DIR=${CMAKE_CURRENT_SOURCE_DIR}/web -DOUT=${DEMLAB_WEB_SOURCE} -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_assets.cmake
  DEPENDS ${DEMLAB_WEB_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/embed_assets.cmake
  COMMENT "Embedding the dashboard's web files" VERBATIM)
add_library(demlab_dashboard STATIC
  run_history.cpp event_fanout.cpp access.cpp results_folder.cpp bus_feed.cpp http_server.cpp dashboard.cpp
  ${DEMLAB_WEB_SOURCE})
target_include_directories(demlab_dashboard PUBLIC ${CMAKE_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/common)
target_link_libraries(demlab_dashboard PUBLIC demlab_bus demlab_util PkgConfig::HTTPLIB Threads::Threads)

# demlab_util: errors and small helpers shared by every target; JSON is nlohmann's, command lines CLI11's.
# The commit is read at build time, not at configure time, so an incremental build stamps its results
# with the commit it was built from (cmake/git_commit.cmake).
set(DEMLAB_COMMIT_SOURCE ${CMAKE_BINARY_DIR}/generated/git_commit.cpp)
add_custom_target(demlab_git_commit
  BYPRODUCTS ${DEMLAB_COMMIT_SOURCE}
  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR} -DOUT=${DEMLAB_COMMIT_SOURCE} -P ${CMAKE_SOURCE_DIR}/cmake/git_commit.cmake
  COMMENT "Reading the git commit" VERBATIM)
add_library(demlab_util STATIC util/errors.cpp util/args.cpp util/files.cpp util/json_read.cpp ${DEMLAB_COMMIT_SOURCE})
add_dependencies(demlab_util demlab_git_commit)
target_include_directories(demlab_util PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(demlab_util PUBLIC nlohmann_json::nlohmann_json CLI11::CLI11)
# the CPU check runs before main in every executable (util/cpu_check.cpp): compiled into each consumer
target_sources(demlab_util INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/util/cpu_check.cpp)

# demlab_bus: the wire protocol (envelope decode + validation) and ZeroMQ socket helpers.
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZMQ REQUIRED IMPORTED_TARGET libzmq)
add_library(demlab_bus STATIC bus/protocol.cpp bus/socket.cpp bus/curve.cpp bus/monitor.cpp)
target_include_directories(demlab_bus PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(demlab_bus PUBLIC demlab_proto demlab_util PkgConfig::ZMQ)

# demlab_h5: the results file (HDF5 C API) and its XDMF sidecar.
find_package(HDF5 REQUIRED COMPONENTS C)
add_library(demlab_h5 STATIC h5/results_file.cpp h5/reader.cpp)
target_include_directories(demlab_h5 PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(demlab_h5 SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
target_compile_definitions(demlab_h5 PRIVATE ${HDF5_DEFINITIONS})
target_link_libraries(demlab_h5 PRIVATE ${HDF5_C_LIBRARIES} PUBLIC demlab_util)

# demlab_exec: running many case folders (a local process pool or a Slurm job array) and the plotting
# script, the sweep runner and the co-simulation launcher (`demlab run`); shared by the commands and the
# gap diagnosis's driver.
add_library(demlab_exec STATIC exec/executor.cpp exec/plot_script.cpp exec/sweep_runner.cpp exec/cosim_run.cpp)
target_include_directories(demlab_exec PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(demlab_exec PRIVATE DEMLAB_SOURCE_DIR="${CMAKE_SOURCE_DIR}" DEMLAB_VERSION="${PROJECT_VERSION}")
target_link_libraries(demlab_exec PUBLIC demlab_util dem_scenario demlab_bus)

# demlab_proto: the co-simulation messages (proto/demlab/v1/demlab.proto), generated C++.
find_package(Protobuf REQUIRED)
set(DEMLAB_PROTO ${CMAKE_CURRENT_SOURCE_DIR}/demlab/v1/demlab.proto)
set(GEN ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${GEN})
add_custom_command(
  OUTPUT ${GEN}/demlab/v1/demlab.pb.cc ${GEN}/demlab/v1/demlab.pb.h
  COMMAND protobuf::protoc --cpp_out=${GEN} -I ${CMAKE_CURRENT_SOURCE_DIR} ${DEMLAB_PROTO}
  DEPENDS ${DEMLAB_PROTO} protobuf::protoc
  COMMENT "protoc demlab/v1/demlab.proto")
add_library(demlab_proto STATIC ${GEN}/demlab/v1/demlab.pb.cc)
# generated code is not ours to warn about
target_compile_options(demlab_proto PRIVATE -w)
target_include_directories(demlab_proto SYSTEM PUBLIC ${GEN})
target_link_libraries(demlab_proto PUBLIC protobuf::libprotobuf)

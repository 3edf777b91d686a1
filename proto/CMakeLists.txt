# isodex_proto: the gRPC API (proto/isodex/v1/*.proto) compiled with
# Debian's protoc and grpc_cpp_plugin into C++ message and service code.
# The only folder with generated code; protobuf and gRPC types stay in
# proto/ and query/.
find_program(PROTOC_EXECUTABLE protoc REQUIRED)
find_program(GRPC_CPP_PLUGIN grpc_cpp_plugin REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(GRPCPP REQUIRED IMPORTED_TARGET grpc++ protobuf)
find_library(GRPCPP_REFLECTION_LIBRARY grpc++_reflection REQUIRED)

# The standard health protocol comes from Debian's grpc-proto package (the
# clients' side: `isodex query health`, tests); the server's side is the
# default health service built into libgrpc++.
find_path(GRPC_PROTO_DIR grpc/health/v1/health.proto PATHS /usr/share/grpc-proto REQUIRED)

set(ISODEX_PROTO_OUT ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${ISODEX_PROTO_OUT})
set(ISODEX_PROTO_SOURCES)
foreach(entry "${CMAKE_CURRENT_SOURCE_DIR}|isodex/v1/isodex.proto"
              "${GRPC_PROTO_DIR}|grpc/health/v1/health.proto")
  string(REPLACE "|" ";" entry "${entry}")
  list(GET entry 0 root)
  list(GET entry 1 proto)
  string(REGEX REPLACE "\\.proto$" "" base ${proto})
  set(outs ${ISODEX_PROTO_OUT}/${base}.pb.cc ${ISODEX_PROTO_OUT}/${base}.pb.h
           ${ISODEX_PROTO_OUT}/${base}.grpc.pb.cc ${ISODEX_PROTO_OUT}/${base}.grpc.pb.h)
  add_custom_command(
    OUTPUT ${outs}
    COMMAND ${PROTOC_EXECUTABLE} -I ${root}
            --cpp_out=${ISODEX_PROTO_OUT} --grpc_out=${ISODEX_PROTO_OUT}
            --plugin=protoc-gen-grpc=${GRPC_CPP_PLUGIN}
            ${root}/${proto}
    DEPENDS ${root}/${proto}
    COMMENT "protoc ${proto}")
  list(APPEND ISODEX_PROTO_SOURCES ${ISODEX_PROTO_OUT}/${base}.pb.cc
       ${ISODEX_PROTO_OUT}/${base}.grpc.pb.cc)
endforeach()

add_library(isodex_proto ${ISODEX_PROTO_SOURCES})
# Generated code: no project warnings.
target_compile_options(isodex_proto PRIVATE -w)
target_include_directories(isodex_proto SYSTEM PUBLIC ${ISODEX_PROTO_OUT})
# Server reflection (query/server.cc) comes with it.
target_link_libraries(isodex_proto PUBLIC PkgConfig::GRPCPP ${GRPCPP_REFLECTION_LIBRARY})

# For the Python client test (tests/CMakeLists.txt).
set(ISODEX_PROTO_DIR ${CMAKE_CURRENT_SOURCE_DIR} PARENT_SCOPE)
set(ISODEX_GRPC_PROTO_DIR ${GRPC_PROTO_DIR} PARENT_SCOPE)


# isodex_search: inter-model similarity over a part store (ranking by the
# FLANN descriptor indexes, verification by core/model_match). No gRPC,
# SQL or OpenCASCADE type here.
add_library(isodex_search
  similar_search.cc
  ranking.cc
  verification.cc
  net_cache.cc
  record_nets.cc
  store_indexes.cc
  duplicates.cc
)
target_include_directories(isodex_search PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(isodex_search
  PUBLIC isodex_core isodex_storage absl::status absl::statusor absl::strings)

# isodex_service: the gRPC service (server, client, load generator) over
# the store; proto<->value conversion and status mapping in one place
# (proto_convert). gRPC and protobuf types stay in proto/ and query/: the
# public headers server.h, client.h and loadtest.h have none.
add_library(isodex_service
  proto_convert.cc
  detector_process.cc
  call_watchdog.cc
  server.cc
  server_security.cc
  server_store.cc
  upload_dir.cc
  client.cc
  loadtest.cc
)
target_include_directories(isodex_service PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(isodex_service
  PUBLIC isodex_search isodex_storage isodex_indexer absl::status absl::statusor
         absl::strings absl::str_format
  PRIVATE isodex_proto)

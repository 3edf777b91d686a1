# isodex_search: inter-model similarity over a part store (ranking by the
# FLANN descriptor indexes, verification by core/model_match). No gRPC,
# SQL or OpenCASCADE type here.
add_library(isodex_search
  similar_search.cc
)
target_include_directories(isodex_search PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(isodex_search
  PUBLIC isodex_core isodex_storage absl::status absl::statusor absl::strings)

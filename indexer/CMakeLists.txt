# isodex_indexer: batch indexing of model files into the store, each model
# in an isolated worker process (fork; POSIX/Linux). Orchestration only: the
# detection is core/, the storage is storage/, and the thinning of the
# stored net to what verification uses is query/ (isodex_search).
add_library(isodex_indexer
  detect_file.cc
  indexer.cc
  model_files.cc
  model_precheck.cc
  model_work.cc
  progress.cc
  record_wire.cc
  sha256.cc
  worker_process.cc
)
target_include_directories(isodex_indexer PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(isodex_indexer
  PUBLIC isodex_core isodex_occt isodex_storage isodex_search absl::status absl::statusor absl::strings
         absl::str_format)

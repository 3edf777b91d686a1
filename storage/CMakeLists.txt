# isodex_storage: the persistent store of parts and detections (SQLite) and
# the nearest-neighbour indexes over stored vectors (FLANN). The only
# library allowed to use sqlite3; no sqlite3 or FLANN type in its public
# headers.
add_library(isodex_storage
  checksum.cc
  part_record.cc
  record_codec.cc
  record_checks.cc
  vector_rows.cc
  sqlite_db.cc
  sqlite_rows.cc
  part_rows.cc
  migrations.cc
  sqlite_store.cc
  vector_index.cc
  stored_index.cc
)
target_include_directories(isodex_storage PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(isodex_storage SYSTEM PRIVATE ${FLANN_INCLUDE_DIR})
target_link_libraries(isodex_storage
  PUBLIC isodex_core absl::status absl::statusor absl::strings absl::span
  PRIVATE SQLite::SQLite3 ${LZ4_LIBRARY})

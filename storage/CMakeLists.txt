# isodex_storage: the persistent store of parts and detections (SQLite or
# PostgreSQL through libpq) and
# the nearest-neighbour indexes over stored vectors (FLANN). The only
# library allowed to use sqlite3 and libpq; no sqlite3, libpq or FLANN type
# in its public headers.
add_library(isodex_storage
  checksum.cc
  file_write.cc
  part_record.cc
  record_codec.cc
  record_checks.cc
  vector_rows.cc
  sqlite_db.cc
  sql_rows.cc
  part_rows.cc
  migrations.cc
  store_queries.cc
  sqlite_store.cc
  pg_db.cc
  pg_schema.cc
  pg_store.cc
  open_store.cc
  index_jobs.cc
  vector_index.cc
  stored_index.cc
)
target_include_directories(isodex_storage PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(isodex_storage SYSTEM PRIVATE ${FLANN_INCLUDE_DIR})
target_link_libraries(isodex_storage
  PUBLIC isodex_core absl::status absl::statusor absl::strings absl::span
  PRIVATE SQLite::SQLite3 PostgreSQL::PostgreSQL ${LZ4_LIBRARY})

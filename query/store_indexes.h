// The descriptor indexes and part ids of a store, as a similar search or a
// duplicate scan opens them (internal to query/).
#ifndef ISODEX_QUERY_STORE_INDEXES_H_
#define ISODEX_QUERY_STORE_INDEXES_H_

#include <cstdint>
#include <string>
#include <unordered_map>

#include "absl/status/statusor.h"
#include "storage/part_store.h"
#include "storage/vector_index.h"

namespace isodex {

// The index of `kind` of the store `db_path`: for a SQLite file, the index
// file beside it, brought in step (OpenStoredIndex); for a PostgreSQL
// database, built in memory from the store's vector rows (no file: the
// database may be on another host, and every server builds its own). An
// empty index when the store has no vectors of that kind. Store and index
// errors are passed on.
absl::StatusOr<VectorIndex> OpenIndexOfKind(PartStore& store, const std::string& db_path,
                                            VectorKind kind);

// Store key -> part id of every indexed part.
absl::StatusOr<std::unordered_map<int64_t, std::string>> IndexedPartIds(PartStore& store);

}  // namespace isodex

#endif  // ISODEX_QUERY_STORE_INDEXES_H_

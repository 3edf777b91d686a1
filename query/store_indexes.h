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

// The index of `kind` beside the store at `db_path`, brought in step
// (OpenStoredIndex); an empty index when the store has no vectors of that
// kind. Store and index errors are passed on.
absl::StatusOr<VectorIndex> OpenIndexOfKind(PartStore& store, const std::string& db_path,
                                            VectorKind kind);

// Store key -> part id of every indexed part.
absl::StatusOr<std::unordered_map<int64_t, std::string>> IndexedPartIds(PartStore& store);

}  // namespace isodex

#endif  // ISODEX_QUERY_STORE_INDEXES_H_

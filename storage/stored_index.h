// A VectorIndex kept in a file next to the store and in step with it
// (docs/schema.md, "Index files"). On open the file is validated before
// any of it is used; a missing, damaged, foreign or stale file is brought
// up to date from the store: incrementally (only the parts added or
// removed since the file was written are read) when that is a small
// change, by a full rebuild otherwise, and written back atomically.
#ifndef ISODEX_STORAGE_STORED_INDEX_H_
#define ISODEX_STORAGE_STORED_INDEX_H_

#include <cstdint>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "storage/part_store.h"
#include "storage/vector_index.h"
#include "storage/vector_rows.h"

namespace isodex {

struct StoredIndexOptions {
  // A full rebuild from the store replaces incremental updating when the
  // rows to add plus the rows to remove exceed this fraction of the rows
  // the store holds. Default 0.25: reading the difference costs about as
  // much per row as a rebuild, and a large difference means the file is
  // mostly obsolete.
  double rebuild_fraction = 0.25;
  // Write the file back when it was missing, damaged or changed. Default
  // true; a failed write is reported in StoredIndexReport::save_status,
  // the index is returned anyway.
  bool write_back = true;
  VectorIndexOptions index;
};

// Persistent in logs only.
enum class IndexOpenAction {
  kLoaded,   // the file matched the store
  kUpdated,  // the file was stale; the difference was applied
  kRebuilt,  // the file was unusable or too stale; rebuilt from the store
};

struct StoredIndexReport {
  IndexOpenAction action = IndexOpenAction::kLoaded;
  // Why the file was not used as it was (its load error, "stale: ..."),
  // empty for kLoaded.
  std::string reason;
  int64_t added_rows = 0;    // rows read from the store
  int64_t removed_rows = 0;  // rows of the file dropped
  bool saved = false;        // the file was (re)written
  absl::Status save_status;  // error of the write, if any
};

struct OpenedIndex {
  VectorIndex index;
  StoredIndexReport report;
};

// "<db_path>.<VectorKindName(kind)>.idx".
std::string IndexPathFor(const std::string& db_path, VectorKind kind);

// Loads the index of `kind` from `path`, brings it in step with `store`
// and writes it back when needed. Errors are the store's (reading rows,
// DataLoss when stored rows do not match their stamps); problems of the
// index file are never errors, they cause a rebuild.
absl::StatusOr<OpenedIndex> OpenStoredIndex(
    PartStore& store, VectorKind kind, const std::string& path,
    const StoredIndexOptions& options = {});

// Brings an in-memory index in step with the store (after Put or Delete):
// adds the chunks the index lacks, removes those the store no longer has,
// rebuilding when the difference exceeds options.rebuild_fraction. The
// file is not touched (report.saved is false).
absl::StatusOr<StoredIndexReport> SyncIndex(
    PartStore& store, VectorKind kind, VectorIndex& index,
    const StoredIndexOptions& options = {});

}  // namespace isodex

#endif  // ISODEX_STORAGE_STORED_INDEX_H_

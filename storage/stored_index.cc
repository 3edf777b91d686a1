#include "storage/stored_index.h"

#include <algorithm>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/status_macros.h"

namespace isodex {
namespace {

// Reads the chunks of `keys`; a part deleted since it was listed is skipped
// (the next sync drops it anyway).
absl::StatusOr<std::vector<VectorChunk>> ReadChunks(
    PartStore& store, VectorKind kind, const std::vector<int64_t>& keys) {
  return store.ReadVectorChunks(kind, keys);
}

}  // namespace

std::string IndexPathFor(const std::string& db_path, VectorKind kind) {
  return absl::StrCat(db_path, ".", Sv(VectorKindName(kind)), ".idx");
}

absl::StatusOr<StoredIndexReport> SyncIndex(PartStore& store, VectorKind kind,
                                            VectorIndex& index,
                                            const StoredIndexOptions& options) {
  ISODEX_ASSIGN_OR_RETURN(const int32_t dims, store.VectorDims(kind));
  ISODEX_ASSIGN_OR_RETURN(const std::vector<ChunkStamp> stamps,
                          store.ListVectorChunks(kind));
  const uint64_t tag = VectorFeatureTag(kind);
  StoredIndexReport report;

  // Differences by key: a changed part always has a new key, but compare
  // whole stamps so that any mismatch is replaced.
  const std::vector<ChunkStamp> held = index.Stamps();
  std::vector<int64_t> to_add, to_remove;
  int64_t store_rows = 0;
  size_t i = 0, j = 0;
  while (i < stamps.size() || j < held.size()) {
    if (j == held.size() ||
        (i < stamps.size() && stamps[i].key < held[j].key)) {
      to_add.push_back(stamps[i].key);
      report.added_rows += stamps[i].rows;
      store_rows += stamps[i++].rows;
    } else if (i == stamps.size() || held[j].key < stamps[i].key) {
      to_remove.push_back(held[j].key);
      report.removed_rows += held[j++].rows;
    } else {
      if (stamps[i] != held[j]) {
        to_remove.push_back(held[j].key);
        to_add.push_back(stamps[i].key);
        report.removed_rows += held[j].rows;
        report.added_rows += stamps[i].rows;
      }
      store_rows += stamps[i].rows;
      ++i;
      ++j;
    }
  }

  const bool foreign = index.feature_tag() != tag ||
                       (index.dims() != 0 && dims != 0 && index.dims() != dims);
  if (!foreign && to_add.empty() && to_remove.empty()) return report;

  const bool rebuild =
      foreign || static_cast<double>(report.added_rows + report.removed_rows) >
                     options.rebuild_fraction *
                         static_cast<double>(std::max<int64_t>(store_rows, 1));
  if (rebuild) {
    report.action = IndexOpenAction::kRebuilt;
    report.reason =
        foreign
            ? "index holds other vectors"
            : absl::StrCat("stale: ", report.added_rows, " rows to add, ",
                           report.removed_rows, " to remove of ", store_rows);
    report.removed_rows = index.size();
    std::vector<int64_t> keys;
    for (const ChunkStamp& s : stamps) keys.push_back(s.key);
    ISODEX_ASSIGN_OR_RETURN(std::vector<VectorChunk> chunks,
                            ReadChunks(store, kind, keys));
    report.added_rows = 0;
    for (const VectorChunk& c : chunks) report.added_rows += c.rows();
    VectorIndex fresh(dims, tag, options.index);
    ISODEX_RETURN_IF_ERROR(fresh.AddChunks(std::move(chunks)));
    index = std::move(fresh);
    return report;
  }

  report.action = IndexOpenAction::kUpdated;
  report.reason = absl::StrCat("stale: ", to_add.size(), " parts to add, ",
                               to_remove.size(), " to remove");
  for (int64_t key : to_remove) ISODEX_RETURN_IF_ERROR(index.RemoveChunk(key));
  ISODEX_ASSIGN_OR_RETURN(std::vector<VectorChunk> chunks,
                          ReadChunks(store, kind, to_add));
  report.added_rows = 0;
  for (const VectorChunk& c : chunks) report.added_rows += c.rows();
  ISODEX_RETURN_IF_ERROR(index.AddChunks(std::move(chunks)));
  return report;
}

absl::StatusOr<OpenedIndex> OpenStoredIndex(PartStore& store, VectorKind kind,
                                            const std::string& path,
                                            const StoredIndexOptions& options) {
  ISODEX_ASSIGN_OR_RETURN(const int32_t dims, store.VectorDims(kind));
  const uint64_t tag = VectorFeatureTag(kind);
  absl::StatusOr<VectorIndex> loaded =
      VectorIndex::Load(path, dims, tag, options.index);
  OpenedIndex out{
      loaded.ok() ? std::move(*loaded) : VectorIndex(dims, tag, options.index),
      {}};
  ISODEX_ASSIGN_OR_RETURN(out.report,
                          SyncIndex(store, kind, out.index, options));
  if (!loaded.ok()) {
    // Whatever SyncIndex did, it started from nothing.
    out.report.action = IndexOpenAction::kRebuilt;
    out.report.reason = std::string(loaded.status().message());
    out.report.removed_rows = 0;
  }
  if (out.report.action != IndexOpenAction::kLoaded && options.write_back) {
    out.report.save_status = out.index.Save(path);
    out.report.saved = out.report.save_status.ok();
  }
  return out;
}

}  // namespace isodex

#include "query/store_indexes.h"

#include <utility>

#include "storage/open_store.h"
#include "storage/stored_index.h"

namespace isodex {

absl::StatusOr<VectorIndex> OpenIndexOfKind(PartStore& store, const std::string& db_path,
                                            VectorKind kind) {
  absl::StatusOr<int32_t> dims = store.VectorDims(kind);
  if (!dims.ok()) return dims.status();
  if (*dims == 0) return VectorIndex(0, VectorFeatureTag(kind));
  if (IsPostgresUri(db_path)) {
    VectorIndex index(*dims, VectorFeatureTag(kind));
    if (absl::StatusOr<StoredIndexReport> r = SyncIndex(store, kind, index); !r.ok())
      return r.status();
    return index;
  }
  absl::StatusOr<OpenedIndex> opened = OpenStoredIndex(store, kind, IndexPathFor(db_path, kind));
  if (!opened.ok()) return opened.status();
  return std::move(opened->index);
}

absl::StatusOr<std::unordered_map<int64_t, std::string>> IndexedPartIds(PartStore& store) {
  std::unordered_map<int64_t, std::string> ids;
  ListOptions lo;
  lo.page_size = kMaxPageSize;
  lo.status = PartStatus::kIndexed;
  while (true) {
    absl::StatusOr<ListPage> page = store.List(lo);
    if (!page.ok()) return page.status();
    for (const PartSummary& s : page->parts) ids[s.key] = s.part_id;
    if (page->next_page_token.empty()) break;
    lo.page_token = page->next_page_token;
  }
  return ids;
}

}  // namespace isodex

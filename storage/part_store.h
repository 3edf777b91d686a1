// The store of parts and their detections, as an interface: SqliteStore
// implements it over one SQLite file, PgStore over a PostgreSQL database
// (storage/open_store.h picks one from a --db string). Every failure is a status value; nothing aborts or throws.
#ifndef ISODEX_STORAGE_PART_STORE_H_
#define ISODEX_STORAGE_PART_STORE_H_

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "storage/part_record.h"
#include "storage/vector_rows.h"

namespace isodex {

struct ListOptions {
  // Parts per page, in [1, kMaxPageSize]; others are InvalidArgument.
  int32_t page_size = 100;
  // Empty for the first page, else the next_page_token of the previous page.
  std::string page_token;
  // Only parts with this status, when set.
  std::optional<PartStatus> status;
};
inline constexpr int32_t kMaxPageSize = 1000;

struct ListPage {
  std::vector<PartSummary> parts;  // in increasing part_id (byte order)
  std::string next_page_token;     // empty on the last page
};

class PartStore {
 public:
  virtual ~PartStore() = default;

  // Stores `record` under record.part_id, replacing any part of that id
  // (its faces, detection, signatures and descriptors) atomically: after an
  // error the store holds exactly what it held before. The part gets a new
  // key. InvalidArgument for an empty part_id, signatures not sorted by
  // strictly increasing face or naming a face out of range, per-face
  // descriptors not one per face or of unequal dimension, any other value
  // out of range (CheckRecordRanges, storage/record_checks.h), or a
  // descriptor dimension other than the one the store already holds for
  // that kind.
  // FailedPrecondition when the store is read-only or has seen corruption.
  virtual absl::Status Put(const PartRecord& record) = 0;

  // The full record. NotFound when no part has that id; DataLoss when its
  // stored data is damaged, including any value out of range
  // (CheckRecordRanges): a damaged or edited store never hands out a
  // surface type, face number or count that later code cannot index with.
  virtual absl::StatusOr<PartRecord> Get(const std::string& part_id) = 0;

  // The summary only (no faces, detection or signatures read). NotFound
  // when absent.
  virtual absl::StatusOr<PartSummary> GetSummary(
      const std::string& part_id) = 0;
  // The summary of the part stored under `key` (PartSummary::key, also
  // RowKey of a vector row id). NotFound when no current part has it.
  virtual absl::StatusOr<PartSummary> GetSummaryByKey(int64_t key) = 0;

  // Removes the part and everything stored with it. NotFound when absent.
  virtual absl::Status Delete(const std::string& part_id) = 0;

  // One page of summaries. InvalidArgument for a bad page size or a token
  // that this store did not produce.
  virtual absl::StatusOr<ListPage> List(const ListOptions& options) = 0;

  // Ids of the parts whose file content has this sha256, sorted.
  virtual absl::StatusOr<std::vector<std::string>> FindBySha256(
      const std::string& sha256) = 0;

  // Number of parts (with that status, when set).
  virtual absl::StatusOr<int64_t> Count(
      std::optional<PartStatus> status = std::nullopt) = 0;

  // A number that differs between two calls on this object when the store
  // was changed in between by anyone else: another object (connection) of
  // this process or another process. Changes made through this object do
  // not move it. Cheap (no data read); a reader polls it to see that its
  // derived state (an index snapshot) is stale.
  virtual absl::StatusOr<int64_t> ChangeCounter() = 0;

  // --- Sources of the vector indexes (storage/stored_index.h) ---
  // The dimension of the vectors of `kind` held by the store: kSignatureDims
  // for signatures, that of any stored descriptor of the kind, 0 when none.
  virtual absl::StatusOr<int32_t> VectorDims(VectorKind kind) = 0;
  // The stamps of all non-empty chunks of `kind`, sorted by key; reads no
  // vector data.
  virtual absl::StatusOr<std::vector<ChunkStamp>> ListVectorChunks(
      VectorKind kind) = 0;
  // The chunk of `kind` of the part stored under `key`. NotFound when no
  // current part has that key; DataLoss when the rows read do not match the
  // stamp stored with them.
  virtual absl::StatusOr<VectorChunk> ReadVectorChunk(VectorKind kind,
                                                      int64_t key) = 0;
  // The chunks of `kind` of the parts stored under `keys`, in the order of
  // `keys`, leaving out the keys that no current part has; other errors as
  // ReadVectorChunk. This default reads them one by one; a store reached
  // over a network reads them in one snapshot (fewer round trips).
  virtual absl::StatusOr<std::vector<VectorChunk>> ReadVectorChunks(
      VectorKind kind, const std::vector<int64_t>& keys) {
    std::vector<VectorChunk> chunks;
    chunks.reserve(keys.size());
    for (int64_t key : keys) {
      absl::StatusOr<VectorChunk> chunk = ReadVectorChunk(kind, key);
      if (absl::IsNotFound(chunk.status())) continue;
      if (!chunk.ok()) return chunk.status();
      chunks.push_back(*std::move(chunk));
    }
    return chunks;
  }
};

}  // namespace isodex

#endif  // ISODEX_STORAGE_PART_STORE_H_

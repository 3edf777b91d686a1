// A nearest-neighbour index over rows (64-bit id, float vector of fixed
// dimension) grouped in chunks (one per part, storage/vector_rows.h), with
// its own file format (docs/schema.md, "Index files"). Euclidean search
// through FLANN k-d trees (KDTreeSingleIndex), exact or (1 + eps)-bounded; chunks can be added
// and removed incrementally, the trees being rebuilt when that pays. No
// FLANN type here.
#ifndef ISODEX_STORAGE_VECTOR_INDEX_H_
#define ISODEX_STORAGE_VECTOR_INDEX_H_

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "storage/vector_rows.h"

namespace isodex {

struct Neighbor {
  int64_t id = 0;         // row id
  float distance = 0.0f;  // Euclidean
};

struct VectorIndexOptions {
  // Rows added since the last full build sit in a small second tree that
  // is rebuilt on every change, and removed rows are masked in the main
  // tree; everything is folded into one new main tree when those rows
  // together exceed this fraction of the main tree's rows. Default 0.25:
  // adding one part then costs a build over at most a quarter of the rows
  // (amortised about an eighth of a full build), queries search two trees.
  double rebuild_fraction = 0.25;
};

// File format constants (docs/schema.md).
inline constexpr char kIndexFileMagic[8] = {'I', 'S', 'D', 'X',
                                            'I', 'D', 'X', '1'};
inline constexpr uint32_t kIndexFileVersion = 2;
inline constexpr size_t kIndexFileHeaderBytes = 64;

// Const methods may run concurrently; others need exclusive access. A
// moved-from index may only be assigned to or destroyed.
class VectorIndex {
 public:
  // An empty index for vectors of `dims` (0: taken from the first chunk
  // with rows) whose meaning is `feature_tag` (VectorFeatureTag).
  VectorIndex(int32_t dims, uint64_t feature_tag,
              const VectorIndexOptions& options = {});
  VectorIndex(VectorIndex&& other) noexcept;
  VectorIndex& operator=(VectorIndex&& other) noexcept;
  ~VectorIndex();

  int32_t dims() const;
  uint64_t feature_tag() const;
  // Live rows and chunks.
  int64_t size() const;
  int64_t chunk_count() const;
  bool HasChunk(int64_t key) const;
  // The stamps of the chunks held, sorted by key.
  std::vector<ChunkStamp> Stamps() const;
  // SourceChecksum(Stamps()).
  uint64_t SourceChecksum() const;
  // Copies of the rows of one chunk; NotFound when absent.
  absl::StatusOr<VectorChunk> GetChunk(int64_t key) const;

  // Adds chunks (those without rows are ignored). On error nothing is
  // added: AlreadyExists for a key held or repeated, InvalidArgument for a
  // dimension other than dims(), values not rows * dims, a row id whose
  // RowKey is not the chunk key, or ids not strictly increasing.
  absl::Status AddChunks(std::vector<VectorChunk> chunks);
  absl::Status AddChunk(VectorChunk chunk);
  // Removes a chunk's rows from results. NotFound when absent.
  absl::Status RemoveChunk(int64_t key);
  // Rebuilds the tree over the live rows now, releasing removed rows.
  absl::Status Rebuild();

  // The k rows nearest `query` (size dims()), nearest first, ties by id;
  // fewer when the index holds fewer. Exact when eps is 0. With eps > 0
  // the search is approximate (FLANN's bound): a branch of the tree is
  // skipped when its squared distance times (1 + eps) exceeds the k-th
  // squared distance found so far, so the i-th row returned lies within
  // sqrt(1 + eps) times the true i-th distance; fewer branches are
  // visited, which is what keeps large indexes fast (SimilarOptions::
  // approximate_above). InvalidArgument for a query of the wrong size,
  // k < 0 or eps < 0.
  absl::StatusOr<std::vector<Neighbor>> Knn(absl::Span<const float> query,
                                            int32_t k, float eps = 0.0f) const;
  // The rows within `radius` (inclusive) of `query`, nearest first, ties by
  // id; only the nearest max_results when max_results > 0. Exact.
  absl::StatusOr<std::vector<Neighbor>> Radius(absl::Span<const float> query,
                                               float radius,
                                               int32_t max_results = 0) const;

  // Writes the index file: to a temporary file beside `path`, then renamed
  // over it, so readers see the old or the new file, never a partial one.
  absl::Status Save(const std::string& path) const;
  // Reads an index file, validating everything before any row is used:
  //   NotFound           no file
  //   DataLoss           truncated or oversized, bad magic, a header or
  //                      payload checksum mismatch, inconsistent tables
  //   FailedPrecondition another format version, dimension or feature tag
  static absl::StatusOr<VectorIndex> Load(
      const std::string& path, int32_t dims, uint64_t feature_tag,
      const VectorIndexOptions& options = {});
  // Load's checks over the bytes of an index file (`path` only names it in
  // errors): DataLoss or FailedPrecondition as Load. Every count is bounded
  // by the bytes present before it sizes anything, so no input, however
  // crafted, reads outside `bytes` or allocates more than it holds.
  static absl::StatusOr<VectorIndex> Parse(
      std::string_view bytes, const std::string& path, int32_t dims,
      uint64_t feature_tag, const VectorIndexOptions& options = {});

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace isodex

#endif  // ISODEX_STORAGE_VECTOR_INDEX_H_

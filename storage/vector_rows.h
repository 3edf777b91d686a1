// The rows of the nearest-neighbour indexes (docs/schema.md, "Vector
// rows"): which float vector each stored object contributes, under which
// 64-bit row id, grouped in one chunk per part. Pure code shared by every
// PartStore implementation and by VectorIndex.
#ifndef ISODEX_STORAGE_VECTOR_ROWS_H_
#define ISODEX_STORAGE_VECTOR_ROWS_H_

#include <array>
#include <cstdint>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "storage/part_record.h"

namespace isodex {

// Persistent values (they enter index file tags): do not renumber.
enum class VectorKind : int {
  kSignature = 0,         // one row per non-umbilic net point
  kGlobalDescriptor = 1,  // one row per part with a global descriptor
  kFaceDescriptor = 2,    // one row per face with a descriptor
};
inline constexpr int kVectorKindCount = 3;
// "signature", "global_descriptor", "face_descriptor".
std::string_view VectorKindName(VectorKind kind);

// Row ids: the part's store key in the high 32 bits, a local index in the
// low 32 bits (kSignature: the point's position in the part's signatures,
// counted over all faces in order, umbilic points included; kFaceDescriptor:
// the face index; kGlobalDescriptor: 0). Keys must be in [1, 2^31).
inline int64_t MakeRowId(int64_t key, uint32_t local) {
  return static_cast<int64_t>((static_cast<uint64_t>(key) << 32) | local);
}
inline int64_t RowKey(int64_t row_id) {
  return static_cast<int64_t>(static_cast<uint64_t>(row_id) >> 32);
}
inline uint32_t RowLocal(int64_t row_id) {
  return static_cast<uint32_t>(static_cast<uint64_t>(row_id) & 0xffffffffu);
}
inline constexpr int64_t kMaxPartKey = (int64_t{1} << 31) - 1;

// Signature rows are (asinh(k1 / f), asinh(k2 / f)) with an absolute
// curvature floor f (1/mm): as in core/pairing.cc the relative curvature
// tolerance becomes a fixed radius, but f is fixed across parts so that
// vectors of different parts compare. f = 1e-3/mm: radii above 1 m count
// as flat.
inline constexpr int kSignatureDims = 2;
inline constexpr double kSignatureCurvatureFloor = 1e-3;
std::array<float, kSignatureDims> SignatureFeature(const StoredSignature& s);

// Identifies what the vectors of a kind mean (feature definition and its
// parameters); stored in index files so that a definition change forces a
// rebuild.
uint64_t VectorFeatureTag(VectorKind kind);

// All rows one part contributes to one index, in row id order.
struct VectorChunk {
  int64_t key = 0;
  int32_t dims = 0;
  std::vector<int64_t> ids;   // row ids; RowKey(id) == key
  std::vector<float> values;  // ids.size() * dims, row-major
  int64_t rows() const { return static_cast<int64_t>(ids.size()); }
};

// What identifies a chunk's content without its data.
struct ChunkStamp {
  int64_t key = 0;
  uint64_t hash = 0;  // ChunkHash of the chunk
  int64_t rows = 0;
  bool operator==(const ChunkStamp& o) const {
    return key == o.key && hash == o.hash && rows == o.rows;
  }
  bool operator!=(const ChunkStamp& o) const { return !(*this == o); }
};

// FNV-1a 64 over, per row in order, RowLocal(id) (u32) then the values
// (f32), all little-endian. Independent of the key, so the store computes
// it before the key is assigned.
uint64_t ChunkHash(const VectorChunk& chunk);
ChunkStamp StampOf(const VectorChunk& chunk);

// FNV-1a 64 over (key, hash, rows) of the stamps in increasing key order:
// the "checksum of the source rows" recorded in an index file. `stamps`
// must be sorted by key.
uint64_t SourceChecksum(const std::vector<ChunkStamp>& stamps);

// The chunk of `kind` for a part stored under `key`. Empty (no rows, dims
// of the kind, 0 for descriptors that are absent) when the part has none.
VectorChunk SignatureChunk(int64_t key,
                           const std::vector<FaceSignatures>& signatures);
VectorChunk GlobalDescriptorChunk(int64_t key, const PartDescriptors& d);
VectorChunk FaceDescriptorChunk(int64_t key, const PartDescriptors& d);
VectorChunk ChunkOf(VectorKind kind, int64_t key, const PartRecord& record);

}  // namespace isodex

#endif  // ISODEX_STORAGE_VECTOR_ROWS_H_

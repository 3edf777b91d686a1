// Blob encodings of the store (layouts in docs/schema.md): little-endian
// whatever the host, versioned where the layout may change. Pure code, no
// I/O; decoding validates sizes and never reads out of bounds.
#ifndef ISODEX_STORAGE_RECORD_CODEC_H_
#define ISODEX_STORAGE_RECORD_CODEC_H_

#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "storage/part_record.h"

namespace isodex {

// Signature blob, layout 1: u32 layout (= 1), u32 count, then count records
// of 45 bytes: position, normal, t1 (9 x f32), k1, k2 (2 x f32), flags (u8,
// bit 0 = umbilic).
inline constexpr uint32_t kSignatureBlobLayout = 1;
inline constexpr size_t kSignatureBlobHeaderBytes = 8;
inline constexpr size_t kSignatureRecordBytes = 45;
std::string EncodeSignatures(const std::vector<StoredSignature>& points);
// DataLoss on a wrong layout, size or flags.
absl::StatusOr<std::vector<StoredSignature>> DecodeSignatures(
    std::string_view blob);

// Float vector blob: the values as f32, no header (count = bytes / 4).
std::string EncodeFloats(const std::vector<float>& values);
// DataLoss when the size is not a multiple of 4.
absl::StatusOr<std::vector<float>> DecodeFloats(std::string_view blob);

// Face adjacency blob: pairs as 2 x i32 each.
std::string EncodeAdjacency(
    const std::vector<std::pair<int32_t, int32_t>>& pairs);
// DataLoss when the size is not a multiple of 8.
absl::StatusOr<std::vector<std::pair<int32_t, int32_t>>> DecodeAdjacency(
    std::string_view blob);

}  // namespace isodex

#endif  // ISODEX_STORAGE_RECORD_CODEC_H_

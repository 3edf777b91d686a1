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

// Signature blob, layout 2: all the signatures of one part in one blob,
// quantised (docs/schema.md). Header: u32 layout (= 2), u32 face entries,
// u32 points, u32 stored payload bytes, u8 compression (0 none, 1 LZ4
// block), 7 zero bytes, f64 x 3 position origin, f64 x 3 position step,
// u64 FNV-1a 64 of the header's first 72 bytes and the stored payload. Raw
// payload, column by column: per face entry u32 face and u32 count; per
// point u16 x, y, z (origin + q step), u16 x 2 octahedral normal, u16 t1
// angle around the normal, u16 x 2 asinh-quantised k1, k2, and u8 flags
// (bit 0 umbilic, bit 1 unoriented); every u16 column stored as its high
// bytes, then its low bytes.
inline constexpr uint32_t kPartSignatureBlobLayout = 2;
inline constexpr size_t kPartSignatureHeaderBytes = 80;
inline constexpr size_t kPartSignaturePointBytes = 17;  // raw payload per point
inline constexpr size_t kPartSignatureFaceBytes = 8;    // raw payload per face entry
// Quantisation errors of layout 2, at most: position half a step per axis
// (step = extent of the part's points on that axis / 65535); normal and t1
// 1e-4 rad; curvatures 2.5e-4 relative, or 2.5e-7 / mm near 0, their
// magnitude clamped to 4,400 / mm.
inline constexpr double kSignatureAngleError = 1e-4;
inline constexpr double kSignatureCurvatureRelativeError = 2.5e-4;
inline constexpr double kSignatureCurvatureAbsoluteError = 2.5e-7;
inline constexpr double kSignatureCurvatureMax = 4400.0;
std::string EncodePartSignatures(const std::vector<FaceSignatures>& faces);
// DataLoss on a wrong layout, size, checksum, compression, flag byte, or
// face entries not strictly increasing or not adding up to the points.
absl::StatusOr<std::vector<FaceSignatures>> DecodePartSignatures(std::string_view blob);
// What layout 2 stores of `faces`: DecodePartSignatures(EncodePartSignatures(faces)).
std::vector<FaceSignatures> QuantisedSignatures(const std::vector<FaceSignatures>& faces);

// Float vector blob: the values as f32, no header (count = bytes / 4).
std::string EncodeFloats(const std::vector<float>& values);
// DataLoss when the size is not a multiple of 4.
absl::StatusOr<std::vector<float>> DecodeFloats(std::string_view blob);

// Patch faces blob (symmetries.patch_faces, schema v3): the faces of a
// symmetry's two patches as LEB128 varints: count a, count b, then each
// face as the zigzag-encoded difference from the previous one (from 0).
// About one byte a face for sorted lists.
std::string EncodePatchFaces(const std::vector<int32_t>& a, const std::vector<int32_t>& b);
// DataLoss on an overlong, non-canonical or unterminated varint (so a
// blob that decodes encodes to the same bytes), a face outside int32,
// counts the bytes cannot hold, or trailing bytes.
absl::Status DecodePatchFaces(std::string_view blob, std::vector<int32_t>* a,
                              std::vector<int32_t>* b);

// Face table blob (parts.face_table, schema v4): every face of a part with
// its descriptor and the face adjacency, in one blob (docs/schema.md).
// Header (40 bytes): u32 layout (= 1), u32 faces, u32 descriptor dims, u32
// adjacency pairs, u32 raw payload bytes, u32 stored payload bytes, u8
// compression (0 none, 1 LZ4 block), 7 zero bytes, u64 FNV-1a 64 of the
// header's first 32 bytes and the stored payload. Raw payload, column by
// column: per face u8 surface type, u8 flags (bit 0 reversed), u32
// signature count, f32 area, f32 x 6 box (min rounded down, max up, so the
// stored box holds the face), then per descriptor dimension one f32
// column; each multi-byte column stored as byte planes, most significant
// first; then per adjacency pair two LEB128 varints, zigzag(a - previous
// a) and zigzag(b - a). Face i is face index i.
inline constexpr uint32_t kFaceTableLayout = 1;
inline constexpr size_t kFaceTableHeaderBytes = 40;
struct FaceTable {
  std::vector<FaceInfo> faces;  // index, surface, reversed, area, bbox
  std::vector<int64_t> signature_counts;          // per face: stored net points
  std::vector<std::vector<float>> descriptors;    // none, or one per face
  std::vector<std::pair<int32_t, int32_t>> adjacency;
};
// The face table of `r`: its faces, per face the points of r.signatures,
// its face descriptors and its adjacency.
FaceTable FaceTableOf(const PartRecord& r);
// InvalidArgument when a face's index is not its position, the counts or
// descriptors are not one per face (descriptors: of one size > 0), a
// count is outside u32, or a finite area or box coordinate lies beyond
// the float range.
absl::StatusOr<std::string> EncodeFaceTable(const FaceTable& table);
// DataLoss on a wrong layout, size, checksum, compression, flag byte,
// varint or trailing bytes.
absl::StatusOr<FaceTable> DecodeFaceTable(std::string_view blob);
// What the face table keeps of `r`: its faces' areas and boxes as f32 (the
// descriptors are f32 already), as Get returns them.
void QuantiseFaceTable(PartRecord* r);

// Detection blob (parts.detection, schema v4): the isometry classes with
// their clusters, the symmetries with their patches and the groups of a
// part in one blob (docs/schema.md). Header (40 bytes): u32 layout (= 1),
// u32 classes, u32 symmetries, u32 groups, u32 varint bytes, u32 floats,
// u32 stored payload bytes, u8 compression (0 none, 1 LZ4 block), 3 zero
// bytes, u64 FNV-1a 64 of the header's first 32 bytes and the stored
// payload. Raw payload: the integers of every object in order as zigzag
// LEB128 varints, then its real numbers as f32 in four byte planes, most
// significant first (field order in record_codec.cc). Reals read back as
// the nearest float: about 1e-5 mm on a part of 100 mm, 1e-7 rad.
inline constexpr uint32_t kDetectionBlobLayout = 1;
inline constexpr size_t kDetectionHeaderBytes = 40;
// InvalidArgument when a finite real lies beyond the float range.
absl::StatusOr<std::string> EncodeDetectionBlob(const Detection& d);
// Fills the classes, symmetries and groups of *d (its counts, timings and
// seed are left alone). DataLoss on a wrong layout, size, checksum,
// compression, varint, an integer outside int32, or counts the payload
// cannot hold.
absl::Status DecodeDetectionBlob(std::string_view blob, Detection* d);
// What the detection blob keeps of `d`: every real number as a float.
void QuantiseDetection(Detection* d);

// Face adjacency blob: pairs as 2 x i32 each.
std::string EncodeAdjacency(
    const std::vector<std::pair<int32_t, int32_t>>& pairs);
// DataLoss when the size is not a multiple of 8.
absl::StatusOr<std::vector<std::pair<int32_t, int32_t>>> DecodeAdjacency(
    std::string_view blob);

}  // namespace isodex

#endif  // ISODEX_STORAGE_RECORD_CODEC_H_

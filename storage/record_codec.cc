#include "storage/record_codec.h"

#include "storage/little_endian.h"

#include <cstring>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"

namespace isodex {
namespace {

using le::GetF32;
using le::GetU32;
using le::PutF32;
using le::PutU32;

void PutVec3f(const Eigen::Vector3f& v, std::string* out) {
  for (int i = 0; i < 3; ++i) PutF32(v[i], out);
}

Eigen::Vector3f GetVec3f(const char* p) {
  return Eigen::Vector3f(GetF32(p), GetF32(p + 4), GetF32(p + 8));
}

}  // namespace

std::string EncodeSignatures(const std::vector<StoredSignature>& points) {
  std::string out;
  out.reserve(kSignatureBlobHeaderBytes +
              points.size() * kSignatureRecordBytes);
  PutU32(kSignatureBlobLayout, &out);
  PutU32(static_cast<uint32_t>(points.size()), &out);
  for (const StoredSignature& s : points) {
    PutVec3f(s.position, &out);
    PutVec3f(s.normal, &out);
    PutVec3f(s.t1, &out);
    PutF32(s.k1, &out);
    PutF32(s.k2, &out);
    // Flags: bit 0 umbilic, bit 1 unoriented (records written before the
    // bit existed read as oriented, as they were detected).
    out.push_back(static_cast<char>((s.umbilic ? 1 : 0) | (s.oriented ? 0 : 2)));
  }
  return out;
}

absl::StatusOr<std::vector<StoredSignature>> DecodeSignatures(
    std::string_view blob) {
  if (blob.size() < kSignatureBlobHeaderBytes)
    return absl::DataLossError(
        absl::StrCat("signature blob of ", blob.size(), " bytes is too short"));
  const uint32_t layout = GetU32(blob.data());
  if (layout != kSignatureBlobLayout)
    return absl::DataLossError(
        absl::StrCat("signature blob has unknown layout ", layout));
  const uint64_t count = GetU32(blob.data() + 4);
  if (blob.size() != kSignatureBlobHeaderBytes + count * kSignatureRecordBytes)
    return absl::DataLossError(absl::StrCat("signature blob of ", blob.size(),
                                            " bytes does not hold ", count,
                                            " records"));
  std::vector<StoredSignature> points(count);
  const char* p = blob.data() + kSignatureBlobHeaderBytes;
  for (StoredSignature& s : points) {
    s.position = GetVec3f(p);
    s.normal = GetVec3f(p + 12);
    s.t1 = GetVec3f(p + 24);
    s.k1 = GetF32(p + 36);
    s.k2 = GetF32(p + 40);
    const unsigned char flags = static_cast<unsigned char>(p[44]);
    if (flags > 3)
      return absl::DataLossError(
          absl::StrCat("signature record has unknown flags ", int{flags}));
    s.umbilic = (flags & 1) != 0;
    s.oriented = (flags & 2) == 0;
    p += kSignatureRecordBytes;
  }
  return points;
}

std::string EncodeFloats(const std::vector<float>& values) {
  std::string out;
  out.reserve(values.size() * 4);
  for (float v : values) PutF32(v, &out);
  return out;
}

absl::StatusOr<std::vector<float>> DecodeFloats(std::string_view blob) {
  if (blob.size() % 4 != 0)
    return absl::DataLossError(absl::StrCat(
        "float vector blob of ", blob.size(), " bytes is not a multiple of 4"));
  std::vector<float> values(blob.size() / 4);
  for (size_t i = 0; i < values.size(); ++i)
    values[i] = GetF32(blob.data() + 4 * i);
  return values;
}

std::string EncodeAdjacency(
    const std::vector<std::pair<int32_t, int32_t>>& pairs) {
  std::string out;
  out.reserve(pairs.size() * 8);
  for (const auto& [a, b] : pairs) {
    PutU32(static_cast<uint32_t>(a), &out);
    PutU32(static_cast<uint32_t>(b), &out);
  }
  return out;
}

absl::StatusOr<std::vector<std::pair<int32_t, int32_t>>> DecodeAdjacency(
    std::string_view blob) {
  if (blob.size() % 8 != 0)
    return absl::DataLossError(absl::StrCat("adjacency blob of ", blob.size(),
                                            " bytes is not a multiple of 8"));
  std::vector<std::pair<int32_t, int32_t>> pairs(blob.size() / 8);
  for (size_t i = 0; i < pairs.size(); ++i) {
    pairs[i].first = static_cast<int32_t>(GetU32(blob.data() + 8 * i));
    pairs[i].second = static_cast<int32_t>(GetU32(blob.data() + 8 * i + 4));
  }
  return pairs;
}

}  // namespace isodex

#include "storage/record_codec.h"

#include "storage/little_endian.h"

#include <Eigen/Geometry>
#include <lz4.h>
#include <lz4hc.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "storage/checksum.h"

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

// --- Layout 2 ---

constexpr double kPi = 3.14159265358979323846;
constexpr double kCurvatureFloor = 1e-3;  // 1/mm: asinh(k / floor) is quantised
constexpr double kCurvatureRange = 16.0;  // |asinh(k / floor)| <= 16: |k| <= 4,443 / mm
constexpr double kCurvatureStep = kCurvatureRange / 32767.0;
constexpr uint64_t kMaxRawPayload = uint64_t{1} << 30;

void PutF64(double v, std::string* out) {
  uint64_t bits;
  std::memcpy(&bits, &v, sizeof bits);
  le::PutU64(bits, out);
}

double GetF64(const char* p) {
  const uint64_t bits = le::GetU64(p);
  double v;
  std::memcpy(&v, &bits, sizeof v);
  return v;
}

// A u16 column: its high bytes, then its low bytes (the high bytes of
// neighbouring points repeat, which LZ4 finds).
void PutColumn(const std::vector<uint16_t>& column, std::string* out) {
  for (uint16_t v : column) out->push_back(static_cast<char>(v >> 8));
  for (uint16_t v : column) out->push_back(static_cast<char>(v & 0xFF));
}

std::vector<uint16_t> GetColumn(const char* p, size_t n) {
  std::vector<uint16_t> column(n);
  for (size_t i = 0; i < n; ++i)
    column[i] = static_cast<uint16_t>((static_cast<unsigned char>(p[i]) << 8) |
                                      static_cast<unsigned char>(p[n + i]));
  return column;
}

uint16_t Quantise(double x, double lo, double hi, double steps) {
  if (!(hi > lo)) return 0;
  const double q = std::round((x - lo) / (hi - lo) * steps);
  return static_cast<uint16_t>(std::clamp(q, 0.0, steps));
}

// Octahedral map of a unit vector to [0, 65535]^2 and back.
std::pair<uint16_t, uint16_t> EncodeNormal(const Eigen::Vector3d& v) {
  Eigen::Vector3d n = v;
  const double l1 = std::abs(n.x()) + std::abs(n.y()) + std::abs(n.z());
  if (!(l1 > 0) || !std::isfinite(l1)) n = Eigen::Vector3d::UnitZ();
  else n /= l1;
  double x = n.x(), y = n.y();
  if (n.z() < 0) {
    const double fx = (1 - std::abs(y)) * (x >= 0 ? 1 : -1);
    const double fy = (1 - std::abs(x)) * (y >= 0 ? 1 : -1);
    x = fx;
    y = fy;
  }
  return {Quantise(x, -1, 1, 65535), Quantise(y, -1, 1, 65535)};
}

Eigen::Vector3d DecodeNormal(uint16_t u, uint16_t v) {
  double x = u / 65535.0 * 2 - 1, y = v / 65535.0 * 2 - 1;
  const double z = 1 - std::abs(x) - std::abs(y);
  if (z < 0) {
    const double fx = (1 - std::abs(y)) * (x >= 0 ? 1 : -1);
    const double fy = (1 - std::abs(x)) * (y >= 0 ? 1 : -1);
    x = fx;
    y = fy;
  }
  return Eigen::Vector3d(x, y, z).normalized();
}

// A tangent basis that depends on the (decoded) normal alone.
void TangentBasis(const Eigen::Vector3d& n, Eigen::Vector3d* b1, Eigen::Vector3d* b2) {
  const Eigen::Vector3d a =
      std::abs(n.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
  *b1 = a.cross(n).normalized();
  *b2 = n.cross(*b1);
}

uint16_t EncodeAngle(const Eigen::Vector3d& t, const Eigen::Vector3d& n) {
  Eigen::Vector3d b1, b2;
  TangentBasis(n, &b1, &b2);
  const double x = t.dot(b1), y = t.dot(b2);
  if (!(std::abs(x) + std::abs(y) > 0) || !std::isfinite(x + y)) return 32768;  // angle 0
  const double q = std::round((std::atan2(y, x) + kPi) / (2 * kPi) * 65536.0);
  return static_cast<uint16_t>(static_cast<uint32_t>(q) & 0xFFFF);
}

Eigen::Vector3d DecodeAngle(uint16_t q, const Eigen::Vector3d& n) {
  Eigen::Vector3d b1, b2;
  TangentBasis(n, &b1, &b2);
  const double a = q / 65536.0 * 2 * kPi - kPi;
  return std::cos(a) * b1 + std::sin(a) * b2;
}

uint16_t EncodeCurvature(float k) {
  const double q = std::round(std::asinh(k / kCurvatureFloor) / kCurvatureStep);
  return static_cast<uint16_t>(static_cast<int32_t>(std::clamp(q, -32767.0, 32767.0)) + 32768);
}

float DecodeCurvature(uint16_t u) {
  const int32_t q = static_cast<int32_t>(u) - 32768;
  return static_cast<float>(kCurvatureFloor * std::sinh(q * kCurvatureStep));
}

// The points' box: origin and step per axis (step 0 on a flat axis).
void PositionFrame(const std::vector<FaceSignatures>& faces, Eigen::Vector3d* origin,
                   Eigen::Vector3d* step) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(0), hi = lo;
  bool any = false;
  for (const FaceSignatures& f : faces)
    for (const StoredSignature& s : f.points) {
      const Eigen::Vector3d x = s.position.cast<double>();
      lo = any ? lo.cwiseMin(x) : x;
      hi = any ? hi.cwiseMax(x) : x;
      any = true;
    }
  *origin = lo;
  *step = (hi - lo) / 65535.0;
}

uint64_t PayloadChecksum(std::string_view header72, std::string_view raw) {
  Fnv1a64 h;
  h.Update(header72);
  h.Update(raw);
  return h.value();
}

std::string RawPayload(const std::vector<FaceSignatures>& faces, const Eigen::Vector3d& origin,
                       const Eigen::Vector3d& step, size_t n) {
  std::string raw;
  raw.reserve(faces.size() * kPartSignatureFaceBytes + n * kPartSignaturePointBytes);
  for (const FaceSignatures& f : faces) {
    PutU32(static_cast<uint32_t>(f.face), &raw);
    PutU32(static_cast<uint32_t>(f.points.size()), &raw);
  }
  std::vector<std::vector<uint16_t>> columns(8);
  for (auto& c : columns) c.reserve(n);
  std::string flags;
  flags.reserve(n);
  for (const FaceSignatures& f : faces)
    for (const StoredSignature& s : f.points) {
      for (int k = 0; k < 3; ++k) {
        const double q = step[k] > 0 ? std::round((s.position[k] - origin[k]) / step[k]) : 0.0;
        columns[k].push_back(static_cast<uint16_t>(std::clamp(q, 0.0, 65535.0)));
      }
      const auto [u, v] = EncodeNormal(s.normal.cast<double>());
      columns[3].push_back(u);
      columns[4].push_back(v);
      columns[5].push_back(EncodeAngle(s.t1.cast<double>(), DecodeNormal(u, v)));
      columns[6].push_back(EncodeCurvature(s.k1));
      columns[7].push_back(EncodeCurvature(s.k2));
      flags.push_back(static_cast<char>((s.umbilic ? 1 : 0) | (s.oriented ? 0 : 2)));
    }
  for (const auto& c : columns) PutColumn(c, &raw);
  raw += flags;
  return raw;
}

}  // namespace

std::string EncodePartSignatures(const std::vector<FaceSignatures>& faces) {
  size_t n = 0;
  for (const FaceSignatures& f : faces) n += f.points.size();
  Eigen::Vector3d origin, step;
  PositionFrame(faces, &origin, &step);
  const std::string raw = RawPayload(faces, origin, step, n);
  std::string packed(static_cast<size_t>(LZ4_compressBound(static_cast<int>(raw.size()))), '\0');
  const int packed_size = LZ4_compress_HC(raw.data(), packed.data(), static_cast<int>(raw.size()),
                                          static_cast<int>(packed.size()), LZ4HC_CLEVEL_DEFAULT);
  const bool compress = packed_size > 0 && static_cast<size_t>(packed_size) < raw.size();
  packed.resize(compress ? static_cast<size_t>(packed_size) : 0);
  std::string out;
  PutU32(kPartSignatureBlobLayout, &out);
  PutU32(static_cast<uint32_t>(faces.size()), &out);
  PutU32(static_cast<uint32_t>(n), &out);
  PutU32(static_cast<uint32_t>(compress ? packed.size() : raw.size()), &out);
  out.push_back(compress ? 1 : 0);
  out.append(7, '\0');
  for (int k = 0; k < 3; ++k) PutF64(origin[k], &out);
  for (int k = 0; k < 3; ++k) PutF64(step[k], &out);
  const std::string& stored = compress ? packed : raw;
  le::PutU64(PayloadChecksum(out, stored), &out);
  out += stored;
  return out;
}

namespace {

// The raw payload of a layout-2 blob whose header has been read.
absl::StatusOr<std::string> UnpackPayload(std::string_view blob, uint64_t raw_size) {
  const std::string_view stored = blob.substr(kPartSignatureHeaderBytes);
  const unsigned char compression = static_cast<unsigned char>(blob[16]);
  for (size_t i = 17; i < 24; ++i)
    if (blob[i] != 0) return absl::DataLossError("signature blob: reserved header bytes not 0");
  if (compression == 0) {
    if (stored.size() != raw_size)
      return absl::DataLossError(absl::StrCat("signature blob: ", stored.size(),
                                              " payload bytes, expected ", raw_size));
    return std::string(stored);
  }
  if (compression != 1)
    return absl::DataLossError(
        absl::StrCat("signature blob: unknown compression ", int{compression}));
  // LZ4 expands at most 255-fold: a larger claim is damage, not data.
  if (raw_size > 255 * static_cast<uint64_t>(stored.size()) + 16)
    return absl::DataLossError("signature blob: payload size does not fit its compressed size");
  std::string raw(raw_size, '\0');
  const int got = LZ4_decompress_safe(stored.data(), raw.data(), static_cast<int>(stored.size()),
                                      static_cast<int>(raw.size()));
  if (got < 0 || static_cast<uint64_t>(got) != raw_size)
    return absl::DataLossError("signature blob: damaged compressed payload");
  return raw;
}

// The face entries of a raw payload; DataLoss unless strictly increasing
// and adding up to n points.
absl::Status ReadFaceEntries(const char* p, size_t faces, uint64_t n,
                             std::vector<FaceSignatures>* out) {
  uint64_t total = 0;
  int64_t previous = -1;
  out->resize(faces);
  for (FaceSignatures& f : *out) {
    const uint32_t face = GetU32(p), count = GetU32(p + 4);
    p += kPartSignatureFaceBytes;
    if (face > 0x7FFFFFFFu || static_cast<int64_t>(face) <= previous)
      return absl::DataLossError(
          absl::StrCat("signature blob: face ", face, " after face ", previous));
    previous = face;
    f.face = static_cast<int32_t>(face);
    total += count;
    if (total > n) break;
    f.points.resize(count);
  }
  if (total != n)
    return absl::DataLossError(
        absl::StrCat("signature blob: face entries hold ", total, " points, expected ", n));
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<std::vector<FaceSignatures>> DecodePartSignatures(std::string_view blob) {
  if (blob.size() < kPartSignatureHeaderBytes)
    return absl::DataLossError(
        absl::StrCat("signature blob of ", blob.size(), " bytes is too short"));
  const uint32_t layout = GetU32(blob.data());
  if (layout != kPartSignatureBlobLayout)
    return absl::DataLossError(absl::StrCat("signature blob has unknown layout ", layout));
  const uint64_t faces = GetU32(blob.data() + 4), n = GetU32(blob.data() + 8);
  const uint64_t stored = GetU32(blob.data() + 12);
  if (blob.size() != kPartSignatureHeaderBytes + stored)
    return absl::DataLossError(absl::StrCat("signature blob of ", blob.size(),
                                            " bytes does not hold its ", stored,
                                            " payload bytes"));
  const uint64_t raw_size = faces * kPartSignatureFaceBytes + n * kPartSignaturePointBytes;
  if (raw_size > kMaxRawPayload)
    return absl::DataLossError(absl::StrCat("signature blob claims ", n, " points"));
  Eigen::Vector3d origin, step;
  for (int k = 0; k < 3; ++k) {
    origin[k] = GetF64(blob.data() + 24 + 8 * k);
    step[k] = GetF64(blob.data() + 48 + 8 * k);
  }
  if (!origin.allFinite() || !step.allFinite() || (step.array() < 0).any())
    return absl::DataLossError("signature blob: position frame not finite");
  if (PayloadChecksum(blob.substr(0, 72), blob.substr(kPartSignatureHeaderBytes)) !=
      le::GetU64(blob.data() + 72))
    return absl::DataLossError("signature blob: checksum mismatch");
  absl::StatusOr<std::string> raw = UnpackPayload(blob, raw_size);
  if (!raw.ok()) return raw.status();
  std::vector<FaceSignatures> out;
  if (absl::Status s = ReadFaceEntries(raw->data(), faces, n, &out); !s.ok()) return s;
  const char* p = raw->data() + faces * kPartSignatureFaceBytes;
  std::vector<std::vector<uint16_t>> c;
  for (int k = 0; k < 8; ++k, p += 2 * n) c.push_back(GetColumn(p, n));
  size_t i = 0;
  for (FaceSignatures& f : out)
    for (StoredSignature& s : f.points) {
      for (int k = 0; k < 3; ++k)
        s.position[k] = static_cast<float>(origin[k] + c[k][i] * step[k]);
      const Eigen::Vector3d normal = DecodeNormal(c[3][i], c[4][i]);
      s.normal = normal.cast<float>();
      s.t1 = DecodeAngle(c[5][i], normal).cast<float>();
      s.k1 = DecodeCurvature(c[6][i]);
      s.k2 = DecodeCurvature(c[7][i]);
      const unsigned char flags = static_cast<unsigned char>(p[i]);
      if (flags > 3)
        return absl::DataLossError(
            absl::StrCat("signature record has unknown flags ", int{flags}));
      s.umbilic = (flags & 1) != 0;
      s.oriented = (flags & 2) == 0;
      ++i;
    }
  return out;
}

std::vector<FaceSignatures> QuantisedSignatures(const std::vector<FaceSignatures>& faces) {
  absl::StatusOr<std::vector<FaceSignatures>> out =
      DecodePartSignatures(EncodePartSignatures(faces));
  return out.ok() ? *std::move(out) : std::vector<FaceSignatures>{};
}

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

namespace {

void PutVarint(uint64_t v, std::string* out) {
  while (v >= 0x80) {
    out->push_back(static_cast<char>((v & 0x7F) | 0x80));
    v >>= 7;
  }
  out->push_back(static_cast<char>(v));
}

// False on an unterminated, overlong (more than 10 bytes, or past 64
// bits) or non-canonical (ending in a 0 byte after the first) varint, so
// that each value has one encoding.
bool GetVarint(std::string_view* in, uint64_t* v) {
  *v = 0;
  for (int shift = 0; shift < 70 && !in->empty(); shift += 7) {
    const unsigned char b = static_cast<unsigned char>(in->front());
    in->remove_prefix(1);
    if ((shift == 63 && b > 1) || (shift > 0 && b == 0)) return false;
    *v |= static_cast<uint64_t>(b & 0x7F) << shift;
    if ((b & 0x80) == 0) return true;
  }
  return false;
}

}  // namespace

std::string EncodePatchFaces(const std::vector<int32_t>& a, const std::vector<int32_t>& b) {
  std::string out;
  PutVarint(a.size(), &out);
  PutVarint(b.size(), &out);
  for (const std::vector<int32_t>* faces : {&a, &b}) {
    int64_t previous = 0;
    for (int32_t f : *faces) {
      const int64_t d = static_cast<int64_t>(f) - previous;
      PutVarint((static_cast<uint64_t>(d) << 1) ^ static_cast<uint64_t>(d >> 63), &out);
      previous = f;
    }
  }
  return out;
}

absl::Status DecodePatchFaces(std::string_view blob, std::vector<int32_t>* a,
                              std::vector<int32_t>* b) {
  uint64_t na = 0, nb = 0;
  if (!GetVarint(&blob, &na) || !GetVarint(&blob, &nb))
    return absl::DataLossError("patch faces blob: damaged counts");
  if (na > blob.size() || nb > blob.size() - na)
    return absl::DataLossError(absl::StrCat("patch faces blob: ", blob.size(),
                                            " bytes cannot hold ", na, " + ", nb, " faces"));
  a->clear();
  b->clear();
  for (auto [faces, n] : {std::pair{a, na}, std::pair{b, nb}}) {
    int64_t previous = 0;
    for (uint64_t i = 0; i < n; ++i) {
      uint64_t z = 0;
      if (!GetVarint(&blob, &z)) return absl::DataLossError("patch faces blob: damaged face");
      const int64_t d = static_cast<int64_t>(z >> 1) ^ -static_cast<int64_t>(z & 1);
      if (d < INT32_MIN - previous || d > INT32_MAX - previous)
        return absl::DataLossError("patch faces blob: face outside int32");
      previous += d;
      faces->push_back(static_cast<int32_t>(previous));
    }
  }
  if (!blob.empty())
    return absl::DataLossError(
        absl::StrCat("patch faces blob has ", blob.size(), " trailing bytes"));
  return absl::OkStatus();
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

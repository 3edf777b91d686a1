#include "storage/record_codec.h"

#include "storage/little_endian.h"

#include <Eigen/Geometry>
#include <lz4.h>
#include <lz4hc.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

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

// `raw` LZ4-compressed (high compression) when that is smaller, else as
// it is; *compressed says which.
std::string PackPayload(const std::string& raw, bool* compressed) {
  std::string packed(static_cast<size_t>(LZ4_compressBound(static_cast<int>(raw.size()))), '\0');
  const int size = LZ4_compress_HC(raw.data(), packed.data(), static_cast<int>(raw.size()),
                                   static_cast<int>(packed.size()), LZ4HC_CLEVEL_DEFAULT);
  *compressed = size > 0 && static_cast<size_t>(size) < raw.size();
  if (!*compressed) return raw;
  packed.resize(static_cast<size_t>(size));
  return packed;
}

// The raw payload of `raw_size` bytes that `stored` holds with
// `compression` (0 none, 1 LZ4 block); DataLoss naming `what` otherwise.
absl::StatusOr<std::string> UnpackPayload(std::string_view stored, unsigned char compression,
                                          uint64_t raw_size, const std::string& what) {
  if (compression == 0) {
    if (stored.size() != raw_size)
      return absl::DataLossError(absl::StrCat(what, ": ", stored.size(),
                                              " payload bytes, expected ", raw_size));
    return std::string(stored);
  }
  if (compression != 1)
    return absl::DataLossError(absl::StrCat(what, ": unknown compression ", int{compression}));
  // LZ4 expands at most 255-fold: a larger claim is damage, not data.
  if (raw_size > 255 * static_cast<uint64_t>(stored.size()) + 16)
    return absl::DataLossError(
        absl::StrCat(what, ": payload size does not fit its compressed size"));
  std::string raw(raw_size, '\0');
  const int got = LZ4_decompress_safe(stored.data(), raw.data(), static_cast<int>(stored.size()),
                                      static_cast<int>(raw.size()));
  if (got < 0 || static_cast<uint64_t>(got) != raw_size)
    return absl::DataLossError(absl::StrCat(what, ": damaged compressed payload"));
  return raw;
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
  bool compress = false;
  const std::string stored = PackPayload(raw, &compress);
  std::string out;
  PutU32(kPartSignatureBlobLayout, &out);
  PutU32(static_cast<uint32_t>(faces.size()), &out);
  PutU32(static_cast<uint32_t>(n), &out);
  PutU32(static_cast<uint32_t>(stored.size()), &out);
  out.push_back(compress ? 1 : 0);
  out.append(7, '\0');
  for (int k = 0; k < 3; ++k) PutF64(origin[k], &out);
  for (int k = 0; k < 3; ++k) PutF64(step[k], &out);
  le::PutU64(PayloadChecksum(out, stored), &out);
  out += stored;
  return out;
}

namespace {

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
  for (size_t i = 17; i < 24; ++i)
    if (blob[i] != 0) return absl::DataLossError("signature blob: reserved header bytes not 0");
  absl::StatusOr<std::string> raw =
      UnpackPayload(blob.substr(kPartSignatureHeaderBytes), static_cast<unsigned char>(blob[16]),
                    raw_size, "signature blob");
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

// --- Face table, layout 1 ---

namespace {

constexpr int kFaceFixedBytes = 2 + 4 + 4 + 6 * 4;  // surface, flags, count, area, box

// A column of `width`-byte values as byte planes, most significant first.
template <typename U>
void PutPlanes(const std::vector<U>& column, int width, std::string* out) {
  for (int b = width - 1; b >= 0; --b)
    for (U v : column) out->push_back(static_cast<char>((static_cast<uint64_t>(v) >> (8 * b)) & 0xFF));
}

template <typename U>
std::vector<U> GetPlanes(const char* p, size_t n, int width) {
  std::vector<U> column(n, 0);
  for (int b = width - 1; b >= 0; --b, p += n)
    for (size_t i = 0; i < n; ++i)
      column[i] = static_cast<U>(column[i] | (static_cast<U>(static_cast<unsigned char>(p[i])) << (8 * b)));
  return column;
}

uint32_t FloatBits(float f) {
  uint32_t bits;
  std::memcpy(&bits, &f, sizeof bits);
  return bits;
}

float BitsFloat(uint32_t bits) {
  float f;
  std::memcpy(&f, &bits, sizeof f);
  return f;
}

// `v` as a float: the nearest one, or the one below (down) or above it.
// False for a finite value beyond the float range.
bool ToFloat(double v, int direction, float* out) {
  if (std::isnan(v) || std::isinf(v)) {
    *out = static_cast<float>(v);
    return true;
  }
  if (std::abs(v) > std::numeric_limits<float>::max()) return false;
  float f = static_cast<float>(v);
  if (direction < 0 && static_cast<double>(f) > v)
    f = std::nextafter(f, -std::numeric_limits<float>::infinity());
  if (direction > 0 && static_cast<double>(f) < v)
    f = std::nextafter(f, std::numeric_limits<float>::infinity());
  *out = f;
  return true;
}

uint64_t Zigzag(int64_t d) { return (static_cast<uint64_t>(d) << 1) ^ static_cast<uint64_t>(d >> 63); }
int64_t Unzigzag(uint64_t z) { return static_cast<int64_t>(z >> 1) ^ -static_cast<int64_t>(z & 1); }

}  // namespace

FaceTable FaceTableOf(const PartRecord& r) {
  FaceTable t;
  t.faces = r.model.faces;
  t.signature_counts.assign(t.faces.size(), 0);
  for (const FaceSignatures& f : r.signatures)
    if (f.face >= 0 && static_cast<size_t>(f.face) < t.faces.size())
      t.signature_counts[f.face] = static_cast<int64_t>(f.points.size());
  t.descriptors = r.descriptors.per_face;
  t.adjacency = r.model.adjacency;
  return t;
}

absl::StatusOr<std::string> EncodeFaceTable(const FaceTable& t) {
  const size_t n = t.faces.size();
  if (t.signature_counts.size() != n)
    return absl::InvalidArgumentError(absl::StrCat("face table: ", t.signature_counts.size(),
                                                   " signature counts for ", n, " faces"));
  if (!t.descriptors.empty() && t.descriptors.size() != n)
    return absl::InvalidArgumentError(
        absl::StrCat("face table: ", t.descriptors.size(), " descriptors for ", n, " faces"));
  const size_t dims = t.descriptors.empty() ? 0 : t.descriptors.front().size();
  std::vector<uint8_t> surface(n), flags(n);
  std::vector<uint32_t> counts(n), area(n);
  std::vector<std::vector<uint32_t>> box(6, std::vector<uint32_t>(n));
  std::vector<std::vector<uint32_t>> desc(dims, std::vector<uint32_t>(n));
  for (size_t i = 0; i < n; ++i) {
    const FaceInfo& f = t.faces[i];
    if (f.index != static_cast<int64_t>(i))
      return absl::InvalidArgumentError(
          absl::StrCat("face table: face ", i, " has index ", f.index));
    if (t.signature_counts[i] < 0 || t.signature_counts[i] > int64_t{0xFFFFFFFF})
      return absl::InvalidArgumentError(
          absl::StrCat("face table: face ", i, " signature count ", t.signature_counts[i]));
    surface[i] = static_cast<uint8_t>(f.surface);
    flags[i] = f.reversed ? 1 : 0;
    counts[i] = static_cast<uint32_t>(t.signature_counts[i]);
    float v = 0.0f;
    if (!ToFloat(f.area, 0, &v))
      return absl::InvalidArgumentError(absl::StrCat("face table: face ", i, " area ", f.area,
                                                     " beyond the float range"));
    area[i] = FloatBits(v);
    for (int k = 0; k < 6; ++k) {
      const double c = k < 3 ? f.bbox.min[k] : f.bbox.max[k - 3];
      if (!ToFloat(c, k < 3 ? -1 : 1, &v))
        return absl::InvalidArgumentError(absl::StrCat("face table: face ", i, " box coordinate ",
                                                       c, " beyond the float range"));
      box[k][i] = FloatBits(v);
    }
    if (dims > 0) {
      if (t.descriptors[i].size() != dims)
        return absl::InvalidArgumentError(absl::StrCat(
            "face table: face ", i, " descriptor of dimension ", t.descriptors[i].size(),
            ", face 0's is ", dims));
      for (size_t d = 0; d < dims; ++d) desc[d][i] = FloatBits(t.descriptors[i][d]);
    }
  }
  std::string raw;
  PutPlanes(surface, 1, &raw);
  PutPlanes(flags, 1, &raw);
  PutPlanes(counts, 4, &raw);
  PutPlanes(area, 4, &raw);
  for (const auto& c : box) PutPlanes(c, 4, &raw);
  for (const auto& c : desc) PutPlanes(c, 4, &raw);
  int64_t previous = 0;
  for (const auto& [a, b] : t.adjacency) {
    PutVarint(Zigzag(static_cast<int64_t>(a) - previous), &raw);
    PutVarint(Zigzag(static_cast<int64_t>(b) - a), &raw);
    previous = a;
  }
  if (raw.size() > kMaxRawPayload)
    return absl::InvalidArgumentError(absl::StrCat("face table of ", n, " faces is too large"));
  bool compress = false;
  const std::string stored = PackPayload(raw, &compress);
  std::string out;
  PutU32(kFaceTableLayout, &out);
  PutU32(static_cast<uint32_t>(n), &out);
  PutU32(static_cast<uint32_t>(dims), &out);
  PutU32(static_cast<uint32_t>(t.adjacency.size()), &out);
  PutU32(static_cast<uint32_t>(raw.size()), &out);
  PutU32(static_cast<uint32_t>(stored.size()), &out);
  out.push_back(compress ? 1 : 0);
  out.append(7, '\0');
  le::PutU64(PayloadChecksum(out, stored), &out);
  out += stored;
  return out;
}

absl::StatusOr<FaceTable> DecodeFaceTable(std::string_view blob) {
  auto damaged = [](const std::string& why) {
    return absl::DataLossError(absl::StrCat("face table blob: ", why));
  };
  if (blob.size() < kFaceTableHeaderBytes)
    return damaged(absl::StrCat(blob.size(), " bytes, shorter than its header"));
  const char* h = blob.data();
  if (GetU32(h) != kFaceTableLayout) return damaged(absl::StrCat("unknown layout ", GetU32(h)));
  const uint64_t n = GetU32(h + 4), dims = GetU32(h + 8), pairs = GetU32(h + 12);
  const uint64_t raw_size = GetU32(h + 16), stored_size = GetU32(h + 20);
  const unsigned char compression = static_cast<unsigned char>(h[24]);
  for (int i = 25; i < 32; ++i)
    if (h[i] != 0) return damaged("reserved header bytes not 0");
  if (blob.size() != kFaceTableHeaderBytes + stored_size)
    return damaged(absl::StrCat(blob.size(), " bytes do not hold its ", stored_size,
                                " payload bytes"));
  // Each pair takes at least two bytes; the fixed columns their width.
  const uint64_t fixed = n * (kFaceFixedBytes + 4 * dims);
  if (dims > 4096 || fixed > raw_size || pairs > (raw_size - fixed) / 2 ||
      raw_size > kMaxRawPayload)
    return damaged(absl::StrCat(raw_size, " payload bytes cannot hold ", n, " faces of ", dims,
                                " dimensions and ", pairs, " adjacency pairs"));
  const std::string_view stored = blob.substr(kFaceTableHeaderBytes);
  if (PayloadChecksum(blob.substr(0, 32), stored) != le::GetU64(h + 32))
    return damaged("checksum mismatch");
  absl::StatusOr<std::string> unpacked =
      UnpackPayload(stored, compression, raw_size, "face table blob");
  if (!unpacked.ok()) return unpacked.status();
  const std::string& raw = *unpacked;
  const char* p = raw.data();
  const auto surface = GetPlanes<uint8_t>(p, n, 1);
  const auto flags = GetPlanes<uint8_t>(p += n, n, 1);
  const auto counts = GetPlanes<uint32_t>(p += n, n, 4);
  const auto area = GetPlanes<uint32_t>(p += 4 * n, n, 4);
  p += 4 * n;
  std::vector<std::vector<uint32_t>> box;
  for (int k = 0; k < 6; ++k, p += 4 * n) box.push_back(GetPlanes<uint32_t>(p, n, 4));
  FaceTable t;
  t.faces.resize(n);
  t.signature_counts.resize(n);
  for (uint64_t i = 0; i < n; ++i) {
    FaceInfo& f = t.faces[i];
    if (flags[i] > 1) return damaged(absl::StrCat("face ", i, " has unknown flags ", int{flags[i]}));
    f.index = static_cast<int32_t>(i);
    f.surface = static_cast<SurfaceType>(surface[i]);  // range-checked with the record
    f.reversed = flags[i] == 1;
    f.area = BitsFloat(area[i]);
    for (int k = 0; k < 3; ++k) {
      f.bbox.min[k] = BitsFloat(box[k][i]);
      f.bbox.max[k] = BitsFloat(box[k + 3][i]);
    }
    t.signature_counts[i] = counts[i];
  }
  if (dims > 0) {
    t.descriptors.assign(n, std::vector<float>(dims));
    for (uint64_t d = 0; d < dims; ++d, p += 4 * n) {
      const auto column = GetPlanes<uint32_t>(p, n, 4);
      for (uint64_t i = 0; i < n; ++i) t.descriptors[i][d] = BitsFloat(column[i]);
    }
  }
  std::string_view rest(p, raw.size() - static_cast<size_t>(p - raw.data()));
  t.adjacency.reserve(pairs);
  int64_t previous = 0;
  for (uint64_t i = 0; i < pairs; ++i) {
    uint64_t za = 0, zb = 0;
    if (!GetVarint(&rest, &za) || !GetVarint(&rest, &zb))
      return damaged(absl::StrCat("adjacency pair ", i, " damaged"));
    const int64_t a = previous + Unzigzag(za);
    const int64_t b = a + Unzigzag(zb);
    if (a < INT32_MIN || a > INT32_MAX || b < INT32_MIN || b > INT32_MAX)
      return damaged(absl::StrCat("adjacency pair ", i, " outside int32"));
    t.adjacency.emplace_back(static_cast<int32_t>(a), static_cast<int32_t>(b));
    previous = a;
  }
  if (!rest.empty()) return damaged(absl::StrCat(rest.size(), " trailing payload bytes"));
  return t;
}

void QuantiseFaceTable(PartRecord* r) {
  for (FaceInfo& f : r->model.faces) {
    float v = 0.0f;
    if (ToFloat(f.area, 0, &v)) f.area = v;
    for (int k = 0; k < 3; ++k) {
      if (ToFloat(f.bbox.min[k], -1, &v)) f.bbox.min[k] = v;
      if (ToFloat(f.bbox.max[k], 1, &v)) f.bbox.max[k] = v;
    }
  }
}

// --- Detection blob, layout 1 ---

namespace {

// The integers and reals of a detection in the order the blob keeps them;
// one visitor for writing, reading and quantising, so the three cannot
// disagree on that order. `Int` takes int32 fields (and enums through
// `Enum`), `Real` doubles, `List` face and member lists (count, then the
// differences from the previous entry).
template <typename V>
void VisitParams(V& v, IsometryParams& p) {
  v.Enum(p.cls);
  for (Vec3* x : {&p.axis_point, &p.axis_direction}) v.Vec(*x);
  v.Real(p.angle);
  for (Vec3* x : {&p.plane_point, &p.plane_normal, &p.translation}) v.Vec(*x);
}

template <typename V>
void VisitDetection(V& v, Detection& d) {
  for (ClassClusters& c : d.classes) {
    v.Enum(c.cls);
    v.Int(c.votes);
    v.Int(c.noise);
    v.Count(c.clusters);
    for (ClusterSummary& k : c.clusters) {
      VisitParams(v, k.representative);
      v.Int(k.size);
      v.Real(k.spread);
      v.Int(k.symmetry);
    }
  }
  for (Symmetry& y : d.symmetries) {
    v.Int(y.id);
    VisitParams(v, y.params);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) v.Real(y.transform.rotation(r, c));
    v.Vec(y.transform.translation);
    for (Patch* patch : {&y.patch_a, &y.patch_b}) {
      v.List(patch->faces);
      v.Real(patch->area);
      v.Int(patch->points);
    }
    v.Int(y.support);
    v.Real(y.rms_deviation);
    v.Real(y.coverage);
  }
  for (SymmetryGroup& g : d.groups) {
    v.Enum(g.type);
    v.Int(g.order);
    v.List(g.members);
    for (Vec3* x : {&g.axis_point, &g.axis_direction, &g.step}) v.Vec(*x);
    v.List(g.faces);
    v.Real(g.coverage);
  }
}

// Reals as floats; false from ok() when one lies beyond the float range.
struct Quantiser {
  bool in_range = true;
  void Real(double& x) {
    float f = 0.0f;
    if (ToFloat(x, 0, &f)) {
      x = f;
    } else {
      in_range = false;
    }
  }
  void Vec(Vec3& x) {
    for (int k = 0; k < 3; ++k) Real(x[k]);
  }
  template <typename E>
  void Enum(E&) {}
  void Int(int32_t&) {}
  template <typename T>
  void Count(std::vector<T>&) {}
  void List(std::vector<int32_t>&) {}
};

struct DetectionWriter {
  std::string ints;
  std::vector<uint32_t> reals;
  bool in_range = true;
  void Put(int64_t x) { PutVarint(Zigzag(x), &ints); }
  void Real(double& x) {
    float f = 0.0f;
    if (!ToFloat(x, 0, &f)) in_range = false;
    reals.push_back(FloatBits(f));
  }
  void Vec(Vec3& x) {
    for (int k = 0; k < 3; ++k) Real(x[k]);
  }
  template <typename E>
  void Enum(E& e) { Put(static_cast<int64_t>(e)); }
  void Int(int32_t& x) { Put(x); }
  template <typename T>
  void Count(std::vector<T>& items) { Put(static_cast<int64_t>(items.size())); }
  void List(std::vector<int32_t>& items) {
    Put(static_cast<int64_t>(items.size()));
    int64_t previous = 0;
    for (int32_t f : items) {
      Put(static_cast<int64_t>(f) - previous);
      previous = f;
    }
  }
};

// Reads what DetectionWriter wrote; the first problem stops it (later
// reads return 0) and is kept in `error`.
struct DetectionReader {
  std::string_view ints;
  std::vector<uint32_t> reals;
  size_t next_real = 0;
  std::string error;

  int64_t Get() {
    uint64_t z = 0;
    if (!error.empty()) return 0;
    if (!GetVarint(&ints, &z)) {
      error = "damaged integer";
      return 0;
    }
    return Unzigzag(z);
  }
  int32_t GetInt32() {
    const int64_t x = Get();
    if (x < INT32_MIN || x > INT32_MAX) {
      if (error.empty()) error = absl::StrCat("integer ", x, " outside int32");
      return 0;
    }
    return static_cast<int32_t>(x);
  }
  // A count of items of at least one integer byte each (lists) or of 17
  // reals each (clusters): bounded by what is left, so that no crafted
  // count allocates more than a small multiple of the payload.
  size_t GetCount(bool clusters = false) {
    const int64_t n = Get();
    const uint64_t left = clusters ? (reals.size() - next_real) / 17 : ints.size();
    if (n < 0 || static_cast<uint64_t>(n) > left) {
      if (error.empty()) error = absl::StrCat("count ", n, " exceeds the payload");
      return 0;
    }
    return static_cast<size_t>(n);
  }
  void Real(double& x) {
    if (next_real >= reals.size()) {
      if (error.empty()) error = "too few reals";
      x = 0.0;
      return;
    }
    x = BitsFloat(reals[next_real++]);
  }
  void Vec(Vec3& x) {
    for (int k = 0; k < 3; ++k) Real(x[k]);
  }
  template <typename E>
  void Enum(E& e) { e = static_cast<E>(GetInt32()); }  // range-checked with the record
  void Int(int32_t& x) { x = GetInt32(); }
  template <typename T>
  void Count(std::vector<T>& items) { items.resize(GetCount(/*clusters=*/true)); }
  void List(std::vector<int32_t>& items) {
    items.resize(GetCount());
    int64_t previous = 0;
    for (int32_t& f : items) {
      previous += Get();
      if (previous < INT32_MIN || previous > INT32_MAX) {
        if (error.empty()) error = "list entry outside int32";
        previous = 0;
      }
      f = static_cast<int32_t>(previous);
    }
  }
};

}  // namespace

absl::StatusOr<std::string> EncodeDetectionBlob(const Detection& detection) {
  Detection d = detection;  // the visitor takes mutable fields
  DetectionWriter w;
  VisitDetection(w, d);
  if (!w.in_range)
    return absl::InvalidArgumentError("detection: a real number beyond the float range");
  std::string raw = w.ints;
  std::vector<uint32_t> planes = w.reals;
  PutPlanes(planes, 4, &raw);
  if (raw.size() > kMaxRawPayload) return absl::InvalidArgumentError("detection is too large");
  bool compress = false;
  const std::string stored = PackPayload(raw, &compress);
  std::string out;
  PutU32(kDetectionBlobLayout, &out);
  PutU32(static_cast<uint32_t>(d.classes.size()), &out);
  PutU32(static_cast<uint32_t>(d.symmetries.size()), &out);
  PutU32(static_cast<uint32_t>(d.groups.size()), &out);
  PutU32(static_cast<uint32_t>(w.ints.size()), &out);
  PutU32(static_cast<uint32_t>(w.reals.size()), &out);
  PutU32(static_cast<uint32_t>(stored.size()), &out);
  out.push_back(compress ? 1 : 0);
  out.append(3, '\0');
  le::PutU64(PayloadChecksum(out, stored), &out);
  out += stored;
  return out;
}

absl::Status DecodeDetectionBlob(std::string_view blob, Detection* d) {
  auto damaged = [](const std::string& why) {
    return absl::DataLossError(absl::StrCat("detection blob: ", why));
  };
  if (blob.size() < kDetectionHeaderBytes)
    return damaged(absl::StrCat(blob.size(), " bytes, shorter than its header"));
  const char* h = blob.data();
  if (GetU32(h) != kDetectionBlobLayout)
    return damaged(absl::StrCat("unknown layout ", GetU32(h)));
  const uint64_t classes = GetU32(h + 4), symmetries = GetU32(h + 8), groups = GetU32(h + 12);
  const uint64_t int_bytes = GetU32(h + 16), reals = GetU32(h + 20), stored_size = GetU32(h + 24);
  const unsigned char compression = static_cast<unsigned char>(h[28]);
  if (h[29] != 0 || h[30] != 0 || h[31] != 0) return damaged("reserved header bytes not 0");
  if (blob.size() != kDetectionHeaderBytes + stored_size)
    return damaged(absl::StrCat(blob.size(), " bytes do not hold its ", stored_size,
                                " payload bytes"));
  const uint64_t raw_size = int_bytes + 4 * reals;
  // A class writes at least 4 integers, a symmetry 7 and 32 reals, a group
  // 4 and 10 reals: the objects are allocated in proportion to the payload.
  if (raw_size > kMaxRawPayload || 4 * classes + 7 * symmetries + 4 * groups > int_bytes ||
      32 * symmetries + 10 * groups > reals)
    return damaged(absl::StrCat(int_bytes, " integer bytes cannot hold ", classes, " classes, ",
                                symmetries, " symmetries and ", groups, " groups"));
  const std::string_view stored = blob.substr(kDetectionHeaderBytes);
  if (PayloadChecksum(blob.substr(0, 32), stored) != le::GetU64(h + 32))
    return damaged("checksum mismatch");
  absl::StatusOr<std::string> unpacked =
      UnpackPayload(stored, compression, raw_size, "detection blob");
  if (!unpacked.ok()) return unpacked.status();
  const std::string& raw = *unpacked;
  DetectionReader r;
  r.ints = std::string_view(raw.data(), int_bytes);
  r.reals = GetPlanes<uint32_t>(raw.data() + int_bytes, reals, 4);
  Detection out;
  out.classes.resize(classes);
  out.symmetries.resize(symmetries);
  out.groups.resize(groups);
  VisitDetection(r, out);
  if (!r.error.empty()) return damaged(r.error);
  if (!r.ints.empty() || r.next_real != r.reals.size())
    return damaged(absl::StrCat(r.ints.size(), " integer bytes and ", r.reals.size() - r.next_real,
                                " reals left over"));
  d->classes = std::move(out.classes);
  d->symmetries = std::move(out.symmetries);
  d->groups = std::move(out.groups);
  return absl::OkStatus();
}

void QuantiseDetection(Detection* d) {
  Quantiser q;
  VisitDetection(q, *d);
}

}  // namespace isodex

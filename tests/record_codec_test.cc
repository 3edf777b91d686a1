// Tests of the signature blob of layout 2 and the face table blob
// (storage/record_codec.h): the round trip within the stated quantisation
// errors, idempotence (what Get returns is stored again unchanged), and
// refusal of every truncation and every single-bit flip as DataLoss.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "storage/checksum.h"
#include "storage/record_codec.h"
#include "tests/util/storage_fixtures.h"

namespace isodex {
namespace {

// A part of `faces` faces (face 2 stored with an empty list, face 3 not at
// all) whose points span [-40, 60] x [0, 12] x [5, 5.5] mm, with curvatures
// from flat to a 1 um radius, of both signs.
std::vector<FaceSignatures> MakeSignatures(int32_t faces, int32_t per_face, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<FaceSignatures> out;
  const float curvatures[] = {0.0f, 1e-7f, 3e-3f, -0.2f, 1.0f, 47.5f, -1000.0f, 4000.0f};
  for (int32_t f = 0; f < faces; ++f) {
    if (f == 3) continue;
    FaceSignatures fs;
    fs.face = f;
    for (int32_t p = 0; f != 2 && p < per_face; ++p) {
      StoredSignature s;
      s.position = Eigen::Vector3f(static_cast<float>(-40 + 100 * u(rng)),
                                   static_cast<float>(12 * u(rng)),
                                   static_cast<float>(5 + 0.5 * u(rng)));
      Eigen::Vector3d n(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5);
      if (p == 0) n = Eigen::Vector3d(0, 0, -1);  // the octahedron's folded corner
      if (p == 1) n = Eigen::Vector3d(1, 0, 0);
      n.normalize();
      s.normal = n.cast<float>();
      const Eigen::Vector3d t = n.unitOrthogonal();
      const double a = 6.3 * u(rng);
      s.t1 = (std::cos(a) * t + std::sin(a) * n.cross(t)).cast<float>();
      const float k1 = curvatures[rng() % 8], k2 = curvatures[rng() % 8];
      s.k1 = std::max(k1, k2);
      s.k2 = std::min(k1, k2);
      s.umbilic = p % 7 == 0;
      s.oriented = p % 5 != 0;
      fs.points.push_back(s);
    }
    out.push_back(fs);
  }
  return out;
}

double Angle(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

TEST(PartSignatureBlobTest, RoundTripsWithinTheQuantisationErrors) {
  const std::vector<FaceSignatures> in = MakeSignatures(9, 400, 1);
  const std::string blob = EncodePartSignatures(in);
  absl::StatusOr<std::vector<FaceSignatures>> out = DecodePartSignatures(blob);
  ASSERT_TRUE(out.ok()) << out.status();
  ASSERT_EQ(out->size(), in.size());
  // Half a step of the points' extent per axis (and the f32 rounding).
  const Eigen::Vector3d half_step = Eigen::Vector3d(100, 12, 0.5) / 65535.0 / 2 * 1.01;
  for (size_t f = 0; f < in.size(); ++f) {
    EXPECT_EQ((*out)[f].face, in[f].face);
    ASSERT_EQ((*out)[f].points.size(), in[f].points.size());
    for (size_t p = 0; p < in[f].points.size(); ++p) {
      const StoredSignature &a = in[f].points[p], &b = (*out)[f].points[p];
      for (int k = 0; k < 3; ++k)
        EXPECT_LE(std::abs(a.position[k] - b.position[k]), half_step[k] + 4e-6) << f << " " << p;
      EXPECT_NEAR(b.normal.norm(), 1.0, 1e-6);
      EXPECT_LE(Angle(a.normal, b.normal), kSignatureAngleError);
      EXPECT_NEAR(b.normal.dot(b.t1), 0.0, 1e-6);
      EXPECT_NEAR(b.t1.norm(), 1.0, 1e-6);
      EXPECT_LE(Angle(a.t1, b.t1), kSignatureAngleError);
      for (auto [x, y] : {std::pair{a.k1, b.k1}, std::pair{a.k2, b.k2}})
        EXPECT_LE(std::abs(x - y), kSignatureCurvatureRelativeError * std::abs(x) +
                                       kSignatureCurvatureAbsoluteError)
            << x << " " << y;
      EXPECT_GE(b.k1, b.k2);
      EXPECT_EQ(a.umbilic, b.umbilic);
      EXPECT_EQ(a.oriented, b.oriented);
    }
  }
  int flat = 0;  // flat stays flat
  for (size_t f = 0; f < in.size(); ++f)
    for (size_t p = 0; p < in[f].points.size(); ++p)
      if (in[f].points[p].k2 == 0.0f) {
        EXPECT_EQ((*out)[f].points[p].k2, 0.0f);
        ++flat;
      }
  EXPECT_GT(flat, 0);
  // What was decoded encodes to the same blob: a record read from the
  // store and stored again does not drift.
  EXPECT_EQ(EncodePartSignatures(*out), blob);
  EXPECT_EQ(QuantisedSignatures(*out).size(), out->size());
  // 17 bytes a point before LZ4 (45 in layout 1).
  EXPECT_LT(blob.size(), kPartSignatureHeaderBytes + 9 * kPartSignatureFaceBytes +
                             8 * 400 * kPartSignaturePointBytes);
}

TEST(PartSignatureBlobTest, ClampsCurvaturesBeyondTheRange) {
  std::vector<FaceSignatures> in = MakeSignatures(1, 1, 2);
  in[0].points[0].k1 = 1e30f;
  in[0].points[0].k2 = -1e30f;
  const std::vector<FaceSignatures> out = QuantisedSignatures(in);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_NEAR(out[0].points[0].k1, kSignatureCurvatureMax, 50);
  EXPECT_NEAR(out[0].points[0].k2, -kSignatureCurvatureMax, 50);
}

TEST(PartSignatureBlobTest, EmptyAndCoincidentPointsRoundTrip) {
  absl::StatusOr<std::vector<FaceSignatures>> none = DecodePartSignatures(EncodePartSignatures({}));
  ASSERT_TRUE(none.ok()) << none.status();
  EXPECT_TRUE(none->empty());
  std::vector<FaceSignatures> same = MakeSignatures(2, 3, 3);
  for (FaceSignatures& f : same)
    for (StoredSignature& s : f.points) s.position = Eigen::Vector3f(1.5f, -2.0f, 1e6f);
  const std::vector<FaceSignatures> out = QuantisedSignatures(same);
  ASSERT_EQ(out.size(), 2u);
  for (const StoredSignature& s : out[1].points)
    EXPECT_EQ(s.position, Eigen::Vector3f(1.5f, -2.0f, 1e6f));
}

TEST(PartSignatureBlobTest, EveryTruncationAndBitFlipIsDataLoss) {
  for (const bool compressible : {true, false}) {
    SCOPED_TRACE(compressible);
    std::vector<FaceSignatures> in = MakeSignatures(4, compressible ? 30 : 2, 4);
    const std::string blob = EncodePartSignatures(in);
    ASSERT_TRUE(DecodePartSignatures(blob).ok());
    for (size_t n = 0; n < blob.size(); ++n)
      ASSERT_TRUE(absl::IsDataLoss(DecodePartSignatures(blob.substr(0, n)).status())) << n;
    EXPECT_TRUE(absl::IsDataLoss(DecodePartSignatures(blob + '\0').status()));
    for (size_t i = 0; i < blob.size(); ++i)
      for (int bit = 0; bit < 8; ++bit) {
        std::string bad = blob;
        bad[i] = static_cast<char>(bad[i] ^ (1 << bit));
        ASSERT_TRUE(absl::IsDataLoss(DecodePartSignatures(bad).status())) << i << " " << bit;
      }
  }
  // Layout 1 blobs are not layout 2, and the other way round.
  EXPECT_TRUE(absl::IsDataLoss(DecodePartSignatures(EncodeSignatures({StoredSignature{}})).status()));
  EXPECT_TRUE(absl::IsDataLoss(DecodeSignatures(EncodePartSignatures(MakeSignatures(2, 2, 5))).status()));
}

TEST(PatchFacesBlobTest, RoundTripsAndRefusesTruncationsAndTrailingBytes) {
  const std::vector<int32_t> a = {0, 1, 2, 3, 40, 41, 7, 2147483647, -2147483647 - 1, 5};
  const std::vector<int32_t> b = {};
  const std::string blob = EncodePatchFaces(a, b);
  std::vector<int32_t> ga, gb;
  ASSERT_TRUE(DecodePatchFaces(blob, &ga, &gb).ok());
  EXPECT_EQ(ga, a);
  EXPECT_EQ(gb, b);
  EXPECT_LT(EncodePatchFaces({0, 1, 2, 3, 4, 5, 6, 7, 8, 9}, {10, 11}).size(), 15u);
  for (size_t n = 0; n < blob.size(); ++n)
    EXPECT_TRUE(absl::IsDataLoss(DecodePatchFaces(blob.substr(0, n), &ga, &gb))) << n;
  EXPECT_TRUE(absl::IsDataLoss(DecodePatchFaces(blob + '\0', &ga, &gb)));
  // A difference past int32, and a varint of 11 bytes.
  EXPECT_TRUE(absl::IsDataLoss(DecodePatchFaces(std::string("\x02\x00\xfe\xff\xff\xff\x0f\x02", 8), &ga, &gb)));
  EXPECT_TRUE(absl::IsDataLoss(DecodePatchFaces(std::string(11, '\x80') + '\x01', &ga, &gb)));
  // A 0 written in two bytes: each value has one encoding (the fuzzer's
  // round trip).
  EXPECT_TRUE(absl::IsDataLoss(DecodePatchFaces(std::string("\x01\x00\x80\x00", 4), &ga, &gb)));
}

// --- Face table ---

// `n` faces as a real part has them: one-hot surface types, areas from
// 1e-4 to 1e4 mm^2, boxes, counts with zeros and one above 2^16, 22-float
// descriptors, a chain of adjacent faces and a few far pairs.
FaceTable MakeFaceTable(int32_t n, bool descriptors, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  FaceTable t;
  for (int32_t i = 0; i < n; ++i) {
    FaceInfo f;
    f.index = i;
    f.surface = static_cast<SurfaceType>(rng() % kSurfaceTypeCount);
    f.reversed = rng() % 3 == 0;
    f.area = std::pow(10.0, -4 + 8 * u(rng));
    for (int k = 0; k < 3; ++k) {
      f.bbox.min[k] = -50 + 100 * u(rng);
      f.bbox.max[k] = f.bbox.min[k] + 10 * u(rng);
    }
    t.faces.push_back(f);
    t.signature_counts.push_back(i == 1 ? 70000 : static_cast<int64_t>(rng() % 40) * (i % 2));
    if (descriptors) {
      std::vector<float> d(22, 0.0f);
      d[static_cast<int>(f.surface)] = 0.5f;
      d[11] = static_cast<float>(0.5 * std::log(f.area));
      for (int k = 12; k < 22; ++k) d[k] = static_cast<float>(u(rng) - 0.3);
      t.descriptors.push_back(d);
    }
    if (i > 0) t.adjacency.emplace_back(i - 1, i);
    if (i > 5 && i % 7 == 0) t.adjacency.emplace_back(i, i / 7);
  }
  return t;
}

TEST(FaceTableBlobTest, RoundTripsAreasAndBoxesAsFloatsAndDescriptorsExactly) {
  for (const bool descriptors : {true, false}) {
    SCOPED_TRACE(descriptors);
    FaceTable in = MakeFaceTable(300, descriptors, 1);
    in.faces[4].bbox = Box3();  // empty: infinities
    const std::string blob = EncodeFaceTable(in).value();
    const FaceTable out = DecodeFaceTable(blob).value();
    ASSERT_EQ(out.faces.size(), in.faces.size());
    EXPECT_EQ(out.signature_counts, in.signature_counts);
    EXPECT_EQ(out.adjacency, in.adjacency);
    ASSERT_EQ(out.descriptors.size(), in.descriptors.size());
    for (size_t i = 0; i < in.faces.size(); ++i) {
      SCOPED_TRACE(i);
      const FaceInfo &a = in.faces[i], &b = out.faces[i];
      EXPECT_EQ(b.index, a.index);
      EXPECT_EQ(b.surface, a.surface);
      EXPECT_EQ(b.reversed, a.reversed);
      EXPECT_EQ(b.area, static_cast<double>(static_cast<float>(a.area)));
      if (i == 4) {
        EXPECT_TRUE(b.bbox.IsEmpty());
        continue;
      }
      for (int k = 0; k < 3; ++k) {  // the stored box holds the face, within a float step
        EXPECT_LE(b.bbox.min[k], a.bbox.min[k]);
        EXPECT_GE(b.bbox.max[k], a.bbox.max[k]);
        EXPECT_LT(a.bbox.min[k] - b.bbox.min[k], 1e-5);
        EXPECT_LT(b.bbox.max[k] - a.bbox.max[k], 1e-5);
      }
      if (descriptors) EXPECT_EQ(out.descriptors[i], in.descriptors[i]);
    }
    // What Get returns is stored again unchanged.
    EXPECT_EQ(EncodeFaceTable(out).value(), blob);
  }
}

TEST(FaceTableBlobTest, TakesUnderEightyBytesAFaceOfRandomFaces) {
  // 322 faces: the mean of the vault benchmark's parts (docs/performance.md),
  // with random boxes and descriptor terms (real parts compress further:
  // 24 bytes a face, docs/schema.md). The face rows of schema version 3
  // took 191 bytes a face with their key.
  const FaceTable t = MakeFaceTable(322, true, 2);
  const size_t bytes = EncodeFaceTable(t).value().size();
  EXPECT_LT(bytes, 322u * 80u) << bytes;
}

TEST(FaceTableBlobTest, EveryTruncationAndBitFlipIsDataLoss) {
  for (const int32_t n : {1, 40}) {
    SCOPED_TRACE(n);
    const std::string blob = EncodeFaceTable(MakeFaceTable(n, true, 3)).value();
    ASSERT_TRUE(DecodeFaceTable(blob).ok());
    for (size_t k = 0; k < blob.size(); ++k)
      ASSERT_TRUE(absl::IsDataLoss(DecodeFaceTable(blob.substr(0, k)).status())) << k;
    EXPECT_TRUE(absl::IsDataLoss(DecodeFaceTable(blob + '\0').status()));
    for (size_t i = 0; i < blob.size(); ++i)
      for (int bit = 0; bit < 8; ++bit) {
        std::string bad = blob;
        bad[i] = static_cast<char>(bad[i] ^ (1 << bit));
        ASSERT_TRUE(absl::IsDataLoss(DecodeFaceTable(bad).status())) << i << " " << bit;
      }
  }
  EXPECT_TRUE(absl::IsDataLoss(DecodeFaceTable(EncodePartSignatures(MakeSignatures(2, 2, 5))).status()));
}

TEST(FaceTableBlobTest, RefusesWhatItCannotStore) {
  FaceTable t = MakeFaceTable(5, true, 4);
  t.faces[2].index = 7;
  EXPECT_TRUE(absl::IsInvalidArgument(EncodeFaceTable(t).status()));
  t = MakeFaceTable(5, true, 4);
  t.faces[1].area = 1e39;
  EXPECT_TRUE(absl::IsInvalidArgument(EncodeFaceTable(t).status()));
  t = MakeFaceTable(5, true, 4);
  t.faces[3].bbox.max[1] = -1e300;
  EXPECT_TRUE(absl::IsInvalidArgument(EncodeFaceTable(t).status()));
  t = MakeFaceTable(5, true, 4);
  t.descriptors[4].pop_back();
  EXPECT_TRUE(absl::IsInvalidArgument(EncodeFaceTable(t).status()));
  t = MakeFaceTable(5, true, 4);
  t.signature_counts.pop_back();
  EXPECT_TRUE(absl::IsInvalidArgument(EncodeFaceTable(t).status()));
  t = MakeFaceTable(5, true, 4);
  t.signature_counts[0] = int64_t{1} << 32;
  EXPECT_TRUE(absl::IsInvalidArgument(EncodeFaceTable(t).status()));
}

// --- Detection blob ---

// A detection of `symmetries` symmetries whose reals are not floats.
Detection MakeDetection(int32_t symmetries, uint64_t seed) {
  Detection d = testing::MakeRecord("p", seed, testing::Shape(40, 2, symmetries)).detection;
  for (Symmetry& y : d.symmetries) {
    y.transform.translation += Vec3(1e-9, -2e-10, 3e-11);
    y.rms_deviation = std::numeric_limits<double>::quiet_NaN();
    y.patch_b.faces = {39, 2, -7, 2147483647};  // unsorted, negative, large: kept as given
  }
  d.groups[0].members.push_back(-2147483647 - 1);
  return d;
}

TEST(DetectionBlobTest, RoundTripsEveryFieldWithRealsAsFloats) {
  const Detection in = MakeDetection(30, 1);
  const std::string blob = EncodeDetectionBlob(in).value();
  Detection out;
  out.net_points = 17;  // not the blob's: left alone
  ASSERT_TRUE(DecodeDetectionBlob(blob, &out).ok());
  EXPECT_EQ(out.net_points, 17);
  Detection expected = in;
  QuantiseDetection(&expected);
  ASSERT_EQ(out.classes.size(), expected.classes.size());
  for (size_t c = 0; c < out.classes.size(); ++c) {
    EXPECT_EQ(out.classes[c].cls, expected.classes[c].cls);
    EXPECT_EQ(out.classes[c].votes, expected.classes[c].votes);
    EXPECT_EQ(out.classes[c].noise, expected.classes[c].noise);
    ASSERT_EQ(out.classes[c].clusters.size(), expected.classes[c].clusters.size());
    for (size_t k = 0; k < out.classes[c].clusters.size(); ++k) {
      const ClusterSummary &a = out.classes[c].clusters[k], &b = expected.classes[c].clusters[k];
      EXPECT_EQ(a.representative.axis_point, b.representative.axis_point);
      EXPECT_EQ(a.representative.translation, b.representative.translation);
      EXPECT_EQ(a.representative.angle, b.representative.angle);
      EXPECT_EQ(a.size, b.size);
      EXPECT_EQ(a.spread, b.spread);
      EXPECT_EQ(a.symmetry, b.symmetry);
    }
  }
  ASSERT_EQ(out.symmetries.size(), 30u);
  for (size_t i = 0; i < out.symmetries.size(); ++i) {
    SCOPED_TRACE(i);
    const Symmetry &a = out.symmetries[i], &b = expected.symmetries[i], &orig = in.symmetries[i];
    EXPECT_EQ(a.id, b.id);
    EXPECT_EQ(a.params.cls, b.params.cls);
    EXPECT_EQ(a.params.plane_normal, b.params.plane_normal);
    EXPECT_EQ(a.transform.rotation, b.transform.rotation);
    EXPECT_EQ(a.transform.translation, b.transform.translation);
    EXPECT_NE(a.transform.translation, orig.transform.translation);  // it was not a float
    EXPECT_LT((a.transform.translation - orig.transform.translation).norm(), 1e-5);
    EXPECT_LT((a.transform.rotation - orig.transform.rotation).cwiseAbs().maxCoeff(), 1e-7);
    EXPECT_EQ(a.patch_a.faces, b.patch_a.faces);
    EXPECT_EQ(a.patch_b.faces, orig.patch_b.faces);
    EXPECT_EQ(a.patch_a.area, b.patch_a.area);
    EXPECT_EQ(a.patch_b.points, b.patch_b.points);
    EXPECT_EQ(a.support, b.support);
    EXPECT_TRUE(std::isnan(a.rms_deviation));
    EXPECT_EQ(a.coverage, b.coverage);
  }
  ASSERT_EQ(out.groups.size(), expected.groups.size());
  for (size_t g = 0; g < out.groups.size(); ++g) {
    EXPECT_EQ(out.groups[g].type, expected.groups[g].type);
    EXPECT_EQ(out.groups[g].order, expected.groups[g].order);
    EXPECT_EQ(out.groups[g].members, expected.groups[g].members);
    EXPECT_EQ(out.groups[g].axis_direction, expected.groups[g].axis_direction);
    EXPECT_EQ(out.groups[g].step, expected.groups[g].step);
    EXPECT_EQ(out.groups[g].faces, expected.groups[g].faces);
    EXPECT_EQ(out.groups[g].coverage, expected.groups[g].coverage);
  }
  // What Get returns is stored again unchanged.
  EXPECT_EQ(EncodeDetectionBlob(out).value(), blob);
  // An empty detection (a failed part) is a header and no payload.
  const std::string empty = EncodeDetectionBlob(Detection()).value();
  EXPECT_EQ(empty.size(), kDetectionHeaderBytes);
  Detection none = in;
  ASSERT_TRUE(DecodeDetectionBlob(empty, &none).ok());
  EXPECT_TRUE(none.symmetries.empty() && none.classes.empty() && none.groups.empty());
}

TEST(DetectionBlobTest, EveryTruncationAndBitFlipIsDataLoss) {
  for (const int32_t n : {0, 3}) {
    SCOPED_TRACE(n);
    const std::string blob = EncodeDetectionBlob(MakeDetection(n, 2)).value();
    Detection d;
    ASSERT_TRUE(DecodeDetectionBlob(blob, &d).ok());
    for (size_t k = 0; k < blob.size(); ++k)
      ASSERT_TRUE(absl::IsDataLoss(DecodeDetectionBlob(blob.substr(0, k), &d))) << k;
    EXPECT_TRUE(absl::IsDataLoss(DecodeDetectionBlob(blob + '\0', &d)));
    for (size_t i = 0; i < blob.size(); ++i)
      for (int bit = 0; bit < 8; ++bit) {
        std::string bad = blob;
        bad[i] = static_cast<char>(bad[i] ^ (1 << bit));
        ASSERT_TRUE(absl::IsDataLoss(DecodeDetectionBlob(bad, &d))) << i << " " << bit;
      }
  }
  Detection d;
  EXPECT_TRUE(absl::IsDataLoss(DecodeDetectionBlob(
      EncodeFaceTable(MakeFaceTable(3, true, 1)).value(), &d)));
}

// Counts the payload cannot hold are refused before anything is sized by
// them: a header claiming 2^32 - 1 symmetries over a few bytes.
TEST(DetectionBlobTest, CountsBeyondThePayloadAreDataLoss) {
  std::string blob = EncodeDetectionBlob(MakeDetection(1, 3)).value();
  for (int field : {4, 8, 12})
    for (uint32_t claim : {0u, 1u, 1000u, 0xFFFFFFFFu}) {
      std::string bad = blob;
      const uint32_t real = static_cast<uint32_t>(static_cast<unsigned char>(blob[field]));
      if (claim == 0) claim = real + 1;  // one object more than is there
      if (claim == 1) claim = real - 1;  // one fewer: the rest is left over
      for (int i = 0; i < 4; ++i) bad[field + i] = static_cast<char>(claim >> (8 * i));
      // The checksum made right again, so that only the counts are wrong.
      Fnv1a64 h;
      h.Update(std::string_view(bad).substr(0, 32));
      h.Update(std::string_view(bad).substr(kDetectionHeaderBytes));
      for (int i = 0; i < 8; ++i) bad[32 + i] = static_cast<char>(h.value() >> (8 * i));
      Detection d;
      const absl::Status s = DecodeDetectionBlob(bad, &d);
      EXPECT_TRUE(absl::IsDataLoss(s)) << field << " " << claim << ": " << s;
    }
}

TEST(DetectionBlobTest, RefusesRealsBeyondTheFloatRange) {
  Detection d = MakeDetection(2, 4);
  d.symmetries[1].params.angle = 1e300;
  EXPECT_TRUE(absl::IsInvalidArgument(EncodeDetectionBlob(d).status()));
  d = MakeDetection(2, 4);
  d.groups[0].step.y() = -1e39;
  EXPECT_TRUE(absl::IsInvalidArgument(EncodeDetectionBlob(d).status()));
}

}  // namespace
}  // namespace isodex

// Tests of the signature blob of layout 2 (storage/record_codec.h): the
// round trip within the stated quantisation errors, idempotence (what Get
// returns is stored again unchanged), and refusal of every truncation and
// every single-bit flip as DataLoss.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "storage/record_codec.h"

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

}  // namespace
}  // namespace isodex

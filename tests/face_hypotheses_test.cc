// Whole-part hypotheses from face signatures (OUR extension: method.md
// "Whole-part hypotheses"), validated by region growing, on generated
// mechanical parts with known point groups (core/occt/mechanical_parts).
#include "core/face_hypotheses.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "core/detect.h"
#include "core/occt/brep_model.h"
#include "eval/models/mechanical_parts.h"
#include "core/occt/sampler.h"
#include "core/validation.h"
#include "tests/util/sampled_shape.h"
#include "tests/util/status_matchers.h"

namespace isodex {
namespace {

using testing::SampledShape;
using testing::SampleShape;
using testing::WithTargetPoints;

const std::vector<MechanicalPart>& Parts() {
  static const std::vector<MechanicalPart> parts = MakeMechanicalParts({});
  return parts;
}

const MechanicalPart& Part(const std::string& name) {
  for (const MechanicalPart& p : Parts())
    if (p.name == name) return p;
  ADD_FAILURE() << "no generated part " << name;
  static const MechanicalPart none;
  return none;
}

struct Result {
  std::vector<FaceHypothesis> hypotheses;
  ValidationResult validated;
  ModelInfo info;
};

// Samples the part (8,000 points), builds the hypotheses and validates them
// alone (no clustered votes).
Result ValidateHypotheses(const MechanicalPart& part) {
  Result r;
  absl::StatusOr<SampledShape> s = SampleShape(part.shape, WithTargetPoints(8000), part.name);
  EXPECT_TRUE(s.ok()) << s.status();
  if (!s.ok()) return r;
  r.info = s->model.info();
  r.hypotheses = FaceHypotheses(s->net, r.info);
  std::vector<Vote> votes;
  std::vector<ClusterCandidate> candidates;
  AppendFaceHypotheses(s->net, r.info, {}, &votes, &candidates);
  EXPECT_EQ(candidates.size(), r.hypotheses.size());
  r.validated = ValidateClustersWithin(s->net, votes, candidates, r.info.centroid, r.info.bbox);
  return r;
}

// Validated whole-part symmetries (coverage >= 0.9) that the truth does not
// contain.
int FalseWholePart(const MechanicalPart& part, const Result& r) {
  int wrong = 0;
  for (const Symmetry& s : r.validated.symmetries)
    if (s.coverage >= 0.9 && !InTrueGroup(part.truth, s.transform, part.center, part.diagonal))
      ++wrong;
  return wrong;
}

class FlangeTest : public ::testing::TestWithParam<int> {};

TEST_P(FlangeTest, RotationsOfTheBoltPatternValidate) {
  const int n = GetParam();
  const MechanicalPart& part = Part("flange-n" + std::to_string(n));
  ASSERT_FALSE(part.truth.axes.empty());
  const Result r = ValidateHypotheses(part);
  EXPECT_EQ(FalseWholePart(part, r), 0);
  // The rotation by 360/n about the true axis (either sense), whole-part.
  const Vec3 axis = part.truth.axes.front().direction.normalized();
  bool found = false;
  int mirrors = 0;
  for (const Symmetry& s : r.validated.symmetries) {
    if (s.coverage < 0.9) continue;
    if (s.params.cls == IsometryClass::kReflection) ++mirrors;
    if (s.params.cls != IsometryClass::kRotation) continue;
    if (std::abs(std::abs(s.params.axis_direction.dot(axis)) - 1.0) > 1e-3) continue;
    if (std::abs(s.params.angle - 2 * M_PI / n) < 0.01) found = true;
  }
  EXPECT_TRUE(found) << "no validated rotation by 360/" << n << " among "
                     << r.validated.symmetries.size() << " symmetries from "
                     << r.hypotheses.size() << " hypotheses";
  // D_nh: n mirrors containing the axis and the mid-plane.
  EXPECT_GE(mirrors, n + 1);
}

INSTANTIATE_TEST_SUITE_P(BoltHoles, FlangeTest, ::testing::Values(4, 5, 6));

TEST(FaceHypothesesTest, HexNutMirrorsValidate) {
  const MechanicalPart& part = Part("hexnut-plain");
  const Result r = ValidateHypotheses(part);
  EXPECT_EQ(FalseWholePart(part, r), 0);
  int mirrors = 0;
  for (const Symmetry& s : r.validated.symmetries)
    mirrors += s.coverage >= 0.9 && s.params.cls == IsometryClass::kReflection;
  EXPECT_EQ(mirrors, 7);  // D_6h: 6 vertical mirrors and the mid-plane
}

TEST(FaceHypothesesTest, PlanarBracketMirrorValidates) {
  // L-bracket with equal legs (planes only): C_2v, two mirrors.
  const MechanicalPart& part = Part("bracket-equal");
  const Result r = ValidateHypotheses(part);
  EXPECT_EQ(FalseWholePart(part, r), 0);
  int mirrors = 0;
  for (const Symmetry& s : r.validated.symmetries)
    mirrors += s.coverage >= 0.9 && s.params.cls == IsometryClass::kReflection;
  EXPECT_EQ(mirrors, static_cast<int>(part.truth.mirrors.size()));
}

TEST(FaceHypothesesTest, NoWholePartSymmetryOnAsymmetricParts) {
  int tested = 0;
  for (const MechanicalPart& part : Parts()) {
    if (part.family != "negative" && part.truth.schoenflies != "C_1") continue;
    SCOPED_TRACE(part.name);
    ++tested;
    const Result r = ValidateHypotheses(part);
    EXPECT_EQ(FalseWholePart(part, r), 0);
    for (const Symmetry& s : r.validated.symmetries) EXPECT_LT(s.coverage, 0.9);
  }
  EXPECT_GE(tested, 3);
}

// Large partial symmetries found by the boundary votes (a box's mirrors on
// a box with one filleted edge or off-centre holes: coverage over 0.9) fail
// the face-permutation test; the true whole-part symmetries pass it.
TEST(FaceHypothesesTest, FacePermutationTestSeparatesNearGlobalPartialSymmetries) {
  int near_global = 0, true_whole = 0;
  for (const std::string name : {"box-fillet-one", "negative-box-holes", "flange-n6"}) {
    SCOPED_TRACE(name);
    const MechanicalPart& part = Part(name);
    ASSERT_OK_AND_ASSIGN(const SampledShape sampled,
                         SampleShape(part.shape, WithTargetPoints(8000), part.name));
    absl::StatusOr<Detection> d =
        DetectSymmetries(sampled.net, sampled.model.info(), DetectOptions{});
    ASSERT_TRUE(d.ok()) << d.status();
    for (const Symmetry& s : d->symmetries) {
      if (s.coverage < 0.9) continue;
      const double fraction = FaceMappedFraction(sampled.net, sampled.model.info(), s.transform);
      if (InTrueGroup(part.truth, s.transform, part.center, part.diagonal)) {
        ++true_whole;
        EXPECT_GE(fraction, 0.99) << IsometryClassName(s.params.cls);
      } else {
        ++near_global;
        EXPECT_LT(fraction, 0.99) << IsometryClassName(s.params.cls) << " coverage " << s.coverage;
      }
    }
  }
  EXPECT_GT(true_whole, 10);
  EXPECT_GT(near_global, 0);  // the boundary votes do find them
}

}  // namespace
}  // namespace isodex

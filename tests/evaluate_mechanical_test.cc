// The mechanical scorer's counting (eval/mechanical_score.h) against
// hand-made detections on generated parts: independent of how good
// detection is.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "core/occt/brep_model.h"
#include "tests/util/files.h"
#include "tests/util/surface_probe.h"

#include "eval/models/mechanical_parts.h"
#include "eval/commands.h"
#include "tools/commands.h"
#include "eval/mechanical_score.h"

namespace isodex::cli {
namespace {

const MechanicalPart& Part(const std::string& name) {
  static const std::vector<MechanicalPart> parts = MakeMechanicalParts({});
  for (const MechanicalPart& p : parts)
    if (p.name == name) return p;
  ADD_FAILURE() << "no part " << name;
  return parts.front();
}

Symmetry Sym(const MechanicalPart& p, const RigidTransform& t, double coverage) {
  Symmetry s;
  s.transform = t;
  s.params = ClassifyIsometry(t, p.center, p.diagonal);
  s.coverage = coverage;
  return s;
}

double Radians(double degrees) { return degrees * M_PI / 180; }

// The mirror in a true mirror plane.
RigidTransform MirrorIn(const TrueMirror& m) { return RigidTransform::Mirror(m.normal, m.point); }

void Renumber(Detection& d) {
  for (size_t i = 0; i < d.symmetries.size(); ++i) d.symmetries[i].id = static_cast<int32_t>(i);
}

// The counting at a whole-part coverage of 0.9 (the hand-made detections
// below sit around it; the default is 0.985).
PartScore Score(const MechanicalPart& p, Detection d) {
  Renumber(d);
  MechanicalScoreOptions o;
  o.min_coverage = 0.9;
  return ScoreMechanical(p.name, p.family, p.truth, d, p.center, p.diagonal, o);
}

// The principal (highest-order) axis and a mirror containing it / the one
// perpendicular to it.
const TrueAxis& Principal(const MechanicalTruth& t) {
  const TrueAxis* best = &t.axes[0];
  for (const TrueAxis& a : t.axes)
    if (a.order > best->order) best = &a;
  return *best;
}
const TrueMirror& MirrorWith(const MechanicalTruth& t, const Vec3& dir, bool containing) {
  for (const TrueMirror& m : t.mirrors)
    if ((std::abs(m.normal.dot(dir)) < 1e-6) == containing) return m;
  ADD_FAILURE() << "no such mirror";
  return t.mirrors[0];
}

TEST(EvaluateMechanicalTest, CountsFoundMissedAndFalseOnAFlange) {
  const MechanicalPart& p = Part("flange-n6");
  ASSERT_EQ(p.truth.schoenflies, "D_6h");
  ASSERT_EQ(p.truth.mirrors.size(), 7u);
  ASSERT_EQ(p.truth.axes.size(), 7u);
  const TrueAxis& z = Principal(p.truth);
  ASSERT_EQ(z.order, 6);
  Detection d;
  d.symmetries.push_back(
      Sym(p, RigidTransform::Rotation(z.direction, Radians(60), z.point), 1.0));  // axis z, order 6
  d.symmetries.push_back(Sym(p, MirrorIn(MirrorWith(p.truth, z.direction, true)), 0.98));
  d.symmetries.push_back(Sym(p, MirrorIn(MirrorWith(p.truth, z.direction, false)), 0.95));
  // A false whole-part mirror (tilted 20 degrees), and a false partial one
  // (ignored: coverage below 0.9).
  const Vec3 tilted = RigidTransform::Rotation(z.direction.unitOrthogonal(), Radians(20))
                          .ApplyLinear(MirrorWith(p.truth, z.direction, false).normal);
  d.symmetries.push_back(Sym(p, RigidTransform::Mirror(tilted, p.center), 0.93));
  d.symmetries.push_back(Sym(p, RigidTransform::Mirror(tilted, p.center + 5 * tilted), 0.5));
  const PartScore s = Score(p, d);
  EXPECT_EQ(s.true_mirrors, 7);
  EXPECT_EQ(s.found_mirrors, 2);
  EXPECT_EQ(s.true_axes, 7);
  // z (the 60 degree rotation) and the half-turn where the two found
  // mirrors meet.
  EXPECT_EQ(s.found_axes, 2);
  EXPECT_EQ(s.whole_part, 4);
  EXPECT_EQ(s.false_symmetries, 1);
  EXPECT_FALSE(s.schoenflies_match);
}

TEST(EvaluateMechanicalTest, AnAxisNeedsARotationOfItsOrder) {
  const MechanicalPart& p = Part("flange-n6");
  const TrueAxis& z = Principal(p.truth);
  Detection d;
  // 120 degrees: in the group (no false symmetry) but only order 3.
  d.symmetries.push_back(Sym(p, RigidTransform::Rotation(z.direction, Radians(120), z.point), 1.0));
  PartScore s = Score(p, d);
  EXPECT_EQ(s.found_axes, 0);
  EXPECT_EQ(s.false_symmetries, 0);
  // 300 degrees (= -60) generates C_6.
  d.symmetries[0] = Sym(p, RigidTransform::Rotation(z.direction, Radians(300), z.point), 1.0);
  s = Score(p, d);
  EXPECT_EQ(s.found_axes, 1);
  // A 60 degree rotation about a parallel axis 5 % of the diagonal away:
  // false and not found.
  d.symmetries[0] =
      Sym(p,
          RigidTransform::Rotation(z.direction, Radians(60),
                                   z.point + 0.05 * p.diagonal * z.direction.unitOrthogonal()),
          1.0);
  s = Score(p, d);
  EXPECT_EQ(s.found_axes, 0);
  EXPECT_EQ(s.false_symmetries, 1);
  // A cyclic group of order 6 on the axis whose member covers the part.
  d.symmetries[0] = Sym(p, RigidTransform::Rotation(z.direction, Radians(120), z.point), 1.0);
  SymmetryGroup g;
  g.type = GroupType::kCyclic;
  g.order = 6;
  g.members = {0};
  g.axis_point = z.point + 3.0 * z.direction;  // another point of the same line
  g.axis_direction = -z.direction;
  d.groups.push_back(g);
  s = Score(p, d);
  EXPECT_EQ(s.found_axes, 1);
}

TEST(EvaluateMechanicalTest, ContinuousAxisAndExtrusionGroups) {
  const MechanicalPart& p = Part("washer");
  ASSERT_TRUE(p.truth.continuous_axis);
  ASSERT_EQ(p.truth.mirrors.size(), 1u);  // the mid-plane
  const TrueAxis& a = p.truth.axes[0];
  Detection d;
  SymmetryGroup rev;
  rev.type = GroupType::kRevolution;
  rev.order = 0;
  rev.axis_point = a.point;
  rev.axis_direction = a.direction;
  rev.faces = {0, 1, 2};
  rev.coverage = 1.0;
  d.groups.push_back(rev);
  SymmetryGroup ext;
  ext.type = GroupType::kExtrusion;
  ext.axis_direction = a.direction;
  ext.faces = {1};
  ext.coverage = 0.95;
  d.groups.push_back(ext);
  // A rotation by 37 degrees about the axis and a mirror containing it are
  // in the group.
  d.symmetries.push_back(Sym(p, RigidTransform::Rotation(a.direction, Radians(37), a.point), 1.0));
  d.symmetries.push_back(
      Sym(p, RigidTransform::Mirror(a.direction.unitOrthogonal(), a.point), 1.0));
  const PartScore s = Score(p, d);
  EXPECT_EQ(s.found_axes, 1);
  EXPECT_EQ(s.found_mirrors, 0);
  EXPECT_EQ(s.whole_part, 4);
  EXPECT_EQ(s.false_symmetries, 1);  // the extrusion
}

// The 90-degree turn of an equal-leg L-bracket maps one leg onto the
// other: its patches' union is the whole part (coverage 1) but they lie on
// different faces, so it is not a whole-part symmetry and not counted as a
// false one; with both patches on the same faces it would be.
TEST(EvaluateMechanicalTest, AHalfMappedOntoTheOtherIsNoWholePartSymmetry) {
  const MechanicalPart& p = Part("bracket-equal");
  ASSERT_EQ(p.truth.schoenflies, "C_2v");
  const Vec3 axis = p.truth.axes.at(0).direction.unitOrthogonal();
  Detection d;
  d.symmetries.push_back(Sym(p, RigidTransform::Rotation(axis, Radians(90), p.center), 1.0));
  d.symmetries[0].patch_a.faces = {0, 1, 2, 3};
  d.symmetries[0].patch_b.faces = {4, 5, 6, 7};
  PartScore s = Score(p, d);
  EXPECT_EQ(s.whole_part, 0);
  EXPECT_EQ(s.false_symmetries, 0);
  d.symmetries[0].patch_b.faces = d.symmetries[0].patch_a.faces;
  s = Score(p, d);
  EXPECT_EQ(s.whole_part, 1);
  EXPECT_EQ(s.false_symmetries, 1);
}

TEST(EvaluateMechanicalTest, NegativeAndSchoenfliesMatch) {
  const MechanicalPart& neg = Part("negative-box-holes");
  Detection empty;
  PartScore s = Score(neg, empty);
  EXPECT_TRUE(s.schoenflies_match);  // C_1 == C_1
  EXPECT_EQ(s.false_symmetries, 0);
  Detection one;
  one.symmetries.push_back(
      Sym(neg, RigidTransform::Mirror(neg.pose.ApplyLinear(Vec3::UnitZ()), neg.center), 0.97));
  s = Score(neg, one);
  EXPECT_EQ(s.false_symmetries, 1);
  EXPECT_EQ(s.found_schoenflies, "C_s");

  const MechanicalPart& box = Part("box-fillet-all");
  ASSERT_EQ(box.truth.schoenflies, "D_2h");
  Detection d;
  for (const TrueMirror& m : box.truth.mirrors) d.symmetries.push_back(Sym(box, MirrorIn(m), 0.99));
  s = Score(box, d);
  EXPECT_EQ(s.found_mirrors, 3);
  EXPECT_EQ(s.found_axes, 3);  // the three half-turns, each from two mirrors
  EXPECT_EQ(s.found_schoenflies, "D_2h");
  EXPECT_TRUE(s.schoenflies_match);
  EXPECT_EQ(s.false_symmetries, 0);
}

TEST(EvaluateMechanicalTest, TotalsPerFamily) {
  std::vector<PartScore> scores(3);
  scores[0].family = "a";
  scores[0].true_mirrors = 2;
  scores[0].found_mirrors = 1;
  scores[0].true_axes = 2;
  scores[0].found_axes = 2;
  scores[0].detect_ms = 100;
  scores[0].schoenflies_match = true;
  scores[1].family = "a";
  scores[1].true_mirrors = 1;
  scores[1].found_mirrors = 1;
  scores[1].false_symmetries = 2;
  scores[1].detect_ms = 300;
  scores[2].family = "b";
  scores[2].detect_ms = 200;
  const std::map<std::string, FamilyTotals> t = Totals(scores);
  ASSERT_EQ(t.size(), 3u);
  EXPECT_EQ(t.at("a").parts, 2);
  EXPECT_DOUBLE_EQ(t.at("a").MirrorRecall(), 2.0 / 3);
  EXPECT_DOUBLE_EQ(t.at("a").Recall(), 4.0 / 5);
  EXPECT_EQ(t.at("a").false_symmetries, 2);
  EXPECT_EQ(t.at("a").parts_with_false, 1);
  EXPECT_EQ(t.at("a").schoenflies_match, 1);
  EXPECT_DOUBLE_EQ(t.at("a").MedianMs(), 200);
  EXPECT_DOUBLE_EQ(t.at("all").MedianMs(), 200);
  EXPECT_DOUBLE_EQ(t.at("all").MaxMs(), 300);
  EXPECT_DOUBLE_EQ(t.at("b").Recall(), 1.0);  // nothing to find
}

TEST(EvaluateMechanicalTest, OcctTruthFile) {
  absl::StatusOr<std::vector<OcctTruthLine>> lines = ParseOcctTruth(
      "# comment\n"
      "nut.brep\tD_6h\t0,0,0/0,1,0;0,0,0/0,0,1\t0,0,0/0,0,1/6\t1e-6\thex\n"
      "shaft.brep\tC_inf_v\t0,0,0/1,0,0\t0,0,0/0,0,1/0\n"
      "blob.brep\tC_1\t-\t-\n");
  ASSERT_TRUE(lines.ok()) << lines.status();
  ASSERT_EQ(lines->size(), 3u);
  absl::StatusOr<MechanicalTruth> nut = OcctTruth((*lines)[0], Vec3::Zero(), 30);
  ASSERT_TRUE(nut.ok()) << nut.status();
  EXPECT_EQ(nut->elements.size(), 23u);  // D_6h has 24 elements
  EXPECT_EQ(nut->mirrors.size(), 7u);
  EXPECT_EQ(nut->axes.size(), 7u);
  EXPECT_TRUE(nut->inversion);
  absl::StatusOr<MechanicalTruth> shaft = OcctTruth((*lines)[1], Vec3(0, 0, 10), 30);
  ASSERT_TRUE(shaft.ok());
  EXPECT_TRUE(shaft->continuous_axis);
  EXPECT_EQ(shaft->mirrors.size(), 0u);  // the mirror contains the axis: implied
  ASSERT_EQ(shaft->axes.size(), 1u);
  EXPECT_EQ(shaft->axes[0].order, 0);
  EXPECT_TRUE(InTrueGroup(*shaft, RigidTransform::Rotation(Vec3::UnitZ(), Radians(77)),
                          Vec3(0, 0, 10), 30));
  EXPECT_EQ(OcctTruth((*lines)[2], Vec3::Zero(), 30)->elements.size(), 0u);

  for (const char* bad : {"m\tC_s\n", "m\tC_s\t1,2/0,0,1\t-\n", "m\tC_s\t0,0,0/0,0,0\t-\n",
                          "m\tC_2\t-\t0,0,0/0,0,1/1\n", "m\tC_2\t-\t0,0,0/0,0,1/x\n"})
    EXPECT_FALSE(ParseOcctTruth(bad).ok()) << bad;
}

TEST(EvaluateMechanicalTest, CommandRejectsBadInput) {
  std::vector<std::string> no_args = {"evaluate-mechanical"};
  std::vector<std::string> missing = {"evaluate-mechanical", "/nonexistent/mech-dir"};
  std::vector<std::string> bad_tol = {"evaluate-mechanical", "/tmp", "--tolerance", "-1"};
  auto run = [](std::vector<std::string> a) {
    std::vector<char*> argv;
    for (std::string& s : a) argv.push_back(s.data());
    return RunEvaluateMechanical(static_cast<int>(argv.size()), argv.data());
  };
  EXPECT_TRUE(IsUsageError(run(no_args)));
  EXPECT_EQ(ExitCode(run(missing)), kExitFailure);
  EXPECT_TRUE(IsUsageError(run(bad_tol)));
}

// Every OCCT truth line: the group elements (and rotations about a
// continuous axis) map surface points onto the model's surface within the
// line's tolerance; a generic rotation and a tilted mirror do not.
TEST(EvaluateMechanicalTest, OcctTruthIsGeometricallyTrue) {
  const std::string path = std::string(ISODEX_SOURCE_DIR) + "/tests/data/occt_symmetry_truth.tsv";
  absl::StatusOr<std::string> text = testing::ReadFile(path);
  ASSERT_TRUE(text.ok()) << text.status();
  absl::StatusOr<std::vector<OcctTruthLine>> lines = ParseOcctTruth(*text);
  ASSERT_TRUE(lines.ok()) << lines.status();
  ASSERT_GE(lines->size(), 8u);
  for (const OcctTruthLine& line : *lines) {
    SCOPED_TRACE(line.model);
    const std::string model = "/usr/share/opencascade/data/" + line.model;
    absl::StatusOr<BrepModel> m = BrepModel::Read(model);
    ASSERT_TRUE(m.ok()) << m.status();
    const Vec3 center = m->info().bbox.Center();
    const double diagonal = m->info().diagonal;
    absl::StatusOr<MechanicalTruth> truth = OcctTruth(line, center, diagonal);
    ASSERT_TRUE(truth.ok()) << truth.status();
    std::vector<RigidTransform> elements = truth->elements;
    if (truth->continuous_axis) {
      const TrueAxis& a = truth->axes[0];
      for (double deg : {13.0, 101.0}) {
        const RigidTransform r = RigidTransform::Rotation(a.direction, Radians(deg), a.point);
        elements.push_back(r);
        for (const RigidTransform& g : truth->elements) elements.push_back(r.Compose(g));
      }
    }
    SurfaceProbe probe(m->shape(), line.tolerance * diagonal);
    const std::vector<Vec3> points = SurfacePoints(m->shape(), diagonal, 100);
    ASSERT_GE(points.size(), 90u);
    for (size_t e = 0; e < elements.size(); ++e) {
      int off = 0;
      for (const Vec3& x : points) off += !probe.OnSurface(elements[e].Apply(x));
      EXPECT_EQ(off, 0) << "element " << e;
    }
    const Vec3 n = Vec3(0.6, 0.2, -0.77).normalized();
    const std::vector<RigidTransform> wrong = {
        RigidTransform::Rotation(Vec3(0.3, -0.5, 0.8), Radians(37), center),
        RigidTransform::Mirror(n, n.dot(center))};
    for (size_t w = 0; w < wrong.size(); ++w) {
      int off = 0;
      for (const Vec3& x : points) off += !probe.OnSurface(wrong[w].Apply(x));
      EXPECT_GT(off, static_cast<int>(points.size()) / 5) << "non-symmetry " << w;
      EXPECT_FALSE(InTrueGroup(*truth, wrong[w], center, diagonal));
    }
  }
}

}  // namespace
}  // namespace isodex::cli

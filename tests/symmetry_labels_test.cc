// Symmetry labels without the detector (eval/symmetry_labels.h, issue 14):
// the point group of every generated mechanical part in a random pose
// equals its known truth, asymmetric and mirrored chiral parts are C_1, the
// labels do not depend on the unit, the OCCT sample models get the
// geometrically verified labels of tests/data/occt_symmetry_truth.tsv, and
// the JSON truth files round-trip.
#include "eval/symmetry_labels.h"

#include <gtest/gtest.h>

#include <BRepBuilderAPI_Transform.hxx>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <gp_Trsf.hxx>
#include <map>
#include <set>
#include <sstream>

#include "core/occt/sampler.h"
#include "eval/label_model.h"
#include "eval/models/mechanical_parts.h"
#include "eval/models/shapes.h"
#include "eval/symmetry_labels_json.h"

namespace isodex {
namespace {

const std::vector<MechanicalPart>& Parts(uint64_t seed) {
  static std::map<uint64_t, std::vector<MechanicalPart>> parts;
  auto it = parts.find(seed);
  if (it == parts.end()) {
    MechanicalOptions o;
    o.seed = seed;
    it = parts.emplace(seed, MakeMechanicalParts(o)).first;
  }
  return it->second;
}

const MechanicalPart& Part(const std::string& name, uint64_t seed = 1) {
  for (const MechanicalPart& p : Parts(seed))
    if (p.name == name) return p;
  ADD_FAILURE() << "no part " << name;
  static const MechanicalPart none;
  return none;
}

SymmetryLabels Label(const TopoDS_Shape& shape, const std::string& name,
                     const LabelModelOptions& options = {}) {
  absl::StatusOr<BrepModel> model = BrepModel::FromShape(shape, name);
  EXPECT_TRUE(model.ok()) << model.status();
  if (!model.ok()) return {};
  absl::StatusOr<SymmetryLabels> labels = LabelModel(*model, options);
  EXPECT_TRUE(labels.ok()) << labels.status();
  return labels.ok() ? *labels : SymmetryLabels{};
}

TopoDS_Shape Scaled(const TopoDS_Shape& shape, double factor) {
  gp_Trsf t;
  t.SetScale(gp_Pnt(0, 0, 0), factor);
  return BRepBuilderAPI_Transform(shape, t, Standard_True).Shape();
}

// Orders of the axes, sorted (0 = continuous).
std::vector<int32_t> Orders(const std::vector<LabelAxis>& axes) {
  std::vector<int32_t> out;
  for (const LabelAxis& a : axes) out.push_back(a.order);
  std::sort(out.begin(), out.end());
  return out;
}
std::vector<int32_t> Orders(const std::vector<TrueAxis>& axes) {
  std::vector<int32_t> out;
  for (const TrueAxis& a : axes) out.push_back(a.order);
  std::sort(out.begin(), out.end());
  return out;
}

// Parts whose symmetry is broken only by a feature smaller than 5% of the
// area: at the default min_coverage (0.95) they get the larger group, and
// the truth above the feature's share (coverages of the broken elements
// measured with record_tests: the bracket's mid-plane mirror 0.968, the
// hex nut's mirror through its waist 0.989).
const std::map<std::string, std::string>& SmallFeatureParts() {
  static const std::map<std::string, std::string> parts = {
      {"bracket-unequal-offset-hole", "C_s"},  // truth C_1: one 8 mm hole off the mid-plane
      {"hexnut-chamfer-top", "D_6h"},          // truth C_6v: one chamfered side
  };
  return parts;
}

// Every generated part of every family, in a seeded random pose: the point
// group, the number of mirrors, the axis orders, the rotoreflections and
// the inversion are the truth's, and every labelled element is an element
// of the true group. At min_coverage 0.95 the small-feature parts get the
// group without their feature instead.
void ExpectTruth(uint64_t seed, double min_coverage) {
  LabelModelOptions options;
  options.labels.min_coverage = min_coverage;
  std::set<std::string> families;
  for (const MechanicalPart& p : Parts(seed)) {
    SCOPED_TRACE(p.name + " (seed " + std::to_string(seed) + ")");
    ASSERT_FALSE(p.shape.IsNull());
    families.insert(p.family);
    const SymmetryLabels labels = Label(p.shape, p.name, options);
    const auto small = SmallFeatureParts().find(p.name);
    if (min_coverage < 0.99 && small != SmallFeatureParts().end()) {
      EXPECT_EQ(labels.schoenflies, small->second);
      continue;
    }
    EXPECT_EQ(labels.schoenflies, p.truth.schoenflies);
    EXPECT_EQ(labels.mirrors.size(), p.truth.mirrors.size());
    EXPECT_EQ(Orders(labels.axes), Orders(p.truth.axes));
    EXPECT_EQ(Orders(labels.rotoreflections), Orders(p.truth.rotoreflections));
    EXPECT_EQ(labels.inversion, p.truth.inversion);
    for (const LabelMirror& m : labels.mirrors) {
      EXPECT_TRUE(
          InTrueGroup(p.truth, RigidTransform::Mirror(m.normal, m.point), p.center, p.diagonal))
          << "mirror " << m.normal.transpose();
      EXPECT_GE(m.coverage, min_coverage);
    }
    for (const LabelAxis& a : labels.axes) {
      const double angle = a.continuous ? 0.7 : 2.0 * M_PI / a.order;
      EXPECT_TRUE(InTrueGroup(p.truth, RigidTransform::Rotation(a.direction, angle, a.point),
                              p.center, p.diagonal))
          << "axis " << a.direction.transpose() << " order " << a.order;
    }
  }
  for (const char* f :
       {"plate", "flange", "gear", "bracket", "box", "nut", "extrusion", "revolution", "negative"})
    EXPECT_TRUE(families.count(f)) << f;
}

TEST(SymmetryLabelsTest, MechanicalPartsGetTheirTruePointGroup) { ExpectTruth(1, 0.95); }
TEST(SymmetryLabelsTest, MechanicalPartsInOtherPosesGetTheirTruePointGroup) {
  ExpectTruth(7, 0.95);
}
TEST(SymmetryLabelsTest, AStrictCoverageSeesSmallFeatures) { ExpectTruth(1, 0.995); }

// A mirror image of a chiral (C_1) part is chiral too; the labels must not
// find a symmetry in the copy that the original lacks. (The bracket's
// asymmetry is a small feature: seen at a strict coverage.)
TEST(SymmetryLabelsTest, MirroredChiralPartsStayC1) {
  for (const auto& [name, min_coverage] :
       std::vector<std::pair<std::string, double>>{{"negative-box-holes", 0.95},
                                                   {"negative-fillet-hole", 0.95},
                                                   {"bracket-unequal-offset-hole", 0.995}}) {
    SCOPED_TRACE(name);
    const MechanicalPart& p = Part(name);
    ASSERT_EQ(p.truth.schoenflies, "C_1");
    const TopoDS_Shape mirrored =
        shapes::Transformed(p.shape, RigidTransform::Mirror(Vec3(0.3, -0.8, 0.5), p.center));
    LabelModelOptions options;
    options.labels.min_coverage = min_coverage;
    const SymmetryLabels labels = Label(mirrored, name, options);
    EXPECT_EQ(labels.schoenflies, "C_1");
    EXPECT_TRUE(labels.mirrors.empty());
    EXPECT_TRUE(labels.axes.empty());
    EXPECT_FALSE(labels.inversion);
  }
}

// x0.01 and x100: the same point group, the same elements (directions and
// coverages), the centroid and diagonal scaled.
TEST(SymmetryLabelsTest, LabelsDoNotDependOnTheUnit) {
  for (const char* name : {"flange-n5-hub", "bracket-equal-holes", "hexnut-chamfer-top",
                           "shaft-stepped", "box-fillet-diagonal"}) {
    const MechanicalPart& p = Part(name);
    const SymmetryLabels mm = Label(p.shape, name);
    for (double factor : {0.01, 100.0}) {
      SCOPED_TRACE(std::string(name) + " x" + std::to_string(factor));
      const SymmetryLabels scaled = Label(Scaled(p.shape, factor), name);
      EXPECT_EQ(scaled.schoenflies, mm.schoenflies);
      EXPECT_NEAR(scaled.diagonal, factor * mm.diagonal, 1e-9 * factor * mm.diagonal);
      EXPECT_LT((scaled.centroid - factor * mm.centroid).norm(), 1e-9 * factor * mm.diagonal);
      // The same planes (in any order: equal-area faces may rank apart by
      // rounding), with the same coverage.
      ASSERT_EQ(scaled.mirrors.size(), mm.mirrors.size());
      for (const LabelMirror& m : mm.mirrors) {
        int same = 0;
        for (const LabelMirror& s : scaled.mirrors)
          if (std::abs(s.normal.dot(m.normal)) > 1 - 1e-9) {
            ++same;
            EXPECT_NEAR(s.coverage, m.coverage, 1e-3);
          }
        EXPECT_EQ(same, 1) << m.normal.transpose();
      }
      EXPECT_EQ(Orders(scaled.axes), Orders(mm.axes));
      EXPECT_EQ(scaled.inversion, mm.inversion);
    }
  }
}

// The coverage of one transform: a true symmetry maps (nearly) all the
// area onto the surface; a tilted mirror, a wrong rotation, a true mirror
// shifted by 1% of the diagonal do not.
TEST(SymmetryLabelsTest, CoverageSeparatesSymmetriesFromNearMisses) {
  const MechanicalPart& p = Part("plate-row-2v");
  absl::StatusOr<BrepModel> model = BrepModel::FromShape(p.shape, p.name);
  ASSERT_TRUE(model.ok());
  SamplingOptions sampling;
  sampling.boundary = false;
  absl::StatusOr<SampleNet> net = SampleModel(*model, sampling);
  ASSERT_TRUE(net.ok());
  const ModelInfo& info = model->info();
  ASSERT_EQ(p.truth.mirrors.size(), 2u);
  const TrueMirror& m = p.truth.mirrors[0];
  EXPECT_GT(SymmetryCoverage(*net, info, RigidTransform::Mirror(m.normal, m.point)), 0.99);
  const Vec3 tilted = (m.normal + 0.05 * m.normal.unitOrthogonal()).normalized();
  EXPECT_LT(SymmetryCoverage(*net, info, RigidTransform::Mirror(tilted, m.point)), 0.9);
  EXPECT_LT(
      SymmetryCoverage(*net, info,
                       RigidTransform::Mirror(m.normal, m.point + 0.01 * info.diagonal * m.normal)),
      0.9);
  // Half-turn about the axis of the two mirrors is a symmetry; a 90-degree
  // turn about it is not.
  const Vec3 axis = p.truth.mirrors[0].normal.cross(p.truth.mirrors[1].normal).normalized();
  EXPECT_GT(SymmetryCoverage(*net, info, RigidTransform::Rotation(axis, M_PI, info.centroid)),
            0.99);
  EXPECT_LT(SymmetryCoverage(*net, info, RigidTransform::Rotation(axis, M_PI / 2, info.centroid)),
            0.5);
  EXPECT_EQ(SymmetryCoverage(SampleNet{}, info, RigidTransform()), 0.0);
  // Several at once over one index of the net: the same values, in order.
  const std::vector<RigidTransform> both = {RigidTransform::Mirror(tilted, m.point),
                                            RigidTransform::Mirror(m.normal, m.point)};
  const std::vector<double> coverages = SymmetryCoverages(*net, info, both);
  ASSERT_EQ(coverages.size(), 2u);
  EXPECT_EQ(coverages[0], SymmetryCoverage(*net, info, both[0]));
  EXPECT_EQ(coverages[1], SymmetryCoverage(*net, info, both[1]));
  EXPECT_EQ(SymmetryCoverages(SampleNet{}, info, both), std::vector<double>(2, 0.0));
}

// Through the centroid, a feature below 1 - min_coverage of the area still
// breaks a symmetry when it pulls the centroid off the rest's element (the
// missing bolt hole: 2.7% of the area, 28 mm out); with refine the element
// may pass about a refined point, and area alone decides.
TEST(SymmetryLabelsTest, RefineLetsAreaAloneDecide) {
  const MechanicalPart& p = Part("flange-n6-missing");
  ASSERT_EQ(p.truth.schoenflies, "C_2v");
  EXPECT_EQ(Label(p.shape, p.name).schoenflies, "C_2v");
  LabelModelOptions refine;
  refine.labels.refine = true;
  const SymmetryLabels refined = Label(p.shape, p.name, refine);
  EXPECT_EQ(refined.schoenflies, "D_6h");
  // The refined elements pass about a point off the centroid, towards
  // the side of the missing hole's opposite (the rest's centre).
  double largest_shift = 0.0;
  for (const LabelMirror& m : refined.mirrors)
    largest_shift = std::max(largest_shift, std::abs((m.point - refined.centroid).dot(m.normal)));
  EXPECT_GT(largest_shift, 0.002 * refined.diagonal);
  EXPECT_LT(largest_shift, 0.05 * refined.diagonal);
  // A clean part is the same either way.
  const MechanicalPart& clean = Part("flange-n6");
  EXPECT_EQ(Label(clean.shape, clean.name, refine).schoenflies, "D_6h");
}

// The ~500-face benchmark plate: its group, with a candidate set of a few
// hundred directions (what keeps a large part to a fraction of a second).
TEST(SymmetryLabelsTest, LargePlateLabelsFromABoundedCandidateSet) {
  const MechanicalPart p = MakePocketPlate(10, 3);
  absl::StatusOr<BrepModel> model = BrepModel::FromShape(p.shape, p.name);
  ASSERT_TRUE(model.ok());
  EXPECT_GE(model->face_count(), 500);
  absl::StatusOr<SymmetryLabels> labels = LabelModel(*model);
  ASSERT_TRUE(labels.ok());
  EXPECT_EQ(labels->schoenflies, p.truth.schoenflies);
  EXPECT_EQ(labels->mirrors.size(), 4u);
  EXPECT_LE(labels->candidates, 400);
}

TEST(SymmetryLabelsTest, EmptyNetIsC1) {
  ModelInfo info;
  info.diagonal = 10;
  const SymmetryLabels labels = LabelSymmetry(SampleNet{}, info);
  EXPECT_EQ(labels.schoenflies, "C_1");
  EXPECT_TRUE(labels.mirrors.empty() && labels.axes.empty());
}

// With record_tests every test is listed with its exact coverage; on a
// clean part the kept elements are the tests at or above min_coverage.
TEST(SymmetryLabelsTest, RecordedTestsExplainTheLabels) {
  const MechanicalPart& p = Part("box-fillet-top");  // C_2v
  LabelModelOptions options;
  options.labels.record_tests = true;
  options.target_points = 8000;  // every test runs to the end: keep it cheap
  const SymmetryLabels labels = Label(p.shape, p.name, options);
  EXPECT_EQ(labels.schoenflies, "C_2v");
  int mirrors = 0, half_turns = 0;
  for (const LabelTest& t : labels.tests) {
    EXPECT_GE(t.coverage, 0.0);
    EXPECT_LE(t.coverage, 1.0);
    if (t.coverage < 0.95) continue;
    mirrors += t.kind == "mirror";
    half_turns += t.kind == "rotation" && std::abs(t.angle_deg - 180) < 1e-9;
  }
  EXPECT_EQ(mirrors, 2);
  EXPECT_EQ(half_turns, 1);
  EXPECT_GT(labels.tests.size(), 20u);
}

// The OCCT sample models of tests/data/occt_symmetry_truth.tsv (exact
// symmetry, verified on surface points). The labels agree, except where
// the truth is stricter than 95% of the area: the bottle's thread (0.4% of
// its area) breaks its C_2v, and only a coverage above the thread's area
// sees that.
TEST(SymmetryLabelsTest, OcctSamplesMatchTheirVerifiedTruth) {
  const std::string path = std::string(ISODEX_SOURCE_DIR) + "/tests/data/occt_symmetry_truth.tsv";
  std::ifstream in(path);
  ASSERT_TRUE(in) << path;
  std::string line;
  int checked = 0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    std::string model, schoenflies;
    std::getline(fields, model, '\t');
    std::getline(fields, schoenflies, '\t');
    SCOPED_TRACE(model);
    const std::string file = "/usr/share/opencascade/data/" + model;
    absl::StatusOr<SymmetryLabels> labels = LabelModelFile(file);
    ASSERT_TRUE(labels.ok()) << labels.status();
    ++checked;
    if (model == "occ/bottle.brep") {
      EXPECT_EQ(labels->schoenflies, "C_2v");
      LabelModelOptions strict;
      strict.labels.min_coverage = 0.999;
      absl::StatusOr<SymmetryLabels> exact = LabelModelFile(file, strict);
      ASSERT_TRUE(exact.ok());
      EXPECT_EQ(exact->schoenflies, schoenflies);
      continue;
    }
    EXPECT_EQ(labels->schoenflies, schoenflies);
  }
  EXPECT_GE(checked, 9);
}

TEST(SymmetryLabelsJsonTest, RoundTrip) {
  SymmetryLabels labels;
  labels.model = "a/b.step";
  labels.schoenflies = "D_inf_h";
  labels.mirrors.push_back({Vec3(0, 0, 1), Vec3(1, 2, 3), 0.999});
  labels.axes.push_back({Vec3(0, 0, 1), Vec3(1, 2, 3), 0, true, 0.998});
  labels.axes.push_back({Vec3(1, 0, 0), Vec3(1, 2, 3), 2, false, 0.97});
  labels.rotoreflections.push_back({Vec3(0, 1, 0), Vec3(1, 2, 3), 4, false, 0.96});
  labels.inversion = true;
  labels.inversion_coverage = 0.995;
  labels.inversion_point = Vec3(1, 2, 3.5);
  labels.centroid = Vec3(1, 2, 3);
  labels.diagonal = 42.5;
  labels.min_coverage = 0.95;
  labels.distance_tolerance = 0.002;
  labels.samples = 30000;
  labels.candidates = 77;
  absl::StatusOr<SymmetryLabels> back = ParseSymmetryLabelsJson(SymmetryLabelsJson(labels));
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->model, labels.model);
  EXPECT_EQ(back->schoenflies, labels.schoenflies);
  ASSERT_EQ(back->mirrors.size(), 1u);
  EXPECT_EQ(back->mirrors[0].point, labels.mirrors[0].point);
  EXPECT_EQ(back->mirrors[0].coverage, 0.999);
  ASSERT_EQ(back->axes.size(), 2u);
  EXPECT_TRUE(back->axes[0].continuous);
  EXPECT_EQ(back->axes[0].order, 0);
  EXPECT_EQ(back->axes[1].order, 2);
  EXPECT_EQ(back->axes[1].direction, Vec3(1, 0, 0));
  ASSERT_EQ(back->rotoreflections.size(), 1u);
  EXPECT_EQ(back->rotoreflections[0].order, 4);
  EXPECT_TRUE(back->inversion);
  EXPECT_EQ(back->inversion_coverage, 0.995);
  EXPECT_EQ(back->inversion_point, Vec3(1, 2, 3.5));
  EXPECT_EQ(back->centroid, labels.centroid);
  EXPECT_EQ(back->diagonal, 42.5);
  EXPECT_EQ(back->samples, 30000);
  EXPECT_EQ(back->candidates, 77);
  EXPECT_EQ(SymmetryLabelsJson(*back), SymmetryLabelsJson(labels));
}

TEST(SymmetryLabelsJsonTest, RejectsMalformedLabels) {
  SymmetryLabels labels;
  labels.diagonal = 1;
  labels.axes.push_back({Vec3(0, 0, 1), Vec3::Zero(), 3, false, 1.0});
  const std::string good = SymmetryLabelsJson(labels);
  ASSERT_TRUE(ParseSymmetryLabelsJson(good).ok());
  auto with = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    const size_t at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) s.replace(at, from.size(), to);
    return s;
  };
  for (const std::string& bad :
       {std::string("[]"), std::string("{"), with("isodex.symmetry-labels/1", "other/1"),
        with("\"schoenflies\": \"C_1\"", "\"schoenflies\": 3"),
        with("\"diagonal\": 1.0", "\"diagonal\": 0.0"), with("\"order\": 3", "\"order\": 1"),
        with("\"order\": 3", "\"order\": 0"), with("\"continuous\": false", "\"continuous\": 1"),
        with("\"inversion\": false", "\"inversion\": \"no\""),
        with("\"mirrors\": []",
             "\"mirrors\": [{\"normal\": [0, 0, 0], \"point\": [0, 0, 0], "
             "\"coverage\": 1}]"),
        with("\"samples\": 0", "\"samples\": 0.5")}) {
    EXPECT_FALSE(ParseSymmetryLabelsJson(bad).ok()) << bad;
  }
}

}  // namespace
}  // namespace isodex

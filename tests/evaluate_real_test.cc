// The counting of isodex evaluate-real (issue 14) on small constructed
// inputs: the chirality rule behind the expected `mirrored` flag, copies
// located in an answer with twins of the original skipped, recall at k,
// the inputs' part ids, families and subset, the pin-header queries, the
// detector's whole-part elements (closure, snapping, continuous axes), the
// matching tolerances against labels, false generators, and the label
// records kept between runs.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "absl/strings/str_cat.h"
#include "eval/answer_cache.h"
#include "eval/part_elements.h"
#include "eval/real_evaluation.h"
#include "eval/real_inputs.h"
#include "eval/real_scores.h"
#include "eval/real_stages.h"
#include "tests/util/files.h"

namespace isodex {
namespace {

using ::isodex::testing::TempDir;
using ::isodex::testing::WriteFile;

constexpr double kPi = 3.14159265358979323846;

double Radians(double deg) { return deg * kPi / 180.0; }

// Labels of a unit-diagonal part about the origin.
SymmetryLabels Labels() {
  SymmetryLabels l;
  l.diagonal = 1.0;
  return l;
}

// ------------------------------------------------------------- chirality

TEST(RealScoresTest, OnlyPartsWithoutIndirectElementsAreChiral) {
  SymmetryLabels none = Labels();
  EXPECT_TRUE(IsChiral(none));
  SymmetryLabels c2 = Labels();
  c2.axes.push_back({Vec3::UnitZ(), Vec3::Zero(), 2, false, 1.0});
  EXPECT_TRUE(IsChiral(c2));  // C_2: proper rotations only
  SymmetryLabels cs = Labels();
  cs.mirrors.push_back({Vec3::UnitX(), Vec3::Zero(), 1.0});
  EXPECT_FALSE(IsChiral(cs));
  SymmetryLabels s4 = Labels();
  s4.rotoreflections.push_back({Vec3::UnitZ(), Vec3::Zero(), 4, false, 1.0});
  EXPECT_FALSE(IsChiral(s4));
  SymmetryLabels ci = Labels();
  ci.inversion = true;
  EXPECT_FALSE(IsChiral(ci));
  // A continuous axis: its mirrors are implied, not listed.
  SymmetryLabels revolution = Labels();
  revolution.axes.push_back({Vec3::UnitZ(), Vec3::Zero(), 0, true, 1.0});
  EXPECT_FALSE(IsChiral(revolution));
}

// At the flag's margin an indirect element counts only when it maps at
// least 1 - margin of the surface: a mirror at 0.976 (a DIP socket's) makes
// a part achiral by the labels' rule and chiral at 1%.
TEST(RealScoresTest, ChiralityAtTheFlagsMarginCountsOnlyNearlyExactElements) {
  EXPECT_DOUBLE_EQ(FlagMargin(), 0.01);
  SymmetryLabels socket = Labels();
  socket.mirrors.push_back({Vec3::UnitX(), Vec3::Zero(), 0.976});
  EXPECT_FALSE(IsChiral(socket));
  EXPECT_TRUE(IsChiralAtMargin(socket, 0.01));
  EXPECT_FALSE(IsChiralAtMargin(socket, 0.03));
  SymmetryLabels exact = Labels();
  exact.mirrors.push_back({Vec3::UnitX(), Vec3::Zero(), 0.995});
  EXPECT_FALSE(IsChiralAtMargin(exact, 0.01));
  SymmetryLabels s4 = Labels();
  s4.rotoreflections.push_back({Vec3::UnitZ(), Vec3::Zero(), 4, false, 0.97});
  EXPECT_TRUE(IsChiralAtMargin(s4, 0.01));
  s4.rotoreflections[0].coverage = 1.0;
  EXPECT_FALSE(IsChiralAtMargin(s4, 0.01));
  SymmetryLabels ci = Labels();
  ci.inversion = true;
  ci.inversion_coverage = 0.96;
  EXPECT_TRUE(IsChiralAtMargin(ci, 0.01));
  ci.inversion_coverage = 0.999;
  EXPECT_FALSE(IsChiralAtMargin(ci, 0.01));
  // A continuous axis's implied mirrors, by its rotation's coverage; a
  // finite proper axis is no indirect element.
  SymmetryLabels revolution = Labels();
  revolution.axes.push_back({Vec3::UnitZ(), Vec3::Zero(), 0, true, 1.0});
  EXPECT_FALSE(IsChiralAtMargin(revolution, 0.01));
  SymmetryLabels c4 = Labels();
  c4.axes.push_back({Vec3::UnitZ(), Vec3::Zero(), 4, false, 1.0});
  EXPECT_TRUE(IsChiralAtMargin(c4, 0.01));
  // Chiral by the labels' rule: chiral at any margin.
  EXPECT_TRUE(IsChiralAtMargin(Labels(), 0.5));
}

TEST(RealScoresTest, OnlyMirrorImagesOfChiralPartsAreExpectedMirrored) {
  SymmetryLabels chiral = Labels();
  SymmetryLabels mirror = Labels();
  mirror.mirrors.push_back({Vec3::UnitY(), Vec3::Zero(), 1.0});
  EXPECT_TRUE(ExpectedMirrored(true, chiral));
  EXPECT_FALSE(ExpectedMirrored(false, chiral));  // moved, re-exported
  EXPECT_FALSE(ExpectedMirrored(true, mirror));   // the mirror image is a moved copy
  EXPECT_FALSE(ExpectedMirrored(false, mirror));
}

// ------------------------------------------------------------- locating

CopyFinding Finding(const std::string& copy, bool expected_mirrored) {
  CopyFinding f;
  f.original = "o.step";
  f.copy = copy;
  f.expected_mirrored = expected_mirrored;
  return f;
}

TEST(RealScoresTest, LocatesCopiesAndChecksTheirFlag) {
  const std::set<std::string> own = {"o.moved", "o.mirrored", "o.reexport"};
  const std::vector<RankedPart> answer = {{"o.reexport", false, 1.0},
                                          {"o.moved", false, 1.0},
                                          {"other", false, 0.3},
                                          {"o.mirrored", true, 1.0}};
  CopyFinding moved = Finding("o.moved", false);
  LocateCopy(answer, own, 0.98, moved);
  EXPECT_EQ(moved.rank, 2);
  EXPECT_EQ(moved.effective_rank, 2);
  EXPECT_TRUE(moved.Hit());
  CopyFinding mirrored = Finding("o.mirrored", true);
  LocateCopy(answer, own, 0.98, mirrored);
  EXPECT_EQ(mirrored.rank, 4);  // right flag, but not in the top 3
  EXPECT_TRUE(mirrored.mirrored);
  EXPECT_FALSE(mirrored.Hit());
  EXPECT_TRUE(mirrored.Hit(4));
  CopyFinding wrong_flag = Finding("o.reexport", true);
  LocateCopy(answer, own, 0.98, wrong_flag);
  EXPECT_EQ(wrong_flag.rank, 1);
  EXPECT_FALSE(wrong_flag.Hit());
  CopyFinding missing = Finding("o.absent", false);
  LocateCopy(answer, own, 0.98, missing);
  EXPECT_EQ(missing.rank, 0);
  EXPECT_FALSE(missing.Hit());
}

// A twin of the original (another model of the corpus that is the same
// part) does not push a copy out of the top 3; a merely similar part does.
TEST(RealScoresTest, TwinsOfTheOriginalAreSkipped) {
  const std::set<std::string> own = {"o.moved", "o.mirrored", "o.reexport"};
  const std::vector<RankedPart> answer = {{"o.reexport", false, 1.0},  {"twin.stp", false, 0.995},
                                          {"twin.moved", false, 0.99}, {"o.moved", false, 1.0},
                                          {"similar", false, 0.97},    {"o.mirrored", true, 0.99}};
  EXPECT_TRUE(IsTwin(answer[1], own, 0.98));
  EXPECT_FALSE(IsTwin(answer[0], own, 0.98));  // its own copy
  EXPECT_FALSE(IsTwin(answer[4], own, 0.98));
  CopyFinding moved = Finding("o.moved", false);
  LocateCopy(answer, own, 0.98, moved);
  EXPECT_EQ(moved.rank, 4);
  EXPECT_EQ(moved.effective_rank, 2);
  EXPECT_TRUE(moved.Hit());
  CopyFinding mirrored = Finding("o.mirrored", true);
  LocateCopy(answer, own, 0.98, mirrored);
  EXPECT_EQ(mirrored.effective_rank, 4);  // behind a part that is only similar
  EXPECT_FALSE(mirrored.Hit());
}

TEST(RealScoresTest, RecallAtKCountsDistinctRelevantPartsInTheFirstK) {
  const std::vector<std::string> ranked = {"a", "x", "b", "y", "c"};
  EXPECT_DOUBLE_EQ(RecallAtK(ranked, {"a", "b", "c", "d"}, 5), 0.75);
  EXPECT_DOUBLE_EQ(RecallAtK(ranked, {"a", "b", "c", "d"}, 2), 0.25);
  EXPECT_DOUBLE_EQ(RecallAtK(ranked, {"z"}, 10), 0.0);
  EXPECT_DOUBLE_EQ(RecallAtK({}, {}, 10), 1.0);
  Fraction f;
  EXPECT_DOUBLE_EQ(f.Value(), 1.0);
  f.Add(true);
  f.Add(false);
  f.Add(true);
  f.Add(true);
  EXPECT_DOUBLE_EQ(f.Value(), 0.75);
}

// ------------------------------------------------------------- inputs

TEST(RealInputsTest, PartIdsKeepTheFolderAndTheExtension) {
  TempDir dir;
  const std::string root = dir / "kicad";
  WriteFile(root + "/Package_SO/SOIC-8.step", "x");
  WriteFile(root + "/Package_SO/SOIC-8.igs", "x");
  WriteFile(root + "/Package_SO/readme.txt", "x");
  WriteFile(root + "/Package_SO/deep/TSSOP.stp", "x");
  WriteFile(root + "/loose.brep", "x");
  WriteFile(dir / "single.iges", "x");
  absl::StatusOr<std::vector<RealModel>> models = FindRealModels({root, dir / "single.iges"});
  ASSERT_TRUE(models.ok()) << models.status();
  std::vector<std::string> ids, families;
  for (const RealModel& m : *models) ids.push_back(m.part_id), families.push_back(m.family);
  EXPECT_EQ(ids, (std::vector<std::string>{
                     "kicad/Package_SO/SOIC-8.igs", "kicad/Package_SO/SOIC-8.step",
                     "kicad/Package_SO/deep/TSSOP.stp", "kicad/loose.brep", "single.iges"}));
  EXPECT_EQ(families, (std::vector<std::string>{"Package_SO", "Package_SO", "Package_SO", "kicad",
                                                dir.path().substr(dir.path().rfind('/') + 1)}));
  EXPECT_TRUE(std::filesystem::path((*models)[0].path).is_absolute());
}

TEST(RealInputsTest, BadInputsAreNamed) {
  TempDir dir;
  WriteFile(dir / "a/x.step", "x");
  WriteFile(dir / "notes.txt", "x");
  absl::StatusOr<std::vector<RealModel>> missing = FindRealModels({dir / "nope"});
  EXPECT_TRUE(absl::IsNotFound(missing.status()));
  EXPECT_NE(missing.status().message().find("nope"), std::string::npos);
  absl::StatusOr<std::vector<RealModel>> text = FindRealModels({dir / "notes.txt"});
  EXPECT_TRUE(absl::IsInvalidArgument(text.status()));
  absl::StatusOr<std::vector<RealModel>> twice = FindRealModels({dir / "a", dir / "a"});
  EXPECT_TRUE(absl::IsInvalidArgument(twice.status()));
  EXPECT_NE(twice.status().message().find("a/x.step"), std::string::npos);
}

TEST(RealInputsTest, SubsetTakesTheFirstOfEachFamilyThenALimit) {
  std::vector<RealModel> models;
  for (const char* id : {"r/A/1", "r/A/2", "r/A/3", "r/B/1", "r/B/2", "r/C/1"})
    models.push_back({id, id, std::string(id).substr(2, 1)});
  auto ids = [](const std::vector<RealModel>& ms) {
    std::vector<std::string> out;
    for (const RealModel& m : ms) out.push_back(m.part_id);
    return out;
  };
  EXPECT_EQ(ids(SelectSubset(models, 2, 0)),
            (std::vector<std::string>{"r/A/1", "r/A/2", "r/B/1", "r/B/2", "r/C/1"}));
  EXPECT_EQ(ids(SelectSubset(models, 1, 2)), (std::vector<std::string>{"r/A/1", "r/B/1"}));
  EXPECT_EQ(ids(SelectSubset(models, 0, 0)).size(), 6u);
}

// A held-out sample: the first S of each family skipped, then N spread
// evenly over the rest (positions floor(i * rest / N)), or the first N.
TEST(RealInputsTest, SubsetSkipsAndSpreadsForAHeldOutSample) {
  std::vector<RealModel> models;
  for (int i = 0; i < 10; ++i) {
    const std::string id = absl::StrCat("r/A/", i);
    models.push_back({id, id, "A"});
  }
  for (const char* id : {"r/B/0", "r/B/1", "r/B/2"}) models.push_back({id, id, "B"});
  auto ids = [](const std::vector<RealModel>& ms) {
    std::vector<std::string> out;
    for (const RealModel& m : ms) out.push_back(m.part_id);
    return out;
  };
  // A: rest 2..9 (8 models), 3 spread at 0, 2, 5 of them; B: rest {2}.
  EXPECT_EQ(ids(SelectSubset(models, 3, 0, 2, true)),
            (std::vector<std::string>{"r/A/2", "r/A/4", "r/A/7", "r/B/2"}));
  EXPECT_EQ(ids(SelectSubset(models, 3, 0, 2, false)),
            (std::vector<std::string>{"r/A/2", "r/A/3", "r/A/4", "r/B/2"}));
  // Skipping a whole family leaves nothing of it; a limit still applies.
  EXPECT_EQ(ids(SelectSubset(models, 0, 0, 3, true)).size(), 7u);
  EXPECT_EQ(ids(SelectSubset(models, 0, 2, 0, true)),
            (std::vector<std::string>{"r/A/0", "r/A/1"}));
  EXPECT_EQ(ids(SelectSubset(models, 2, 0, 0, true)),
            (std::vector<std::string>{"r/A/0", "r/A/5", "r/B/0", "r/B/1"}));
}

TEST(RealInputsTest, SingleRowNamesGiveCountAndVariant) {
  std::optional<SingleRowName> n = ParseSingleRowName("PinHeader_1x05_P2.54mm_Vertical.step");
  ASSERT_TRUE(n);
  EXPECT_EQ(n->prefix, "PinHeader_");
  EXPECT_EQ(n->pins, 5);
  EXPECT_EQ(n->variant, "_P2.54mm_Vertical");
  n = ParseSingleRowName("PinHeader_1x12_P1.27mm_Vertical_SMD_Pin1Left.step");
  ASSERT_TRUE(n);
  EXPECT_EQ(n->pins, 12);
  EXPECT_EQ(n->variant, "_P1.27mm_Vertical_SMD_Pin1Left");
  EXPECT_FALSE(ParseSingleRowName("PinHeader_2x05_P2.54mm_Vertical.step"));
  EXPECT_FALSE(ParseSingleRowName("PinHeader_1xA_P2.54mm.step"));
  EXPECT_FALSE(ParseSingleRowName("PinHeader_1x5x_P2.54mm.step"));
  EXPECT_FALSE(ParseSingleRowName("SOIC-8.step"));
}

std::vector<RealModel> Headers(const std::string& family, const std::string& variant,
                               std::vector<int> counts) {
  std::vector<RealModel> out;
  for (int n : counts) {
    const std::string name =
        "PinHeader_1x" + std::string(n < 10 ? "0" : "") + std::to_string(n) + variant + ".step";
    out.push_back({"/k/" + family + "/" + name, "k/" + family + "/" + name, family});
  }
  return out;
}

TEST(RealInputsTest, PinHeaderQueriesFindTheNextFiveOfTheSameVariant) {
  std::vector<RealModel> models =
      Headers("Connector_PinHeader_2.54mm", "_P2.54mm_Vertical", {1, 2, 3, 4, 5, 6, 7, 9, 12});
  for (const RealModel& m : Headers("Connector_PinHeader_2.54mm", "_P2.54mm_Horizontal", {1, 2}))
    models.push_back(m);
  // Not a pin-header family: never queried.
  for (const RealModel& m : Headers("Connector_JST", "_P2.50mm_Vertical", {1, 2, 3}))
    models.push_back(m);
  const std::vector<ContainsQuery> all = PinHeaderQueries(models, 100);
  // Horizontal 1x01; vertical 1x01 ... 1x07 and 1x09 (1x12 has no target).
  ASSERT_EQ(all.size(), 9u);
  EXPECT_EQ(all[0].query.part_id,
            "k/Connector_PinHeader_2.54mm/PinHeader_1x01_P2.54mm_Horizontal.step");
  ASSERT_EQ(all[0].targets.size(), 1u);
  const ContainsQuery& v4 = all[4];  // vertical 1x04
  EXPECT_NE(v4.query.part_id.find("1x04_P2.54mm_Vertical"), std::string::npos);
  std::vector<std::string> targets;
  for (const RealModel& t : v4.targets)
    targets.push_back(t.part_id.substr(t.part_id.rfind('/') + 1));
  EXPECT_EQ(targets,
            (std::vector<std::string>{
                "PinHeader_1x05_P2.54mm_Vertical.step", "PinHeader_1x06_P2.54mm_Vertical.step",
                "PinHeader_1x07_P2.54mm_Vertical.step", "PinHeader_1x09_P2.54mm_Vertical.step"}));
  // Bounded and evenly spread: 3 of the 9.
  const std::vector<ContainsQuery> three = PinHeaderQueries(models, 3);
  ASSERT_EQ(three.size(), 3u);
  EXPECT_EQ(three[0].query.part_id, all[0].query.part_id);
  EXPECT_EQ(three[1].query.part_id, all[3].query.part_id);
  EXPECT_EQ(three[2].query.part_id, all[6].query.part_id);
  EXPECT_TRUE(PinHeaderQueries(models, 0).empty());
}

// ------------------------------------------------------------- elements

Symmetry WholePart(int32_t id, const RigidTransform& t) {
  Symmetry s;
  s.id = id;
  s.transform = t;
  s.params = ClassifyIsometry(t, Vec3::Zero(), 1.0);
  s.coverage = 1.0;
  s.patch_a.faces = s.patch_b.faces = {0, 1, 2};
  return s;
}

Detection DetectionOf(const std::vector<RigidTransform>& whole_part) {
  Detection d;
  for (const RigidTransform& t : whole_part)
    d.symmetries.push_back(WholePart(static_cast<int32_t>(d.symmetries.size()), t));
  return d;
}

const ElementAxis* AxisAlong(const PartElements& e, const Vec3& d) {
  for (const ElementAxis& a : e.axes)
    if (std::abs(a.direction.dot(d)) > 0.999) return &a;
  return nullptr;
}

TEST(PartElementsTest, TwoMirrorsImplyTheirHalfTurn) {
  const PartElements e =
      DetectedElements(DetectionOf({RigidTransform::Mirror(Vec3::UnitX(), Vec3::Zero()),
                                    RigidTransform::Mirror(Vec3::UnitY(), Vec3::Zero())}),
                       Vec3::Zero(), 1.0);
  EXPECT_TRUE(e.closed);
  EXPECT_EQ(e.mirrors.size(), 2u);
  ASSERT_EQ(e.axes.size(), 1u);
  EXPECT_EQ(e.axes[0].order, 2);
  EXPECT_NEAR(std::abs(e.axes[0].direction.z()), 1.0, 1e-9);
}

// A 4-fold turn detected 0.4 degrees off and one mirror: the group C_4v,
// with the three mirrors the detection did not list.
TEST(PartElementsTest, ClosureSnapsNoisyAnglesAndAddsImpliedMirrors) {
  const PartElements e =
      DetectedElements(DetectionOf({RigidTransform::Rotation(Vec3::UnitZ(), Radians(90.4)),
                                    RigidTransform::Mirror(Vec3::UnitX(), Vec3::Zero())}),
                       Vec3::Zero(), 1.0);
  EXPECT_TRUE(e.closed);
  EXPECT_EQ(e.mirrors.size(), 4u);
  const ElementAxis* z = AxisAlong(e, Vec3::UnitZ());
  ASSERT_NE(z, nullptr);
  EXPECT_EQ(z->order, 4);
  EXPECT_EQ(e.axes.size(), 1u);
}

TEST(PartElementsTest, PartialCoverageAndTranslationsAreNotWholePart) {
  Detection d = DetectionOf({RigidTransform::Mirror(Vec3::UnitX(), Vec3::Zero()),
                             RigidTransform::Translation(Vec3(0.3, 0, 0))});
  d.symmetries[0].coverage = 0.9;  // below PartSymmetryOptions' 0.985
  const PartElements e = DetectedElements(d, Vec3::Zero(), 1.0);
  EXPECT_TRUE(e.mirrors.empty());
  EXPECT_TRUE(e.axes.empty());
}

// Generators of no finite group (quarter turns about axes 30 degrees
// apart): the closure stops, and the generators and their products are
// the elements.
TEST(PartElementsTest, AnInfiniteGroupStopsTheClosure) {
  const Vec3 tilted(std::sin(Radians(30)), 0, std::cos(Radians(30)));
  const PartElements e =
      DetectedElements(DetectionOf({RigidTransform::Rotation(Vec3::UnitZ(), kPi / 2),
                                    RigidTransform::Rotation(tilted, kPi / 2),
                                    RigidTransform::Mirror(Vec3::UnitX(), Vec3::Zero())}),
                       Vec3::Zero(), 1.0);
  EXPECT_FALSE(e.closed);
  EXPECT_FALSE(e.mirrors.empty());
  EXPECT_NE(AxisAlong(e, Vec3::UnitZ()), nullptr);
}

TEST(PartElementsTest, RevolutionGroupsGiveContinuousAxes) {
  Detection d;
  SymmetryGroup g;
  g.type = GroupType::kRevolution;
  g.axis_direction = Vec3::UnitY();
  g.faces = {0, 1};
  g.coverage = 0.995;
  d.groups.push_back(g);
  g.axis_direction = Vec3::UnitX();
  g.coverage = 0.5;  // a boss of revolution on the part: not its axis
  d.groups.push_back(g);
  const PartElements e = DetectedElements(d, Vec3::Zero(), 1.0);
  ASSERT_EQ(e.axes.size(), 1u);
  EXPECT_TRUE(e.axes[0].continuous);
  EXPECT_EQ(e.axes[0].order, 0);
  EXPECT_NEAR(std::abs(e.axes[0].direction.y()), 1.0, 1e-9);
}

// The tolerances: 2 degrees and 0.5% of the diagonal by default.
TEST(PartElementsTest, LabelsMatchWithinTheTolerances) {
  PartElements found;
  const Vec3 tilted(std::sin(Radians(1.5)), 0, std::cos(Radians(1.5)));
  found.mirrors.push_back({tilted, Vec3(0, 0, 0.004)});  // 1.5 deg, 0.4% off
  found.axes.push_back({Vec3::UnitX(), Vec3(0, 0.003, 0), 4, false});
  SymmetryLabels labels = Labels();
  labels.diagonal = 2.0;  // lengths scale with the diagonal
  labels.mirrors.push_back({Vec3::UnitZ(), Vec3::Zero(), 1.0});
  labels.axes.push_back({Vec3::UnitX(), Vec3::Zero(), 4, false, 1.0});
  const LabelRecall hit = MatchLabels(labels, found);
  EXPECT_EQ(hit.found(), 2);
  EXPECT_TRUE(hit.missed.empty());

  ElementTolerances strict;
  strict.angle_deg = 1.0;
  strict.distance = 0.001;
  const LabelRecall strict_recall = MatchLabels(labels, found, strict);
  EXPECT_EQ(strict_recall.mirrors_found, 0);  // 1.5 degrees off
  EXPECT_EQ(strict_recall.axes_found, 0);     // 0.15% of the diagonal off
  EXPECT_EQ(strict_recall.missed.size(), 2u);

  // The axis must have the labelled order.
  labels.axes[0].order = 2;
  EXPECT_EQ(MatchLabels(labels, found).axes_found, 0);
}

TEST(PartElementsTest, AContinuousAxisImpliesTheMirrorsThroughIt) {
  PartElements found;
  found.axes.push_back({Vec3::UnitZ(), Vec3::Zero(), 0, true});
  SymmetryLabels labels = Labels();
  labels.mirrors.push_back({Vec3::UnitX(), Vec3::Zero(), 1.0});  // contains the axis
  labels.mirrors.push_back({Vec3::UnitZ(), Vec3::Zero(), 1.0});  // perpendicular to it
  labels.axes.push_back({Vec3::UnitZ(), Vec3::Zero(), 0, true, 1.0});
  const LabelRecall r = MatchLabels(labels, found);
  EXPECT_EQ(r.mirrors_found, 1);
  EXPECT_EQ(r.axes_found, 1);
}

// ------------------------------------------------------------- false generators

// ---------------------------------------------------------- kept answers

CachedAnswer TwoParts() {
  CachedAnswer a;
  a.ms = 1234.5;
  a.parts = {{"kicad/Package_SO/SO-8.step", false, 0.75},
             {"copies/kicad/Package_SO/SO-8.step.copies/SO-8.mirrored.step", true,
              0.98765432109876543}};
  return a;
}

TEST(AnswerCacheTest, LinesReadBackExactlyAndOnlyUnderTheirKey) {
  const CachedAnswer a = TwoParts();
  const std::optional<std::string> line = AnswerLine("k1", "kicad/Package_SO/SO-8.step", a);
  ASSERT_TRUE(line.has_value());
  ASSERT_EQ(line->back(), '\n');
  const std::string body = line->substr(0, line->size() - 1);
  const auto parsed = ParseAnswerLine(body, "k1");
  ASSERT_TRUE(parsed.has_value());
  EXPECT_EQ(parsed->first, "kicad/Package_SO/SO-8.step");
  EXPECT_EQ(parsed->second.ms, a.ms);
  ASSERT_EQ(parsed->second.parts.size(), 2u);
  EXPECT_EQ(parsed->second.parts[1].part_id, a.parts[1].part_id);
  EXPECT_TRUE(parsed->second.parts[1].mirrored);
  EXPECT_EQ(parsed->second.parts[1].coverage, a.parts[1].coverage);  // exactly
  EXPECT_FALSE(ParseAnswerLine(body, "k2").has_value());
  // Truncated anywhere (a run killed while writing), it does not parse.
  for (size_t n = 0; n < body.size(); ++n)
    EXPECT_FALSE(ParseAnswerLine(body.substr(0, n), "k1").has_value()) << n;
  // Out-of-range or malformed fields.
  for (const auto& [from, to] : std::vector<std::pair<std::string, std::string>>{
           {"\t0.75\t", "\t1.5\t"},     // coverage above 1
           {"\t1\t", "\t2\t"},          // mirrored neither 0 nor 1
           {"\t1234.5\t", "\tnan\t"},   // time not a number
           {"\t2\t", "\t3\t"},          // count not that of the fields
           {"\tend", "\tEND"}}) {
    std::string bad = body;
    const size_t at = bad.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    bad.replace(at, from.size(), to);
    EXPECT_FALSE(ParseAnswerLine(bad, "k1").has_value()) << bad;
  }
  // A part id with a tab cannot be a field: such an answer has no line.
  CachedAnswer tabbed = a;
  tabbed.parts[0].part_id = "a\tb";
  EXPECT_FALSE(AnswerLine("k1", "q", tabbed).has_value());
}

TEST(AnswerCacheTest, KeptAnswersSurviveAReopenUnderTheSameKeyOnly) {
  TempDir dir("answers");
  const std::string path = dir.path() + "/answers.tsv";
  {
    absl::StatusOr<std::unique_ptr<AnswerCache>> c = AnswerCache::Open(path, "key-a");
    ASSERT_TRUE(c.ok()) << c.status();
    EXPECT_EQ((*c)->loaded(), 0);
    EXPECT_FALSE((*c)->Find("q1").has_value());
    ASSERT_TRUE((*c)->Add("q1", TwoParts()).ok());
    ASSERT_TRUE((*c)->Add("q2", CachedAnswer{5.0, {}}).ok());
    ASSERT_TRUE((*c)->Find("q1").has_value());
  }
  // A line cut short at the end of the file (no newline) is dropped.
  {
    std::ofstream out(path, std::ios::app);
    out << "key-a\tq3\t1\t0";
  }
  {
    absl::StatusOr<std::unique_ptr<AnswerCache>> c = AnswerCache::Open(path, "key-a");
    ASSERT_TRUE(c.ok()) << c.status();
    EXPECT_EQ((*c)->loaded(), 2);
    const std::optional<CachedAnswer> q1 = (*c)->Find("q1");
    ASSERT_TRUE(q1.has_value());
    EXPECT_EQ(q1->parts.size(), 2u);
    EXPECT_EQ(q1->ms, 1234.5);
    EXPECT_FALSE((*c)->Find("q3").has_value());
    // An answer kept after the cut line starts a line of its own.
    ASSERT_TRUE((*c)->Add("q4", CachedAnswer{7.0, {}}).ok());
  }
  {
    absl::StatusOr<std::unique_ptr<AnswerCache>> c = AnswerCache::Open(path, "key-a");
    ASSERT_TRUE(c.ok()) << c.status();
    EXPECT_EQ((*c)->loaded(), 3);
    const std::optional<CachedAnswer> q4 = (*c)->Find("q4");
    ASSERT_TRUE(q4.has_value());
    EXPECT_EQ(q4->ms, 7.0);
  }
  absl::StatusOr<std::unique_ptr<AnswerCache>> other = AnswerCache::Open(path, "key-b");
  ASSERT_TRUE(other.ok()) << other.status();
  EXPECT_EQ((*other)->loaded(), 0);
  EXPECT_FALSE((*other)->Find("q1").has_value());
  // A folder that does not exist is named.
  absl::StatusOr<std::unique_ptr<AnswerCache>> missing =
      AnswerCache::Open(dir.path() + "/no/such/answers.tsv", "k");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("no/such/answers.tsv"), std::string::npos);
}

TEST(RealEvaluationTest, GeneratorsBelowNinetyPercentAreFalse) {
  const RigidTransform mirror_x = RigidTransform::Mirror(Vec3::UnitX(), Vec3::Zero());
  const RigidTransform mirror_y = RigidTransform::Mirror(Vec3::UnitY(), Vec3::Zero());
  const Detection d = DetectionOf({mirror_x, mirror_y});
  LabelRecord labels;
  labels.labels = Labels();
  labels.labels.schoenflies = "C_s";
  labels.labels.mirrors.push_back({Vec3::UnitX(), Vec3::Zero(), 1.0});
  labels.measured = {mirror_x, mirror_y};
  labels.coverages = {0.99, 0.62};  // the second is no symmetry of the surface
  RealModelRow row;
  ScoreSymmetry(labels, d, 1.0, {}, row);
  EXPECT_TRUE(row.labelled);
  EXPECT_EQ(row.label_group, "C_s");
  EXPECT_EQ(row.detected_group, "C_2v");
  EXPECT_FALSE(row.chiral);
  EXPECT_EQ(row.recall.found(), 1);
  ASSERT_EQ(row.claims.size(), 2u);
  EXPECT_EQ(row.FalseGenerators(0.9), 1);
  EXPECT_EQ(row.FalseClaims(0.9), 1);
  EXPECT_EQ(row.FalseGenerators(0.5), 0);

  RealEvaluation e;
  e.rows.push_back(row);
  const nlohmann::json j = RealEvaluationJson(e);
  EXPECT_EQ(j["schema"], "isodex.evaluate-real/1");
  EXPECT_EQ(j["totals"]["false_generators"], 1);
  EXPECT_EQ(j["totals"]["point_group_agreement"], 0.0);
  EXPECT_EQ(j["totals"]["label_recall"], 1.0);
}

// ------------------------------------------------------------- label records

TEST(RealStagesTest, LabelRecordsRoundTripAndAreCurrentOnlyForTheirInputs) {
  TempDir dir;
  LabelRecord r;
  r.sha256 = "abc";
  r.settings.target_points = 5000;
  r.labels = Labels();
  r.labels.schoenflies = "C_s";
  r.labels.mirrors.push_back({Vec3::UnitX(), Vec3(0.1, 0, 0), 0.999});
  const RigidTransform m = RigidTransform::Mirror(Vec3(1, 2, 3), Vec3(0.1, 0.2, 0.3));
  r.measured = {m};
  r.coverages = {0.97};
  r.label_ms = 12.5;
  absl::StatusOr<LabelRecord> back = ParseLabelRecordJson(LabelRecordJson(r));
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->labels.schoenflies, "C_s");
  EXPECT_EQ(back->settings.target_points, 5000);
  ASSERT_TRUE(RecordedCoverage(*back, m));
  EXPECT_DOUBLE_EQ(*RecordedCoverage(*back, m), 0.97);
  EXPECT_FALSE(RecordedCoverage(*back, RigidTransform()));
  EXPECT_FALSE(ParseLabelRecordJson("{}").ok());
  EXPECT_FALSE(ParseLabelRecordJson("not json").ok());

  LabelJob job{"model.step", "abc", dir / "labels/x.json", {m}};
  WriteFile(job.cache_path, LabelRecordJson(r));
  EXPECT_TRUE(CurrentLabelRecord(job, r.settings));
  LabelJob changed = job;
  changed.sha256 = "def";
  EXPECT_FALSE(CurrentLabelRecord(changed, r.settings));
  LabelSettings other = r.settings;
  other.labels.min_coverage = 0.9;
  EXPECT_FALSE(CurrentLabelRecord(job, other));
  LabelJob more = job;
  more.measure.push_back(RigidTransform::Translation(Vec3::UnitX()));
  EXPECT_FALSE(CurrentLabelRecord(more, r.settings));  // a claim not measured yet
}

}  // namespace
}  // namespace isodex

// Detection on the generated mechanical families (issue 9,
// eval/models/mechanical_parts.h): per family, the faces' continuous
// invariance read from the B-rep (revolution faces, prism faces), the
// continuous groups FindSymmetryGroups reports from them, and the
// whole-part point group of the full detection against the part's true
// group.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <string>
#include <vector>

#include "core/detect.h"
#include "core/occt/brep_model.h"
#include "eval/models/mechanical_parts.h"
#include "core/occt/sampler.h"
#include "core/part_symmetry.h"
#include "tests/util/sampled_shape.h"

namespace isodex {
namespace {

const std::vector<MechanicalPart>& Parts() {
  static const std::vector<MechanicalPart>* parts =
      new std::vector<MechanicalPart>(MakeMechanicalParts({}));
  return *parts;
}

const MechanicalPart& Part(const std::string& name) {
  for (const MechanicalPart& p : Parts())
    if (p.name == name) return p;
  ADD_FAILURE() << "no generated part " << name;
  return Parts().front();
}

struct Detected {
  ModelInfo info;
  Detection detection;
  PartSymmetry whole;
};

// The CLI's pipeline (default sampling and detection options); once per
// part.
Detected DetectOnce(const MechanicalPart& part) {
  Detected out;
  absl::StatusOr<testing::SampledShape> s = testing::SampleShape(part.shape, {}, part.name);
  EXPECT_TRUE(s.ok()) << s.status();
  if (!s.ok()) return out;
  out.info = s->model.info();
  absl::StatusOr<Detection> d = DetectSymmetries(s->net, out.info, DetectOptions{});
  EXPECT_TRUE(d.ok()) << d.status();
  if (!d.ok()) return out;
  out.detection = *std::move(d);
  out.whole = WholePartSymmetry(out.detection.symmetries, out.detection.groups,
                                out.info.diagonal);
  std::map<std::string, int> types;
  for (const SymmetryGroup& g : out.detection.groups) ++types[std::string(GroupTypeName(g.type))];
  std::string summary;
  for (const auto& [t, n] : types) summary += " " + t + "=" + std::to_string(n);
  std::cout << part.name << ": " << out.detection.symmetries.size() << " symmetries,"
            << summary << ", whole " << out.whole.schoenflies << " (true "
            << part.truth.schoenflies << "), " << out.detection.timings.pair_ms +
                   out.detection.timings.cluster_ms + out.detection.timings.validate_ms
            << " ms after sampling, cov " << out.whole.coverage << "\n";
  return out;
}

const Detected& Detect(const MechanicalPart& part) {
  static std::map<std::string, Detected>* cache = new std::map<std::string, Detected>();
  auto it = cache->find(part.name);
  if (it == cache->end()) it = cache->emplace(part.name, DetectOnce(part)).first;
  return it->second;
}

// The true continuous or principal axis of a part (its first axis).
const TrueAxis& PrincipalAxis(const MechanicalPart& part) {
  EXPECT_FALSE(part.truth.axes.empty()) << part.name;
  return part.truth.axes.front();
}

bool OnAxis(const SymmetryGroup& g, const TrueAxis& a, double diagonal) {
  return std::abs(g.axis_direction.normalized().dot(a.direction.normalized())) > 0.9999 &&
         (g.axis_point - a.point).cross(a.direction.normalized()).norm() < 1e-4 * diagonal;
}

TEST(MechanicalFacesTest, InvarianceOfFacesPerFamily) {
  // Exact B-rep facts, no sampling: which faces are revolution faces and
  // prism faces, and the continuous groups of faces alone.
  for (const char* name : {"washer", "shaft-stepped", "flange-n6", "plate-grid-3x2",
                           "box-fillet-vertical", "hexnut-plain", "gear-z12",
                           "bracket-equal", "extrusion-tee"}) {
    SCOPED_TRACE(name);
    const MechanicalPart& part = Part(name);
    absl::StatusOr<BrepModel> model = BrepModel::FromShape(part.shape, part.name);
    ASSERT_TRUE(model.ok()) << model.status();
    const ModelInfo& info = model->info();
    const std::vector<SymmetryGroup> groups = FindSymmetryGroups({}, info);
    const std::string family = part.family;
    std::vector<const SymmetryGroup*> revolutions, extrusions;
    for (const SymmetryGroup& g : groups) {
      EXPECT_TRUE(g.members.empty());
      EXPECT_FALSE(g.faces.empty());
      (g.type == GroupType::kRevolution ? revolutions : extrusions).push_back(&g);
    }
    if (family == "revolution") {
      // Every face is a revolution face about the true continuous axis.
      ASSERT_EQ(revolutions.size(), 1u);
      EXPECT_TRUE(OnAxis(*revolutions[0], PrincipalAxis(part), info.diagonal));
      EXPECT_EQ(revolutions[0]->faces.size(), info.faces.size());
      EXPECT_NEAR(revolutions[0]->coverage, 1.0, 1e-9);
    } else if (family == "flange") {
      // The bore and rim about the axis (the annuli carry the bolt holes:
      // no revolution faces), and one group per bolt hole.
      ASSERT_EQ(revolutions.size(), 7u);
      EXPECT_TRUE(OnAxis(*revolutions[0], PrincipalAxis(part), info.diagonal) ||
                  std::any_of(revolutions.begin(), revolutions.end(), [&](const SymmetryGroup* g) {
                    return OnAxis(*g, PrincipalAxis(part), info.diagonal);
                  }));
      for (const SymmetryGroup* g : revolutions) EXPECT_LT(g->coverage, 0.9);
    } else if (family == "plate") {
      // One revolution per hole; an extrusion along the plate normal (the
      // holes and the four sides).
      EXPECT_EQ(revolutions.size(), 6u);
      ASSERT_EQ(extrusions.size(), 1u);
      EXPECT_EQ(extrusions[0]->faces.size(), 6u + 4u);
    } else if (family == "box") {
      // Four vertical fillets: an extrusion along them (fillets and
      // sides); a quarter cylinder is no revolution face.
      EXPECT_TRUE(revolutions.empty());
      ASSERT_EQ(extrusions.size(), 1u);
      EXPECT_EQ(extrusions[0]->faces.size(), 8u);
    } else if (family == "nut") {
      // The bore only (the flats and the end faces with the bore are no
      // invariant faces: the ends are hexagons).
      ASSERT_EQ(revolutions.size(), 1u);
      EXPECT_TRUE(OnAxis(*revolutions[0], PrincipalAxis(part), info.diagonal));
      EXPECT_LT(revolutions[0]->coverage, 0.5);
    } else {
      // Gears, brackets and extrusions of planes: no continuous group of
      // faces beyond a bore.
      for (const SymmetryGroup* g : revolutions) EXPECT_LT(g->coverage, 0.5);
    }
  }
}

// The whole-part group of the detection is the part's true group: the
// Schoenflies symbol, the order and direction of the principal axis, the
// mirror plane of a C_s part.
void ExpectTrueGroup(const std::string& name) {
  SCOPED_TRACE(name);
  const MechanicalPart& part = Part(name);
  const Detected& d = Detect(part);
  const MechanicalTruth& truth = part.truth;
  EXPECT_EQ(d.whole.schoenflies, truth.schoenflies);
  if (truth.schoenflies == "C_1") {
    EXPECT_EQ(d.whole.order, 1);
    EXPECT_TRUE(d.whole.generators.empty());
    return;
  }
  EXPECT_GE(d.whole.coverage, 0.985);
  if (truth.schoenflies == "C_s") {
    ASSERT_EQ(d.whole.generators.size(), 1u);
    ASSERT_EQ(truth.mirrors.size(), 1u);
    const Symmetry& m = d.detection.symmetries[d.whole.generators[0]];
    ASSERT_EQ(m.params.cls, IsometryClass::kReflection);
    EXPECT_GT(std::abs(m.params.plane_normal.normalized().dot(truth.mirrors[0].normal)), 0.999);
    EXPECT_LT(std::abs((m.params.plane_point - truth.mirrors[0].point).dot(truth.mirrors[0].normal)),
              1e-3 * part.diagonal);
    return;
  }
  const TrueAxis& axis = PrincipalAxis(part);
  EXPECT_EQ(d.whole.order, axis.order);
  EXPECT_GT(std::abs(d.whole.axis_direction.dot(axis.direction.normalized())), 0.999);
  EXPECT_LT((d.whole.axis_point - axis.point).cross(axis.direction.normalized()).norm(),
            1e-3 * part.diagonal);
}

TEST(MechanicalDetectTest, FlangeWithSixBoltHolesIsD6hBesideItsRevolution) {
  ExpectTrueGroup("flange-n6");
  // The round faces about the axis are a revolution group of their own,
  // not the part's, and the bolt holes' C_6 is reported apart from it.
  const MechanicalPart& part = Part("flange-n6");
  const Detected& d = Detect(part);
  bool revolution = false, order6 = false;
  for (const SymmetryGroup& g : d.detection.groups) {
    if (!OnAxis(g, PrincipalAxis(part), part.diagonal) &&
        !(g.type != GroupType::kRevolution &&
          std::abs(g.axis_direction.dot(PrincipalAxis(part).direction)) > 0.999))
      continue;
    if (g.type == GroupType::kRevolution) {
      revolution = true;
      EXPECT_FALSE(g.faces.empty());
      EXPECT_LT(g.coverage, 0.9);
    }
    if ((g.type == GroupType::kCyclic || g.type == GroupType::kDihedral) && g.order == 6)
      order6 = true;
  }
  EXPECT_TRUE(revolution);
  EXPECT_TRUE(order6);
}

// One generated part per family and its true group.
struct FamilyCase {
  const char* test_name;
  const char* part;
};

void PrintTo(const FamilyCase& c, std::ostream* os) { *os << c.part; }

class MechanicalTrueGroupTest : public ::testing::TestWithParam<FamilyCase> {};

TEST_P(MechanicalTrueGroupTest, WholePartGroupIsTheTrueGroup) { ExpectTrueGroup(GetParam().part); }

INSTANTIATE_TEST_SUITE_P(
    MechanicalDetectTest, MechanicalTrueGroupTest,
    ::testing::Values(FamilyCase{"PlateWithHoleGrid", "plate-grid-3x2"},
                      FamilyCase{"GearWithEightTeeth", "gear-z8"},
                      FamilyCase{"UnequalLBracketHasOneMirror", "bracket-unequal"},
                      FamilyCase{"BoxWithOneFilletHasOneMirror", "box-fillet-one"},
                      FamilyCase{"HexNutChamferedOnTopIsC6v", "hexnut-chamfer-top"},
                      FamilyCase{"AsymmetricExtrusionHasItsMidPlane", "extrusion-asym"},
                      FamilyCase{"WasherIsDinfh", "washer"},
                      FamilyCase{"SteppedShaftIsCinfv", "shaft-stepped"},
                      FamilyCase{"BlockWithOffCentreHolesIsC1", "negative-box-holes"}),
    [](const ::testing::TestParamInfo<FamilyCase>& info) {
      return std::string(info.param.test_name);
    });

}  // namespace
}  // namespace isodex

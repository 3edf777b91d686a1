// What the overview of a report leads with and draws (issue 19): the
// symmetry elements cut to the part's box, the point group in words, the
// ranking of groups and symmetries by coverage with the default limits and
// the rest collapsed by type, on a made-up detection with known coverages
// and on real models (OCCT samples and the corpus): the lead is the part's
// point group, at most 8 items covering >= 10% are drawn, and every plane
// drawn lies in the part's box.
#include <gtest/gtest.h>

#include <filesystem>
#include <set>

#include "absl/strings/match.h"
#include "core/part_symmetry.h"
#include "tools/picture_input.h"
#include "tools/report_overview.h"
#include "tools/report_scene.h"
#include "tools/scene_elements.h"

namespace isodex {
namespace {

namespace fs = std::filesystem;
using cli::ItemState;
using cli::SceneElement;

Box3 Cube(double size) {
  Box3 b;
  b.Add(Vec3::Zero());
  b.Add(Vec3::Constant(size));
  return b;
}

bool InBox(const Vec3& p, const Box3& b, double margin) {
  return (p.array() >= b.min.array() - margin).all() && (p.array() <= b.max.array() + margin).all();
}

TEST(SceneElementsTest, PlaneIsCutToThePartsBox) {
  const Box3 box = Cube(100);
  const double margin = cli::kPlaneMargin * box.Diagonal();
  // x = 50: the square cross-section of the grown box.
  const SceneElement square = cli::PlaneInBox(box, Vec3(50, 0, 0), Vec3::UnitX(), "mirror");
  ASSERT_EQ(square.corners.size(), 4u);
  EXPECT_EQ(square.label, "mirror");
  for (const Vec3& c : square.corners) {
    EXPECT_NEAR(c.x(), 50, 1e-9);
    EXPECT_NEAR(std::abs(c.y() - 50), 50 + margin, 1e-9);
    EXPECT_NEAR(std::abs(c.z() - 50), 50 + margin, 1e-9);
  }
  // Through the centre, normal (1, 1, 1): the regular hexagon, in order
  // (consecutive corners one side apart).
  const SceneElement hexagon = cli::PlaneInBox(box, Vec3::Constant(50), Vec3(1, 1, 1));
  ASSERT_EQ(hexagon.corners.size(), 6u);
  const double side = (hexagon.corners[0] - hexagon.corners[1]).norm();
  for (size_t i = 0; i < 6; ++i) {
    const Vec3& c = hexagon.corners[i];
    EXPECT_TRUE(InBox(c, box, margin + 1e-9)) << c.transpose();
    EXPECT_NEAR(c.sum(), 150, 1e-9);
    EXPECT_NEAR((c - hexagon.corners[(i + 1) % 6]).norm(), side, 1e-9);
  }
  // A plane that misses the box draws nothing.
  EXPECT_TRUE(cli::PlaneInBox(box, Vec3(500, 0, 0), Vec3::UnitX()).corners.empty());
}

TEST(SceneElementsTest, AxisIsCutToTheGrownBox) {
  const Box3 box = Cube(100);
  const double margin = cli::kAxisMargin * box.Diagonal();
  const SceneElement z = cli::AxisLine(box, Vec3(50, 50, 0), Vec3::UnitZ(), "C4");
  EXPECT_EQ(z.label, "C4");
  EXPECT_TRUE(z.from.isApprox(Vec3(50, 50, -margin), 1e-9)) << z.from.transpose();
  EXPECT_TRUE(z.to.isApprox(Vec3(50, 50, 100 + margin), 1e-9)) << z.to.transpose();
  // Oblique, off-centre: both ends on the grown box.
  const SceneElement oblique = cli::AxisLine(box, Vec3(10, 20, 30), Vec3(1, 2, 0.5), "");
  for (const Vec3& p : {oblique.from, oblique.to}) {
    EXPECT_TRUE(InBox(p, box, margin + 1e-9)) << p.transpose();
    EXPECT_FALSE(InBox(p, box, margin - 1e-6)) << p.transpose();
  }
  // Far from the part: a segment beside it, as long as the box along it.
  const SceneElement far = cli::AxisLine(box, Vec3(500, 0, 0), Vec3::UnitZ(), "");
  EXPECT_NEAR((far.to - far.from).norm(), 130, 1e-9);
}

TEST(SceneElementsTest, SameElementIsTheSamePlaneAxisOrArrow) {
  const Box3 box = Cube(100);
  const SceneElement a = cli::PlaneInBox(box, Vec3(50, 0, 0), Vec3::UnitX());
  EXPECT_TRUE(cli::SameElement(a, cli::PlaneInBox(box, Vec3(50.5, 3, 0), Vec3(-1, 0, 0.01)), 1, 2));
  EXPECT_FALSE(cli::SameElement(a, cli::PlaneInBox(box, Vec3(55, 0, 0), Vec3::UnitX()), 1, 2));
  EXPECT_FALSE(cli::SameElement(a, cli::PlaneInBox(box, Vec3(50, 50, 50), Vec3::UnitY()), 1, 2));
  const SceneElement axis = cli::AxisLine(box, Vec3(50, 50, 0), Vec3::UnitZ(), "C4");
  EXPECT_TRUE(cli::SameElement(axis, cli::AxisLine(box, Vec3(50.5, 50, 7), -Vec3::UnitZ(), ""), 1, 2));
  EXPECT_FALSE(cli::SameElement(axis, cli::AxisLine(box, Vec3(60, 50, 0), Vec3::UnitZ(), ""), 1, 2));
  EXPECT_FALSE(cli::SameElement(axis, a, 1, 2));
  EXPECT_TRUE(cli::SameElement(cli::Arrow(Vec3::Zero(), Vec3(5, 0, 0)),
                               cli::Arrow(Vec3(0.1, 0, 0), Vec3(5, 0.1, 0)), 1, 2));
  EXPECT_FALSE(cli::SameElement(cli::Arrow(Vec3::Zero(), Vec3(5, 0, 0)),
                                cli::Arrow(Vec3(0, 20, 0), Vec3(5, 20, 0)), 1, 2));
}

TEST(ReportOverviewTest, PointGroupsInWords) {
  EXPECT_EQ(cli::PointGroupWords("C_s"), "one mirror plane");
  EXPECT_EQ(cli::PointGroupWords("C_1"), "no symmetry of the whole part");
  EXPECT_EQ(cli::PointGroupWords("C_i"), "a centre of inversion");
  EXPECT_EQ(cli::PointGroupWords("C_2"), "one 2-fold axis (a half-turn)");
  EXPECT_EQ(cli::PointGroupWords("C_4"), "one 4-fold axis");
  EXPECT_EQ(cli::PointGroupWords("C_2v"), "a 2-fold axis and 2 mirror planes through it");
  EXPECT_EQ(cli::PointGroupWords("C_6h"), "a 6-fold axis and a mirror plane across it");
  EXPECT_EQ(cli::PointGroupWords("S_4"), "a 4-fold rotoreflection axis");
  EXPECT_EQ(cli::PointGroupWords("D_3"), "a 3-fold axis and 3 half-turn axes across it");
  EXPECT_EQ(cli::PointGroupWords("D_6h"),
            "a 6-fold axis, 6 half-turn axes across it and 7 mirror planes");
  EXPECT_EQ(cli::PointGroupWords("D_2d"),
            "a 2-fold axis, 2 half-turn axes across it and 2 mirror planes between them");
  EXPECT_EQ(cli::PointGroupWords("C_inf_v"), "an axis of revolution, every plane through it a mirror");
  EXPECT_EQ(cli::PointGroupWords("D_inf_h"),
            "an axis of revolution, every plane through it and the one across it a mirror");
  EXPECT_EQ(cli::PointGroupWords("O_h"), "the symmetries of a cube");
  EXPECT_EQ(cli::PointGroupWords("X_9"), "X_9");  // unknown: the name itself
}

// A made-up part of 40 faces in a 100 mm cube: a whole-part mirror in
// x = 50, 12 translations covering 0.50, 0.47, ... 0.17 (one of them on
// the same arrow as the largest), and 9 extrusion groups of one small face
// each.
struct MadeUpPart {
  ModelInfo info;
  Detection detection;
  ModelMesh mesh;
};

MadeUpPart MakeUpPart() {
  MadeUpPart p;
  p.info.bbox = Cube(100);
  p.info.diagonal = p.info.bbox.Diagonal();
  p.info.centroid = Vec3::Constant(50);
  p.info.faces.resize(40);
  p.mesh.faces.resize(40);
  std::vector<int32_t> all(40);
  for (int i = 0; i < 40; ++i) all[i] = i;
  Symmetry mirror;
  mirror.id = 0;
  mirror.params.cls = IsometryClass::kReflection;
  mirror.params.plane_point = Vec3(50, 50, 50);
  mirror.params.plane_normal = Vec3::UnitX();
  mirror.transform = RigidTransform::Mirror(Vec3::UnitX(), Vec3(50, 50, 50));
  mirror.patch_a.faces = mirror.patch_b.faces = all;
  mirror.coverage = 1.0;
  p.detection.symmetries.push_back(mirror);
  for (int k = 0; k < 12; ++k) {
    Symmetry t;
    t.id = 1 + k;
    t.params.cls = IsometryClass::kTranslation;
    // The last one repeats the first one's vector: the same arrow.
    t.params.translation = Vec3(0, 0, k == 11 ? 10.0 : 10.0 + 5 * k);
    t.transform = RigidTransform::Translation(t.params.translation);
    t.patch_a.faces = {2 * k};
    t.patch_b.faces = {2 * k + 1};
    t.coverage = 0.50 - 0.03 * k;
    p.detection.symmetries.push_back(t);
  }
  for (int k = 0; k < 9; ++k) {
    SymmetryGroup g;
    g.type = GroupType::kExtrusion;
    g.order = 0;
    g.axis_direction = Vec3::UnitY();
    g.faces = {30 + k};
    g.coverage = 0.01;
    p.detection.groups.push_back(g);
  }
  return p;
}

TEST(ReportOverviewTest, LeadsWithThePartThenRanksLimitsAndCollapses) {
  const MadeUpPart part = MakeUpPart();
  const cli::ReportScene scene = cli::BuildScene(part.info, part.detection, part.mesh);
  const cli::Overview& o = scene.overview;
  // The lead: the whole part's mirror, in words, its plane drawn in x = 50.
  EXPECT_EQ(o.lead.schoenflies, "C_s");
  EXPECT_EQ(o.lead.words, "one mirror plane");
  EXPECT_EQ(o.lead.generators, std::vector<int32_t>{0});
  ASSERT_EQ(o.lead.elements.size(), 1u);
  EXPECT_EQ(o.lead.elements[0].label, "mirror");
  for (const Vec3& c : o.lead.elements[0].corners) EXPECT_NEAR(c.x(), 50, 1e-9);
  // Drawn: the 8 largest translations by coverage (the repeated arrow is
  // left out), ranked 1..8.
  ASSERT_EQ(o.shown.size(), 8u);
  double previous = 2;
  for (size_t r = 0; r < o.shown.size(); ++r) {
    const cli::OverviewItem& item = o.items[o.shown[r]];
    EXPECT_EQ(item.state, ItemState::kShown);
    EXPECT_EQ(item.rank, static_cast<int32_t>(r + 1));
    EXPECT_EQ(item.type, "translation");
    EXPECT_GE(item.coverage, 0.10);
    EXPECT_LE(item.coverage, previous);
    previous = item.coverage;
    EXPECT_EQ(item.palette, static_cast<int32_t>(r + 1));
  }
  EXPECT_EQ(o.items[o.shown[0]].key, "s1");
  EXPECT_EQ(o.items[o.shown[7]].key, "s8");
  // The rest, collapsed by type.
  ASSERT_EQ(o.collapsed.size(), 2u);
  EXPECT_EQ(o.collapsed[0].text, "4 translations");
  EXPECT_EQ(o.collapsed[0].detail, "1 on an element already drawn, 3 past the first 8 drawn");
  EXPECT_EQ(o.collapsed[1].text, "9 extrusion groups");
  EXPECT_EQ(o.collapsed[1].detail, "each under 10% of the area");
  int in_lead = 0;
  for (const cli::OverviewItem& item : o.items) in_lead += item.state == ItemState::kInLead;
  EXPECT_EQ(in_lead, 1);  // the mirror, ungrouped
  EXPECT_EQ(o.items.size(), 1u + 12u + 9u);
  // The faces: the mirror's halves first (its generator), so every face is
  // in the lead's colours.
  cli::Rgb a, b, both;
  cli::PaletteColors(0, &a, &b, &both);
  for (const cli::Rgb& c : scene.face_colors) EXPECT_TRUE(c == a || c == b || c == both);

  // The options: a higher floor, a lower limit, everything.
  cli::OverviewOptions higher;
  higher.min_coverage = 0.4;
  EXPECT_EQ(cli::BuildScene(part.info, part.detection, part.mesh, higher).overview.shown.size(), 4u);
  cli::OverviewOptions fewer;
  fewer.max_shown = 3;
  EXPECT_EQ(cli::BuildScene(part.info, part.detection, part.mesh, fewer).overview.shown.size(), 3u);
  cli::OverviewOptions all;
  all.show_all = true;
  EXPECT_EQ(cli::BuildScene(part.info, part.detection, part.mesh, all).overview.shown.size(), 21u);
}

// Real models: OCCT samples, and corpus models when the corpus is there.
std::vector<std::string> RealModels() {
  std::vector<std::string> models = {"/usr/share/opencascade/data/occ/bottle.brep",
                                     "/usr/share/opencascade/data/occ/Pump_Nut.brep",
                                     "/usr/share/opencascade/data/occ/MODERN_Table_1.brep"};
  const std::string corpus = ISODEX_SOURCE_DIR "/../shared/corpus";
  for (const char* name : {"ocpviewer-profile-4040.step", "pythonocc-io1-ug-214-flange.stp"})
    if (fs::exists(corpus + "/" + name)) models.push_back(corpus + "/" + name);
  return models;
}

cli::PictureOptions Coarse() {
  cli::PictureOptions o;
  o.sampling.target_points = 6000;
  o.sampling.pairing_samples = 1200;
  o.sampling.seed = 3;
  o.detect.seed = 3;
  return o;
}

TEST(ReportOverviewTest, RealModelsLeadWithTheirPointGroupAndDrawAtMostEight) {
  for (const std::string& path : RealModels()) {
    SCOPED_TRACE(path);
    absl::StatusOr<cli::Picture> p = cli::LoadModelPicture(path, Coarse());
    ASSERT_TRUE(p.ok()) << p.status();
    const cli::Overview& o = p->scene.overview;
    const PartSymmetry whole =
        WholePartSymmetry(p->detection.symmetries, p->detection.groups, p->info.diagonal);
    EXPECT_EQ(o.lead.schoenflies, whole.schoenflies);
    EXPECT_EQ(o.lead.generators, whole.generators);
    EXPECT_FALSE(o.lead.words.empty());
    EXPECT_EQ(o.lead.elements.empty(), whole.schoenflies == "C_1");
    std::cout << path << ": " << whole.schoenflies << " (" << o.lead.words << "), "
              << p->detection.symmetries.size() << " symmetries, " << p->detection.groups.size()
              << " groups, " << o.items.size() << " items, " << o.shown.size() << " drawn, "
              << o.collapsed.size() << " kinds collapsed\n";
    EXPECT_LE(o.shown.size(), 8u);
    std::set<int32_t> listed;
    for (const cli::CollapsedKind& k : o.collapsed) {
      EXPECT_TRUE(absl::StartsWith(k.text, std::to_string(k.items.size()) + " ")) << k.text;
      for (int32_t i : k.items) {
        EXPECT_TRUE(listed.insert(i).second);
        EXPECT_EQ(o.items[i].type, k.type);
      }
    }
    // Every item is drawn, in the lead, or listed collapsed; those drawn
    // cover >= 10% and every other item covering that much has a reason.
    for (size_t i = 0; i < o.items.size(); ++i) {
      const cli::OverviewItem& item = o.items[i];
      const bool shown = item.state == ItemState::kShown;
      EXPECT_EQ(shown, std::count(o.shown.begin(), o.shown.end(), static_cast<int32_t>(i)) == 1);
      if (shown) {
        EXPECT_GE(item.coverage, 0.10) << item.key;
      } else if (item.state != ItemState::kInLead) {
        EXPECT_TRUE(listed.count(i)) << item.key;
      }
      if (o.shown.size() < 8 && item.coverage >= 0.10) {
        EXPECT_NE(item.state, ItemState::kBeyondLimit) << item.key;
      }
    }
    // Planes drawn (the lead's and the drawn items') lie in the part's box.
    const double margin = cli::kPlaneMargin * p->info.bbox.Diagonal() + 1e-6;
    std::vector<const SceneElement*> drawn;
    for (const SceneElement& e : o.lead.elements) drawn.push_back(&e);
    for (int32_t k : o.shown)
      for (const SceneElement& e : o.items[k].elements) drawn.push_back(&e);
    for (const SceneElement* e : drawn)
      for (const Vec3& c : e->corners) EXPECT_TRUE(InBox(c, p->info.bbox, margin)) << c.transpose();
  }
}

}  // namespace
}  // namespace isodex

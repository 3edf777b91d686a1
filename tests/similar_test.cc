// Inter-model similarity (query/similar_search.h, core/model_match.h) on
// generated parts with known relations (eval/models/part_families.h): a
// moved copy gives back its motion and full coverage both ways, a mirror
// copy an indirect isometry with its plane, a face-subset query the part
// that contains the patch with the matching faces, a --file query leaves
// the store unchanged, bad queries get clear errors. Parts are sampled
// coarsely to keep the suite fast.
#include <gtest/gtest.h>

#include <chrono>

#include <BRepPrimAPI_MakeCylinder.hxx>
#include <BRepTools.hxx>
#include <gp_Ax2.hxx>

#include <limits>
#include <random>
#include <string>
#include <vector>

#include "absl/strings/match.h"
#include "core/descriptors.h"
#include "core/model_match.h"
#include "eval/models/part_families.h"
#include "eval/models/shapes.h"
#include "query/net_cache.h"
#include "query/similar_search.h"
#include "query/verification.h"
#include "storage/sqlite_store.h"
#include "tests/util/cli_process.h"
#include "tests/util/files.h"
#include "tests/util/sampled_shape.h"

namespace isodex {
namespace {

using testing::CliResult;
using testing::ReadAll;
using testing::RunCli;
using testing::TempDir;

// A record as the indexer makes it, without the (here unneeded) detection,
// sampled coarsely.
PartRecord SampledRecord(const TopoDS_Shape& shape, const std::string& id, int32_t points = 3000) {
  absl::StatusOr<PartRecord> r =
      testing::RecordOfShape(shape, id, testing::WithTargetPoints(points, 1000));
  EXPECT_TRUE(r.ok()) << r.status();
  return r.ok() ? *std::move(r) : PartRecord();
}

FamilyPartParams BaseParams() {
  FamilyPartParams p;
  p.dx = 60;
  p.dy = 40;
  p.dz = 10;
  p.fillet = 4;
  p.holes = {{20, 20, 4}, {45, 15, 3}};
  p.cap_x0 = 6;
  p.cap_y0 = 5;
  p.cap_x = 40;
  p.cap_y = 28;
  p.cap_amplitude = 7;
  p.cap_seed = 11;
  return p;
}

double Discrepancy(const RigidTransform& a, const RigidTransform& b, const Box3& box) {
  double worst = 0.0;
  for (int k = 0; k < 8; ++k) {
    const Vec3 x((k & 1) ? box.max.x() : box.min.x(), (k & 2) ? box.max.y() : box.min.y(),
                 (k & 4) ? box.max.z() : box.min.z());
    worst = std::max(worst, (a.Apply(x) - b.Apply(x)).norm());
  }
  return worst;
}

class SimilarTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    base_ = new PartRecord(SampledRecord(BuildFamilyPart(BaseParams()), "base"));
    motion_ = new RigidTransform(RigidTransform::Translation(Vec3(120, -35, 60))
                                     .Compose(RigidTransform::Rotation(Vec3(0.3, -0.5, 0.8), 1.1)));
    moved_ = new PartRecord(
        SampledRecord(shapes::Transformed(BuildFamilyPart(BaseParams()), *motion_), "moved"));
  }
  static void TearDownTestSuite() {
    delete base_;
    delete moved_;
    delete motion_;
  }
  // A new store at `db` holding base_ and moved_ (null on failure, which
  // the test has already been told of).
  static std::unique_ptr<SqliteStore> BaseAndMovedStore(const std::string& db) {
    absl::StatusOr<std::unique_ptr<SqliteStore>> store = SqliteStore::Open(db);
    EXPECT_TRUE(store.ok()) << store.status();
    if (!store.ok()) return nullptr;
    for (const PartRecord* r : {base_, moved_}) {
      absl::Status put = (*store)->Put(*r);
      EXPECT_TRUE(put.ok()) << put;
      if (!put.ok()) return nullptr;
    }
    return *std::move(store);
  }
  static PartRecord* base_;
  static PartRecord* moved_;
  static RigidTransform* motion_;
};
PartRecord* SimilarTest::base_ = nullptr;
PartRecord* SimilarTest::moved_ = nullptr;
RigidTransform* SimilarTest::motion_ = nullptr;

TEST_F(SimilarTest, DescriptorsArePoseInvariant) {
  ASSERT_EQ(base_->descriptors.global.size(), static_cast<size_t>(kGlobalDescriptorDims));
  double d2 = 0.0;
  for (int k = 0; k < kGlobalDescriptorDims; ++k) {
    const double d = base_->descriptors.global[k] - moved_->descriptors.global[k];
    d2 += d * d;
  }
  EXPECT_LT(std::sqrt(d2), 0.02);
  // A different part is far.
  FamilyPartParams other = BaseParams();
  other.dx = 90;
  other.holes.clear();
  const PartRecord o = SampledRecord(BuildFamilyPart(other), "other", 1500);
  double e2 = 0.0;
  for (int k = 0; k < kGlobalDescriptorDims; ++k) {
    const double d = base_->descriptors.global[k] - o.descriptors.global[k];
    e2 += d * d;
  }
  EXPECT_GT(std::sqrt(e2), 5 * std::sqrt(d2));
}

TEST_F(SimilarTest, MovedCopyRecoversTheMotion) {
  absl::StatusOr<std::optional<SimilarResult>> r =
      VerifyCandidate(*base_, {}, *moved_, MirroredMode::kInclude);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_TRUE(r->has_value());
  const SimilarResult& m = **r;
  EXPECT_FALSE(m.mirrored);
  EXPECT_FALSE(IsIndirect(m.cls));
  EXPECT_NE(m.cls, IsometryClass::kIdentity);
  EXPECT_LE(Discrepancy(m.transform, *motion_, base_->model.bbox), 1e-3 * base_->model.diagonal);
  EXPECT_GT(m.coverage_query, 0.95);
  EXPECT_GT(m.coverage_candidate, 0.95);
  EXPECT_LT(m.rms_deviation, 1e-2 * base_->detection.spacing + 1e-3);
  EXPECT_GT(m.score, 0.9);
  // Every face maps onto one face.
  EXPECT_GE(m.matches.size(), base_->model.faces.size() / 2);
}

// Verification nets are thinned to about SimilarOptions::max_verify_points
// plus the per-face floor: the area is kept, every face keeps
// min(kThinnedFacePoints, its points), the spacing grows with the disk
// thinning, and a moved copy verified at that size still recovers the
// motion with full coverage, with --mirrored exclude too (the direct
// motion itself validates).
TEST_F(SimilarTest, ThinnedNetsKeepAreaFacesAndTheMotion) {
  const SampleNet full = NetFromRecord(*base_, {}, 0);
  const SampleNet thin = ThinnedNetFromRecord(*base_, {}, 0, 1200);
  ASSERT_GT(full.size(), 2000);
  int32_t floor = 0;
  for (size_t f = 0; f < full.face_count.size(); ++f)
    floor += std::min(full.face_count[f], kThinnedFacePoints);
  EXPECT_LE(thin.size(), 1320 + floor);
  EXPECT_GE(thin.size(), 700);
  double full_area = 0.0, thin_area = 0.0;
  for (const SamplePoint& p : full.points) full_area += p.area;
  for (const SamplePoint& p : thin.points) thin_area += p.area;
  EXPECT_NEAR(thin_area, full_area, 1e-6 * full_area);
  for (size_t f = 0; f < full.face_count.size(); ++f)
    EXPECT_GE(thin.face_count[f], std::min(full.face_count[f], kThinnedFacePoints))
        << "face " << f;
  // The spacing is the disk pass's: between what all the kept points and
  // what those beyond the floor would give.
  const double ratio = thin.spacing / full.spacing;
  EXPECT_GE(ratio, std::sqrt(static_cast<double>(full.size()) / thin.size()) - 1e-9);
  EXPECT_LE(ratio, std::sqrt(static_cast<double>(full.size()) / std::max(1, thin.size() - floor)) +
                       1e-9);
  // The same seed gives the same net.
  EXPECT_EQ(ThinnedNetFromRecord(*base_, {}, 0, 1200).size(), thin.size());
  SimilarOptions options;
  options.max_verify_points = 1200;
  for (MirroredMode mode : {MirroredMode::kInclude, MirroredMode::kExclude}) {
    absl::StatusOr<std::optional<SimilarResult>> r =
        VerifyCandidate(*base_, {}, *moved_, mode, options);
    ASSERT_TRUE(r.ok()) << r.status();
    ASSERT_TRUE(r->has_value());
    EXPECT_FALSE((*r)->mirrored);
    EXPECT_LE(Discrepancy((*r)->transform, *motion_, base_->model.bbox),
              1e-3 * base_->model.diagonal);
    EXPECT_GT((*r)->coverage_query, 0.95);
    EXPECT_GT((*r)->coverage_candidate, 0.95);
  }
}

// A part of one large face and many small ones (a long pin header's pins
// and chamfers) thinned to 3,000 points: the disk pass leaves the small
// faces one or two points each, and the floor tops each up to
// kThinnedFacePoints, so each still fixes a frame; the stored net is then
// taken as it is (thinning it again keeps every point), and areas stay.
TEST(ThinningTest, SmallFacesKeepTheFloor) {
  PartRecord r;
  r.part_id = "many-faces";
  SampleNet net;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  auto add_face = [&](int32_t face, double x0, double size, int count) {
    FaceInfo fi;
    fi.index = face;
    fi.surface = SurfaceType::kPlane;
    fi.area = size * size;
    r.model.faces.push_back(fi);
    r.model.area += fi.area;
    for (int k = 0; k < count; ++k) {
      SamplePoint p;
      p.position = Vec3(x0 + size * u(rng), size * u(rng), 0.0);
      p.normal = Vec3::UnitZ();
      p.t1 = Vec3::UnitX();
      p.t2 = Vec3::UnitY();
      p.umbilic = true;
      p.face = face;
      r.model.bbox.Add(p.position);
      net.points.push_back(p);
    }
  };
  add_face(0, 0.0, 100.0, 20000);
  for (int32_t f = 1; f <= 400; ++f) add_face(f, 100.0 + 2.0 * f, 1.0, 20);
  add_face(401, -10.0, 1.0, 3);  // fewer points than the floor: all kept
  r.model.diagonal = r.model.bbox.Diagonal();
  r.detection.spacing = 0.5;
  r.signatures = SignaturesFromNet(net);

  const SampleNet thin = ThinnedNetFromRecord(r, {}, 0, 3000);
  ASSERT_EQ(thin.face_count.size(), 402u);
  for (int32_t f = 1; f <= 400; ++f) ASSERT_EQ(thin.face_count[f], kThinnedFacePoints) << f;
  EXPECT_EQ(thin.face_count[401], 3);
  EXPECT_GE(thin.face_count[0], 2000);
  EXPECT_LE(thin.size(), 3300 + 400 * kThinnedFacePoints + 3);
  double area = 0.0;
  for (const SamplePoint& p : thin.points) area += p.area;
  EXPECT_NEAR(area, r.model.area, 1e-6 * r.model.area);
  // The spacing is that of the large face's disk packing, not of the
  // floor's extra points.
  EXPECT_GT(thin.spacing, 1.0);

  PartRecord stored = r;
  ThinRecordSignatures(&stored, 3000);
  EXPECT_EQ(ThinnedNetFromRecord(stored, {}, 0, 3000).size(), thin.size());
  EXPECT_NEAR(ThinnedNetFromRecord(stored, {}, 0, 3000).spacing, thin.spacing, 1e-9);
}

std::vector<int32_t> NonPlanarFaces(const PartRecord& r) {
  std::vector<int32_t> out;
  for (const FaceInfo& f : r.model.faces)
    if (f.surface != SurfaceType::kPlane) out.push_back(f.index);
  return out;
}

// What the indexer stores (the thinned verification net, quantised by
// the store) rebuilds the net verification would thin from the whole
// stored net: the same points of the same faces, within the quantisation,
// the same spacing and areas, and verification answers alike, for whole
// parts and for a --faces query of the part's curved faces.
TEST_F(SimilarTest, StoredCompactNetIsTheVerificationNet) {
  const TempDir dir("similar-compact");
  absl::StatusOr<std::unique_ptr<SqliteStore>> store =
      SqliteStore::Open(dir.path() + "/parts.db");
  ASSERT_TRUE(store.ok()) << store.status();
  for (const PartRecord* r : {base_, moved_}) {
    PartRecord compact = *r;
    ThinRecordSignatures(&compact, 1200);
    EXPECT_GT(compact.signature_spacing, r->detection.spacing);
    ASSERT_TRUE((*store)->Put(compact).ok());
  }
  const PartRecord base = (*store)->Get("base").value(), moved = (*store)->Get("moved").value();
  const SampleNet want = ThinnedNetFromRecord(*base_, {}, 0, 1200);
  const SampleNet got = ThinnedNetFromRecord(base, {}, 0, 1200);
  ASSERT_EQ(got.size(), want.size());
  EXPECT_NEAR(got.spacing, want.spacing, 1e-12 * want.spacing);
  const double tolerance = 1e-4 * base_->model.diagonal;
  for (int32_t i = 0; i < want.size(); ++i) {
    const SamplePoint &a = want.points[i], &b = got.points[i];
    ASSERT_EQ(a.face, b.face) << i;
    EXPECT_LE((a.position - b.position).norm(), tolerance) << i;
    EXPECT_GT(a.normal.dot(b.normal), std::cos(2e-4)) << i;
    EXPECT_NEAR(a.area, b.area, 1e-7 * a.area) << i;  // the face areas are f32 in the store
    EXPECT_EQ(a.umbilic, b.umbilic) << i;
  }
  SimilarOptions options;
  options.max_verify_points = 1200;
  for (const std::vector<int32_t>& faces : {std::vector<int32_t>{}, NonPlanarFaces(*base_)}) {
    SCOPED_TRACE(faces.size());
    absl::StatusOr<std::optional<SimilarResult>> a =
        VerifyCandidate(*base_, faces, *moved_, MirroredMode::kInclude, options);
    absl::StatusOr<std::optional<SimilarResult>> b =
        VerifyCandidate(base, faces, moved, MirroredMode::kInclude, options);
    ASSERT_TRUE(a.ok() && b.ok());
    ASSERT_TRUE(a->has_value()) << "main";
    ASSERT_TRUE(b->has_value()) << "compact";
    EXPECT_EQ((*a)->cls, (*b)->cls);
    EXPECT_EQ((*a)->mirrored, (*b)->mirrored);
    EXPECT_NEAR((*a)->score, (*b)->score, 2e-3);
    EXPECT_NEAR((*a)->coverage_query, (*b)->coverage_query, 0.01);
    EXPECT_NEAR((*a)->coverage_candidate, (*b)->coverage_candidate, 0.01);
    EXPECT_LE(Discrepancy((*a)->transform, (*b)->transform, base_->model.bbox),
              1e-3 * base_->model.diagonal);
  }
}

TEST_F(SimilarTest, SamePoseIsIdentityAndScoresHighest) {
  const PartRecord same = SampledRecord(BuildFamilyPart(BaseParams()), "same");
  absl::StatusOr<std::optional<SimilarResult>> id =
      VerifyCandidate(*base_, {}, same, MirroredMode::kInclude);
  ASSERT_TRUE(id.ok() && id->has_value());
  EXPECT_EQ((*id)->cls, IsometryClass::kIdentity);
  EXPECT_LE(Discrepancy((*id)->transform, RigidTransform{}, base_->model.bbox),
            1e-3 * base_->model.diagonal);
  absl::StatusOr<std::optional<SimilarResult>> mv =
      VerifyCandidate(*base_, {}, *moved_, MirroredMode::kInclude);
  ASSERT_TRUE(mv.ok() && mv->has_value());
  EXPECT_GT((*id)->score, (*mv)->score);
}

TEST_F(SimilarTest, MirrorCopyIsIndirectWithItsPlane) {
  const Vec3 n = Vec3(0.2, 0.9, -0.4).normalized();
  const double offset = 35.0;
  const RigidTransform mirror = RigidTransform::Mirror(n, offset);
  const PartRecord mirrored =
      SampledRecord(shapes::Transformed(BuildFamilyPart(BaseParams()), mirror), "mirror");
  absl::StatusOr<std::optional<SimilarResult>> r =
      VerifyCandidate(*base_, {}, mirrored, MirroredMode::kInclude);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_TRUE(r->has_value());
  const SimilarResult& m = **r;
  EXPECT_TRUE(m.mirrored);
  EXPECT_EQ(m.cls, IsometryClass::kReflection);
  EXPECT_LE(Discrepancy(m.transform, mirror, base_->model.bbox), 1e-3 * base_->model.diagonal);
  const IsometryParams p = ClassifyIsometry(m.transform, Vec3::Zero(), base_->model.diagonal,
                                            ClassifyOptions{1e-3, 1e-3});
  EXPECT_GT(std::abs(p.plane_normal.dot(n)), 1.0 - 1e-6);
  EXPECT_NEAR(std::abs(p.plane_point.dot(n)), offset, 1e-3 * base_->model.diagonal);
  EXPECT_GT(m.coverage_query, 0.95);
  EXPECT_GT(m.coverage_candidate, 0.95);
  // Excluding mirror images, at most a partial match (the block is nearly
  // its own mirror image; the free-form cap and the holes are not).
  absl::StatusOr<std::optional<SimilarResult>> ex =
      VerifyCandidate(*base_, {}, mirrored, MirroredMode::kExclude);
  ASSERT_TRUE(ex.ok());
  if (ex->has_value()) {
    EXPECT_FALSE((*ex)->mirrored);
    EXPECT_LT((*ex)->coverage_query, 0.9);
    EXPECT_LT((*ex)->score, m.score);
  }
}

// A part with a mirror plane is congruent to its mirror image by a motion:
// not a left/right-hand pair, so the match is direct (issue 14 item 4).
TEST(SimilarChiralityTest, MirrorImageOfASymmetricPartIsADirectMatch) {
  const TopoDS_Shape plate = shapes::PlateWithHole(60, 40, 5, 8);
  const PartRecord base = SampledRecord(plate, "plate");
  const RigidTransform mirror =
      RigidTransform::Mirror(Vec3(0.3, -0.8, 0.5), Vec3(12.0, -4.0, 30.0));
  const PartRecord image = SampledRecord(shapes::Transformed(plate, mirror), "plate-mirror");
  for (MirroredMode mode : {MirroredMode::kInclude, MirroredMode::kExclude}) {
    absl::StatusOr<std::optional<SimilarResult>> r = VerifyCandidate(base, {}, image, mode);
    ASSERT_TRUE(r.ok()) << r.status();
    ASSERT_TRUE(r->has_value()) << static_cast<int>(mode);
    EXPECT_FALSE((*r)->mirrored) << static_cast<int>(mode);
    EXPECT_GT((*r)->transform.rotation.determinant(), 0.0);
    EXPECT_GT((*r)->coverage_query, 0.95);
    EXPECT_GT((*r)->coverage_candidate, 0.95);
  }
  // Nothing chiral to report.
  absl::StatusOr<std::optional<SimilarResult>> only =
      VerifyCandidate(base, {}, image, MirroredMode::kOnly);
  ASSERT_TRUE(only.ok()) << only.status();
  EXPECT_FALSE(only->has_value());
}

// A part that its near-symmetries map all but 3% of: a square block with
// four holes (its D_4h maps it onto itself) and a small box on top, off
// every mirror plane of the square. Its mirror image is a chiral pair:
// the best motion onto it maps 0.97, short of the mirror image's 1.0 by
// more than the flag's 1% margin (ModelMatchOptions::handedness_margin).
// The eight indirect near-symmetries get the same votes (the box is
// planar and gives the pairing none), so the search must not settle for
// the first that maps 0.97: the mirrored copy of an SC-82AB came back
// direct when the search stopped at 0.95.
TopoDS_Shape NearD4hBlock() {
  FamilyPartParams p;
  p.dx = 40;
  p.dy = 40;
  p.dz = 8;
  p.fillet = 4;
  p.holes = {{10, 10, 3}, {30, 10, 3}, {10, 30, 3}, {30, 30, 3}};
  return shapes::Compound(
      {BuildFamilyBlock(p), shapes::Transformed(shapes::Box(8, 5, 3),
                                                RigidTransform::Translation(Vec3(22, 6, 8)))});
}

TEST(SimilarChiralityTest, MirrorImageOfANearlySymmetricPartIsChiral) {
  const TopoDS_Shape part = NearD4hBlock();
  const PartRecord base = SampledRecord(part, "near-d4h");
  const RigidTransform mirror =
      RigidTransform::Mirror(Vec3(0.4, 0.7, -0.6).normalized(), Vec3(15.0, 30.0, -12.0));
  const PartRecord image = SampledRecord(shapes::Transformed(part, mirror), "near-d4h-mirror");
  absl::StatusOr<std::optional<SimilarResult>> r =
      VerifyCandidate(base, {}, image, MirroredMode::kInclude);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_TRUE(r->has_value());
  EXPECT_TRUE((*r)->mirrored);
  EXPECT_GT((*r)->coverage_query, 0.99);
  EXPECT_GT((*r)->coverage_candidate, 0.99);
  for (const Vec3& x : {Vec3(0, 0, 0), Vec3(40, 0, 8), Vec3(26, 8, 11)})
    EXPECT_LT(((*r)->transform.Apply(x) - mirror.Apply(x)).norm(), 0.05) << x.transpose();
  // The motions onto it are the near-symmetries: more than 1% short.
  absl::StatusOr<std::optional<SimilarResult>> direct =
      VerifyCandidate(base, {}, image, MirroredMode::kExclude);
  ASSERT_TRUE(direct.ok()) << direct.status();
  ASSERT_TRUE(direct->has_value());
  EXPECT_FALSE((*direct)->mirrored);
  EXPECT_GT((*direct)->coverage_query, 0.9);
  EXPECT_LT((*direct)->coverage_query, 0.985);
}

// A polarised axial capacitor (after the real ones that failed, issue 14):
// a body along x with a band at its + end, leads out along x then bent
// down. Its one mirror plane is y = 0; the band breaks the mirror x = 0
// and the 180-degree turn about z, which map most of it.
TopoDS_Shape AxialCapacitor() {
  auto cylinder = [](const gp_Pnt& at, const gp_Dir& along, double r, double length) {
    return TopoDS_Shape(BRepPrimAPI_MakeCylinder(gp_Ax2(at, along), r, length).Shape());
  };
  return shapes::Compound({cylinder(gp_Pnt(-10, 0, 0), gp_Dir(1, 0, 0), 5.0, 20.0),
                           cylinder(gp_Pnt(6, 0, 0), gp_Dir(1, 0, 0), 5.3, 2.0),
                           cylinder(gp_Pnt(10, 0, 0), gp_Dir(1, 0, 0), 0.4, 3.0),
                           cylinder(gp_Pnt(-13, 0, 0), gp_Dir(1, 0, 0), 0.4, 3.0),
                           cylinder(gp_Pnt(13, 0, 0), gp_Dir(0, 0, -1), 0.4, 9.0),
                           cylinder(gp_Pnt(-13, 0, 0), gp_Dir(0, 0, -1), 0.4, 9.0)});
}

// A record of `shape` whose detection holds `self_maps` as symmetries of
// full coverage (what the indexer would have found).
PartRecord RecordWithSelfMaps(const TopoDS_Shape& shape, const std::string& id,
                              const std::vector<RigidTransform>& self_maps) {
  PartRecord r = SampledRecord(shape, id);
  for (const RigidTransform& t : self_maps) {
    Symmetry sym;
    sym.id = static_cast<int32_t>(r.detection.symmetries.size());
    sym.transform = t;
    sym.coverage = 1.0;
    r.detection.symmetries.push_back(sym);
  }
  return r;
}

// A whole-part match composed with the query's own mirror plane is a match
// of the other handedness (ModelMatchOptions::query_symmetries): the mirror
// image of the capacitor is its direct match, the mirror composed with the
// plane. (This clean capacitor's votes find that match too; the real
// CP_Axial models' did not, docs/evaluation.md.) A self-map that is not
// one (a mirror plane the part does not have) adds nothing false: the
// near-D4h block's mirror image stays a chiral pair, which the search
// settled at 95% got wrong with that self-map given.
TEST(SimilarChiralityTest, SelfMapsGiveTheDirectMatchOfAMirrorImage) {
  const TopoDS_Shape part = AxialCapacitor();
  const RigidTransform plane = RigidTransform::Mirror(Vec3(0, 1, 0), 0.0);
  const RigidTransform mirror =
      RigidTransform::Mirror(Vec3(0.5, -0.3, 0.8).normalized(), Vec3(20.0, 5.0, -8.0));
  const PartRecord image = SampledRecord(shapes::Transformed(part, mirror), "cap-mirror");
  const PartRecord base = RecordWithSelfMaps(part, "cap", {plane});
  absl::StatusOr<std::optional<SimilarResult>> r =
      VerifyCandidate(base, {}, image, MirroredMode::kInclude);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_TRUE(r->has_value());
  EXPECT_FALSE((*r)->mirrored);
  EXPECT_GT((*r)->coverage_query, 0.99);
  EXPECT_GT((*r)->coverage_candidate, 0.99);
  const RigidTransform expected = mirror.Compose(plane);
  for (const Vec3& x : {Vec3(-10, 0, 0), Vec3(10, 5, 5), Vec3(13, 0, -9)})
    EXPECT_LT(((*r)->transform.Apply(x) - expected.Apply(x)).norm(), 0.05) << x.transpose();

  // NearD4hBlock with a mirror plane it does not have (x = 20 maps all
  // but the box): its mirror image stays a chiral pair.
  const TopoDS_Shape block = NearD4hBlock();
  const PartRecord chiral =
      RecordWithSelfMaps(block, "near-d4h", {RigidTransform::Mirror(Vec3(1, 0, 0), 20.0)});
  const PartRecord chiral_image =
      SampledRecord(shapes::Transformed(block, mirror), "near-d4h-mirror");
  absl::StatusOr<std::optional<SimilarResult>> c =
      VerifyCandidate(chiral, {}, chiral_image, MirroredMode::kInclude);
  ASSERT_TRUE(c.ok()) << c.status();
  ASSERT_TRUE(c->has_value());
  EXPECT_TRUE((*c)->mirrored);
  EXPECT_GT((*c)->coverage_query, 0.99);
}

// The self-maps a prepared query net carries: the symmetries that map 90%
// of the part, largest coverage first, at most kMaxSelfMaps; a transform
// read back as no rigid motion (NaN, a scaled rotation) or a coverage
// above 1 is left out rather than composed with matches.
TEST(SimilarChiralityTest, SelfMapsAreTheRigidWholePartSymmetries) {
  const RigidTransform plane = RigidTransform::Mirror(Vec3(0, 1, 0), 0.0);
  const RigidTransform turn = RigidTransform::Rotation(Vec3(0, 0, 1), M_PI);
  RigidTransform scaled = turn;
  scaled.rotation *= 1.01;
  RigidTransform nan = plane;
  nan.translation.x() = std::numeric_limits<double>::quiet_NaN();
  PartRecord r = RecordWithSelfMaps(AxialCapacitor(), "cap", {turn, plane, scaled, nan, plane});
  r.detection.symmetries[0].coverage = 0.95;  // turn
  r.detection.symmetries[4].coverage = 0.5;   // a partial symmetry
  r.detection.symmetries.push_back(r.detection.symmetries[1]);
  r.detection.symmetries.back().coverage = 1.5;  // out of range
  std::vector<Symmetry> many(40, r.detection.symmetries[1]);
  const std::shared_ptr<const PreparedNet> p = PrepareNet(r, 3000);
  ASSERT_EQ(p->self_maps.size(), 2u);
  EXPECT_LT((p->self_maps[0].rotation - plane.rotation).norm(), 1e-12);  // coverage 1.0
  EXPECT_LT((p->self_maps[1].rotation - turn.rotation).norm(), 1e-12);   // 0.95
  r.detection.symmetries = many;
  EXPECT_EQ(PrepareNet(r, 3000)->self_maps.size(), static_cast<size_t>(kMaxSelfMaps));
}

// A plate on ten pins of radius 0.3 mm, its verification net so coarse
// that its spacing is about three pin radii (as a DIP socket's 0.25 mm
// pins in its 0.98 mm net). Its moved copy matches all of it with
// the exact cylinders of ValidationOptions::exact_surfaces (the default of
// ModelMatchOptions); with the quadrics the pins' points find no
// neighbour whose quadric passes their image, and fewer match.
TEST(SimilarThinFeaturesTest, PinsThinnerThanTheSpacingMatchOnExactCylinders) {
  std::vector<TopoDS_Shape> pieces = {shapes::Box(24, 6, 1.5)};
  for (int i = 0; i < 10; ++i)
    pieces.push_back(BRepPrimAPI_MakeCylinder(
                         gp_Ax2(gp_Pnt(1.5 + 2.3 * i, 1.0 + 0.4 * (i % 3), 0), gp_Dir(0, 0, -1)),
                         0.3, 3.5)
                         .Shape());
  const TopoDS_Shape part = shapes::Compound(pieces);
  const RigidTransform moved = RigidTransform::Translation(Vec3(7, -3, 12))
                                   .Compose(RigidTransform::Rotation(Vec3(0.3, -0.5, 1), 0.8));
  // Sampled densely, each at its own spacing (so that no point of the copy
  // is the exact image of one of the part, as a moved copy sampled alike
  // would be), then thinned to 400 points: the pins keep the per-face
  // floor of 8 points each, as the stored nets of real parts do.
  const PartRecord base = SampledRecord(part, "pins", 12000);
  const PartRecord copy = SampledRecord(shapes::Transformed(part, moved), "pins-moved", 13000);
  const std::shared_ptr<const PreparedNet> qp = PrepareNet(base, 400);
  const std::shared_ptr<const PreparedNet> cp = PrepareNet(copy, 400);
  ASSERT_GT(qp->net.spacing, 2.5 * 0.3);
  const SampleNet qnet = QueryNet(*qp, {}, 800);
  auto best_direct = [&](bool exact) {
    ModelMatchOptions mo;
    mo.alignment = true;
    mo.validation.exact_surfaces = exact;
    double best = 0.0;
    for (const ModelMatch& m : MatchModels(qnet, qp->info, cp->net, cp->info, mo).matches)
      if (!m.mirrored) best = std::max(best, std::min(m.coverage_query, m.coverage_candidate));
    return best;
  };
  const double exact = best_direct(true), quadric = best_direct(false);
  EXPECT_GT(exact, 0.99);
  EXPECT_GT(exact, quadric);
  EXPECT_TRUE(ModelMatchOptions().validation.exact_surfaces);
}

// A part of planes alone has no point of distinct principal curvatures:
// pairing has nothing to pair, and only the whole-part alignments
// (core/part_alignment.h) find its copies. Its square plate makes two
// principal moments nearly equal, so the alignment is searched by rotation
// about the third axis. The corner boss leaves it no mirror plane: its
// mirror image is a chiral pair.
TopoDS_Shape PlanarPart() {
  return shapes::Compound({shapes::Box(16, 16, 2),
                           shapes::Transformed(shapes::Box(3, 2, 1.5),
                                               RigidTransform::Translation(Vec3(11, 12, 2)))});
}

TEST(SimilarPlanarTest, CopiesOfAPartOfPlanesAreFoundWithTheirHandedness) {
  const TopoDS_Shape part = PlanarPart();
  const PartRecord base = SampledRecord(part, "planar");
  ASSERT_FALSE(base.signatures.empty());
  for (const FaceSignatures& f : base.signatures)
    for (const StoredSignature& p : f.points) ASSERT_TRUE(p.umbilic);
  const RigidTransform moved = RigidTransform::Translation(Vec3(30, -7, 12))
                                   .Compose(RigidTransform::Rotation(Vec3(0.2, 0.3, 1), 0.65));
  const RigidTransform mirrored =
      moved.Compose(RigidTransform::Mirror(Vec3(1, 0.4, 0), Vec3(8, 8, 0)));
  for (const RigidTransform& t : {moved, mirrored}) {
    const bool indirect = t.rotation.determinant() < 0;
    const PartRecord copy = SampledRecord(shapes::Transformed(part, t), "copy");
    absl::StatusOr<std::optional<SimilarResult>> r =
        VerifyCandidate(base, {}, copy, MirroredMode::kInclude);
    ASSERT_TRUE(r.ok()) << r.status();
    ASSERT_TRUE(r->has_value()) << "indirect " << indirect;
    EXPECT_EQ((*r)->mirrored, indirect);
    EXPECT_GT((*r)->coverage_query, 0.95) << "indirect " << indirect;
    EXPECT_GT((*r)->coverage_candidate, 0.95) << "indirect " << indirect;
    // The transform found is the one the copy was made with: the part has
    // no symmetry to make another one fit.
    for (const Vec3& x : {Vec3(0, 0, 0), Vec3(16, 0, 2), Vec3(12, 13, 3.5)})
      EXPECT_LT(((*r)->transform.Apply(x) - t.Apply(x)).norm(), 0.05) << "indirect " << indirect;
  }
}

// Alignments that cannot change the answer are not grown
// (ModelMatchOptions::prune_slack): once the moved copy of a chiral part
// has its direct match of all of it, a mirror image could only matter by
// mapping more than all of it. Pruned or not, each hand's best coverage
// is the same.
TEST(SimilarPlanarTest, AlignmentsThatCannotChangeTheAnswerAreNotGrown) {
  const TopoDS_Shape part = PlanarPart();
  const RigidTransform moved = RigidTransform::Translation(Vec3(30, -7, 12))
                                   .Compose(RigidTransform::Rotation(Vec3(0.2, 0.3, 1), 0.65));
  const RigidTransform mirrored =
      moved.Compose(RigidTransform::Mirror(Vec3(1, 0.4, 0), Vec3(8, 8, 0)));
  const PartRecord base = SampledRecord(part, "planar");
  const std::shared_ptr<const PreparedNet> qp = PrepareNet(base, kStoredNetPoints);
  const SampleNet qnet = QueryNet(*qp, {}, 800);
  int32_t saved = 0;  // growths
  for (const RigidTransform& t : {moved, mirrored}) {
    const PartRecord copy = SampledRecord(shapes::Transformed(part, t), "copy");
    const std::shared_ptr<const PreparedNet> cp = PrepareNet(copy, kStoredNetPoints);
    ModelMatchOptions mo;
    mo.alignment = true;
    mo.face_votes = false;
    mo.stop_at_full = true;
    const ModelMatchResult pruned = MatchModels(qnet, qp->info, cp->net, cp->info, mo);
    mo.prune_slack = 0.0;
    const ModelMatchResult all = MatchModels(qnet, qp->info, cp->net, cp->info, mo);
    auto best = [](const ModelMatchResult& r, bool mirror) {
      double b = 0.0;
      for (const ModelMatch& m : r.matches)
        if (m.mirrored == mirror) b = std::max(b, m.coverage_query);
      return b;
    };
    const bool indirect = t.rotation.determinant() < 0;
    EXPECT_GT(best(pruned, indirect), 0.95) << "indirect " << indirect;
    EXPECT_EQ(best(pruned, indirect), best(all, indirect)) << "indirect " << indirect;
    // The other hand maps less than the margin more, pruned or not: the
    // copy of a chiral part stays what it is.
    EXPECT_LT(best(pruned, !indirect), best(pruned, indirect) - 0.01) << "indirect " << indirect;
    EXPECT_LT(best(all, !indirect), best(all, indirect) - 0.01) << "indirect " << indirect;
    EXPECT_EQ(all.pruned, 0);
    EXPECT_LE(pruned.grown, all.grown - pruned.pruned) << "indirect " << indirect;
    saved += all.grown - pruned.grown;
  }
  EXPECT_GT(saved, 0);
}


// A plate with four bosses a quarter turn apart about (8, 8), boss 0 half
// as long again. With `without` >= 0 that boss is left out.
TopoDS_Shape PlateWithBosses(int without = -1) {
  std::vector<TopoDS_Shape> pieces = {shapes::Box(16, 16, 2)};
  for (int k = 0; k < 4; ++k) {
    if (k == without) continue;
    pieces.push_back(shapes::Transformed(
        shapes::Box(k == 0 ? 6 : 4, 1.5, 1),
        RigidTransform::Rotation(Vec3(0, 0, 1), k * M_PI / 2, Vec3(8, 8, 0))
            .Compose(RigidTransform::Translation(Vec3(2, 11, 2)))));
  }
  return shapes::Compound(pieces);
}

// Composed self-maps are pruned with composed_prune_slack. The query's
// self-maps here are turns of 0.5-4 degrees about its axis (as a body of
// revolution has many that map most of it); composed with the match onto
// a copy that lacks one boss (a partial match, so they are tried), they
// map 1-14% less than the match: with the general slack of 0.05 those
// within 5% are grown, with the composed one only those within 1%. The
// best coverage is the same.
TEST(SimilarPlanarTest, ComposedSelfMapsThatCannotChangeTheAnswerAreNotGrown) {
  const PartRecord base = SampledRecord(PlateWithBosses(), "four");
  const std::shared_ptr<const PreparedNet> qp = PrepareNet(base, kStoredNetPoints);
  const SampleNet qnet = QueryNet(*qp, {}, 800);
  const RigidTransform moved = RigidTransform::Translation(Vec3(30, -7, 12))
                                   .Compose(RigidTransform::Rotation(Vec3(0.2, 0.3, 1), 0.65));
  const PartRecord copy = SampledRecord(shapes::Transformed(PlateWithBosses(2), moved), "less");
  const std::shared_ptr<const PreparedNet> cp = PrepareNet(copy, kStoredNetPoints);
  ModelMatchOptions mo;
  mo.alignment = false;
  mo.face_votes = true;
  for (double deg : {0.5, 1.0, 1.5, 2.0, 3.0, 4.0})
    mo.query_symmetries.push_back(
        RigidTransform::Rotation(Vec3(0, 0, 1), deg * M_PI / 180, Vec3(8, 8, 1)));
  auto best = [](const ModelMatchResult& r) {
    double b = 0.0;
    for (const ModelMatch& m : r.matches)
      if (!m.mirrored) b = std::max(b, m.coverage_query);
    return b;
  };
  const ModelMatchResult tight = MatchModels(qnet, qp->info, cp->net, cp->info, mo);
  mo.composed_prune_slack = mo.prune_slack;
  const ModelMatchResult loose = MatchModels(qnet, qp->info, cp->net, cp->info, mo);
  EXPECT_GT(best(tight), 0.9);
  EXPECT_LT(best(tight), 0.99);  // partial: the composed maps are tried
  EXPECT_NEAR(best(tight), best(loose), 1e-9);
  EXPECT_LT(tight.grown, loose.grown);
}


int32_t OnlyFaceOfType(const PartRecord& r, SurfaceType t) {
  int32_t found = -1, count = 0;
  for (const FaceInfo& f : r.model.faces)
    if (f.surface == t) found = f.index, ++count;
  return count == 1 ? found : -1;
}

// Above SimilarOptions::approximate_above rows the descriptor indexes are
// searched with their eps: here every index is (approximate_above 1), and
// the ranking still puts the moved copy first with the exact ranking's
// distances, each within sqrt(1 + eps) of the exact one at its rank (the
// bound of VectorIndex::Knn carried through). A negative or non-finite eps
// is refused when the search is opened.
TEST_F(SimilarTest, ApproximateRankingKeepsItsBound) {
  TempDir dir;
  const std::string db = dir / "parts.db";
  std::unique_ptr<SqliteStore> store = BaseAndMovedStore(db);
  ASSERT_NE(store, nullptr);
  FamilyPartParams other = BaseParams();
  for (int i = 0; i < 6; ++i) {
    other.cap_seed = 50 + i;
    other.dx += 7;
    ASSERT_TRUE(
        store->Put(SampledRecord(BuildFamilyPart(other), "other-" + std::to_string(i), 1500))
            .ok());
  }
  SimilarOptions exact_options;
  exact_options.approximate_above = 0;
  SimilarOptions approx_options;
  approx_options.approximate_above = 1;
  approx_options.approximate_global_eps = 1.0f;
  approx_options.approximate_face_eps = 1.0f;
  absl::StatusOr<std::unique_ptr<SimilarSearch>> exact =
      OpenSimilarSearch(*store, db, exact_options);
  absl::StatusOr<std::unique_ptr<SimilarSearch>> approx =
      OpenSimilarSearch(*store, db, approx_options);
  ASSERT_TRUE(exact.ok() && approx.ok());
  for (const std::vector<int32_t>& faces : {std::vector<int32_t>{}, NonPlanarFaces(*base_)}) {
    SCOPED_TRACE(faces.size());
    SimilarQuery q;
    q.part_id = "base";
    q.faces = faces;
    q.rank_only = true;
    absl::StatusOr<SimilarResponse> a = (*approx)->Find(q, *store);
    absl::StatusOr<SimilarResponse> e = (*exact)->Find(q, *store);
    ASSERT_TRUE(a.ok() && e.ok());
    ASSERT_FALSE(a->ranked_part_ids.empty());
    EXPECT_EQ(a->ranked_part_ids[0], "moved");
    EXPECT_EQ(e->ranked_part_ids[0], "moved");
    if (faces.empty()) {
      ASSERT_EQ(a->ranked_distances.size(), e->ranked_distances.size());
      for (size_t i = 0; i < a->ranked_distances.size(); ++i)
        EXPECT_LE(a->ranked_distances[i], std::sqrt(2.0) * e->ranked_distances[i] + 1e-6) << i;
    }
  }
  for (float bad : {-1.0f, std::numeric_limits<float>::quiet_NaN()}) {
    SimilarOptions o;
    o.approximate_face_eps = bad;
    EXPECT_TRUE(absl::IsInvalidArgument(OpenSimilarSearch(*store, db, o).status()));
    o = SimilarOptions();
    o.approximate_global_eps = bad;
    EXPECT_TRUE(absl::IsInvalidArgument(OpenSimilarSearch(*store, db, o).status()));
  }
}

TEST_F(SimilarTest, FaceSubsetFindsTheContainingPartAndNamesItsFaces) {
  TempDir dir;
  const std::string db = dir / "parts.db";
  absl::StatusOr<std::unique_ptr<SqliteStore>> store = SqliteStore::Open(db);
  ASSERT_TRUE(store.ok()) << store.status();
  const RigidTransform place = RigidTransform::Translation(Vec3(-40, 80, 15))
                                   .Compose(RigidTransform::Rotation(Vec3(1, 1, 0), -0.6));
  const TopoDS_Shape container = shapes::Compound(
      {shapes::Transformed(BuildFamilyPart(BaseParams()), place),
       shapes::Transformed(shapes::Box(60, 80, 10), RigidTransform::Translation(Vec3(150, 0, 0))),
       shapes::CylinderFace(15, 20)});
  FamilyPartParams other = BaseParams();
  other.cap_seed = 99;
  other.holes = {{30, 10, 5}};
  ASSERT_TRUE((*store)->Put(*base_).ok());
  const PartRecord cont = SampledRecord(container, "container", 4000);
  ASSERT_TRUE((*store)->Put(cont).ok());
  ASSERT_TRUE((*store)->Put(SampledRecord(BuildFamilyPart(other), "other", 2000)).ok());
  ASSERT_TRUE((*store)->Put(SampledRecord(shapes::TorusFace(20, 5), "torus", 1000)).ok());
  absl::StatusOr<std::unique_ptr<SimilarSearch>> search = OpenSimilarSearch(**store, db);
  ASSERT_TRUE(search.ok()) << search.status();
  SimilarQuery q;
  q.part_id = "base";
  q.faces = NonPlanarFaces(*base_);
  ASSERT_GE(q.faces.size(), 3u);
  absl::StatusOr<SimilarResponse> r = (*search)->Find(q, **store);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_FALSE(r->results.empty());
  const SimilarResult& top = r->results[0];
  EXPECT_EQ(top.part_id, "container");
  EXPECT_EQ(top.rank, 1);
  EXPECT_FALSE(top.mirrored);
  EXPECT_GT(top.coverage_query, 0.9);
  EXPECT_LE(Discrepancy(top.transform, place, base_->model.bbox), 1e-3 * base_->model.diagonal);
  // The cap (the only B-spline face on both sides) is named as matching.
  const int32_t cap_q = OnlyFaceOfType(*base_, SurfaceType::kBSpline);
  const int32_t cap_c = OnlyFaceOfType(cont, SurfaceType::kBSpline);
  ASSERT_GE(cap_q, 0);
  ASSERT_GE(cap_c, 0);
  bool named = false;
  for (const FaceMatch& m : top.matches) {
    for (int32_t f : m.query_faces) {
      EXPECT_TRUE(std::find(q.faces.begin(), q.faces.end(), f) != q.faces.end());
      if (f == cap_q)
        named = std::find(m.candidate_faces.begin(), m.candidate_faces.end(), cap_c) !=
                m.candidate_faces.end();
    }
  }
  EXPECT_TRUE(named);
  // Clear errors.
  SimilarQuery bad = q;
  bad.faces = {static_cast<int32_t>(base_->model.faces.size())};
  absl::StatusOr<SimilarResponse> e1 = (*search)->Find(bad, **store);
  EXPECT_TRUE(absl::IsInvalidArgument(e1.status()));
  EXPECT_TRUE(absl::StrContains(e1.status().message(), "out of range")) << e1.status();
  SimilarQuery unknown;
  unknown.part_id = "no-such-part";
  absl::StatusOr<SimilarResponse> e2 = (*search)->Find(unknown, **store);
  EXPECT_TRUE(absl::IsNotFound(e2.status()));
  EXPECT_TRUE(absl::StrContains(e2.status().message(), "no-such-part"));
  SimilarQuery zero = q;
  zero.top_k = 0;
  EXPECT_TRUE(absl::IsInvalidArgument((*search)->Find(zero, **store).status()));
  SimilarQuery both = q;
  both.uploaded = base_;
  EXPECT_TRUE(absl::IsInvalidArgument((*search)->Find(both, **store).status()));
}

// Find stops at the query's deadline: at once when it has passed, and
// between candidates when it passes during verification (issue 15).
TEST_F(SimilarTest, DeadlineStopsTheSearchBetweenCandidates) {
  TempDir dir;
  const std::string db = dir / "parts.db";
  std::unique_ptr<SqliteStore> store = BaseAndMovedStore(db);
  ASSERT_NE(store, nullptr);
  for (int seed = 21; seed <= 28; ++seed) {
    FamilyPartParams p = BaseParams();
    p.cap_seed = seed;
    ASSERT_TRUE(
        store->Put(SampledRecord(BuildFamilyPart(p), absl::StrCat("v", seed), 1500)).ok());
  }
  SimilarOptions options;
  options.verify_threads = 1;
  options.net_cache_bytes = 0;  // every Find prepares every net again
  absl::StatusOr<std::unique_ptr<SimilarSearch>> search = OpenSimilarSearch(*store, db, options);
  ASSERT_TRUE(search.ok()) << search.status();
  SimilarQuery q;
  q.part_id = "base";
  q.top_k = 9;
  const auto t0 = std::chrono::steady_clock::now();
  absl::StatusOr<SimilarResponse> full = (*search)->Find(q, *store);
  const auto whole = std::chrono::steady_clock::now() - t0;
  ASSERT_TRUE(full.ok()) << full.status();
  ASSERT_EQ(full->ranked_part_ids.size(), 9u);

  q.deadline = std::chrono::system_clock::now() - std::chrono::milliseconds(1);
  absl::StatusOr<SimilarResponse> expired = (*search)->Find(q, *store);
  EXPECT_TRUE(absl::IsDeadlineExceeded(expired.status())) << expired.status();

  // A ninth of the whole time: past after the first candidate or two of
  // nine (the bound below leaves room for a machine three times slower).
  q.deadline = std::chrono::system_clock::now() +
               std::chrono::duration_cast<std::chrono::system_clock::duration>(whole / 9);
  const auto t1 = std::chrono::steady_clock::now();
  absl::StatusOr<SimilarResponse> cut = (*search)->Find(q, *store);
  const auto took = std::chrono::steady_clock::now() - t1;
  EXPECT_TRUE(absl::IsDeadlineExceeded(cut.status())) << cut.status();
  EXPECT_TRUE(absl::StrContains(cut.status().message(), "verifying")) << cut.status();
  EXPECT_LT(took, whole * 3 / 4) << "stopped between candidates, not after all of them";
}

TEST(SimilarCliTest, FileQueryLeavesTheStoreUnchangedAndBadOptionsFail) {
  TempDir dir;
  const std::string db = dir / "parts.db";
  const TopoDS_Shape base = BuildFamilyPart(BaseParams());
  FamilyPartParams other = BaseParams();
  other.cap_seed = 5;
  const std::string query = dir / "query-moved.brep";
  ASSERT_TRUE(BRepTools::Write(
      shapes::Transformed(base, RigidTransform::Translation(Vec3(10, 200, -30))), query.c_str()));
  {
    // Records as the indexer makes them (without detection, not needed here).
    absl::StatusOr<std::unique_ptr<SqliteStore>> store = SqliteStore::Open(db);
    ASSERT_TRUE(store.ok()) << store.status();
    ASSERT_TRUE((*store)->Put(SampledRecord(base, "base", 1500)).ok());
    ASSERT_TRUE((*store)->Put(SampledRecord(BuildFamilyPart(other), "other", 1500)).ok());
    const RigidTransform mirror = RigidTransform::Mirror(Vec3(1, 2, 2), 0.0);
    ASSERT_TRUE(
        (*store)->Put(SampledRecord(shapes::Transformed(base, mirror), "base-mirror", 1500)).ok());
  }
  // The index files are derived and may be (re)written; the store is not.
  const CliResult listed = RunCli({"similar", "base", "--db", db, "--json"}, dir.path());
  ASSERT_EQ(listed.exit_code, 0) << listed.err;
  const std::string before = ReadAll(db);
  const CliResult by_file = RunCli(
      {"similar", "--file", query, "--db", db, "--json", "--target-points", "1500"}, dir.path());
  ASSERT_EQ(by_file.exit_code, 0) << by_file.err;
  EXPECT_EQ(ReadAll(db), before);
  EXPECT_TRUE(absl::StrContains(by_file.out, "\"schema\": \"isodex.similar/1\"")) << by_file.out;
  EXPECT_TRUE(absl::StrContains(by_file.out, "\"part_id\": \"base\"")) << by_file.out;
  EXPECT_TRUE(absl::StrContains(by_file.out, "\"class\": \"translation\"")) << by_file.out;
  const CliResult parts = RunCli({"parts", "--db", db}, dir.path());
  ASSERT_EQ(parts.exit_code, 0);
  EXPECT_FALSE(absl::StrContains(parts.out, "query-moved"));

  // Bad queries and options: the exit code, and the message naming the
  // problem (where one is checked).
  struct BadCase {
    const char* name;
    std::vector<std::string> args;
    int exit_code;
    const char* err_contains;  // nullptr: not checked
  };
  const BadCase bad_cases[] = {
      {"unknown part", {"similar", "nope", "--db", db}, 1, "unknown part 'nope'"},
      {"face out of range",
       {"similar", "base", "--db", db, "--faces", "999"},
       2,
       "face 999 out of range"},
      {"bad face list", {"similar", "base", "--db", db, "--faces", "1,x"}, 2, "--faces"},
      {"bad mirrored mode",
       {"similar", "base", "--db", db, "--mirrored", "maybe"},
       2,
       "--mirrored"},
      {"zero top", {"similar", "base", "--db", db, "--top", "0"}, 2, nullptr},
      {"no db", {"similar", "base"}, 2, "--db"},
      {"missing db", {"similar", "--db", dir / "missing.db", "base"}, 1, nullptr},
      {"coverage above 1", {"duplicates", "--db", db, "--min-coverage", "2"}, 2, nullptr},
  };
  for (const BadCase& c : bad_cases) {
    SCOPED_TRACE(c.name);
    const CliResult r = RunCli(c.args, dir.path());
    EXPECT_EQ(r.exit_code, c.exit_code) << r.err;
    if (c.err_contains != nullptr) {
      EXPECT_TRUE(absl::StrContains(r.err, c.err_contains)) << r.err;
    }
  }

  // The mirror copy is the base's only near-identical part, flagged.
  const CliResult dup = RunCli({"duplicates", "--db", db, "--json"}, dir.path());
  ASSERT_EQ(dup.exit_code, 0) << dup.err;
  EXPECT_TRUE(absl::StrContains(dup.out, "\"schema\": \"isodex.duplicates/1\"")) << dup.out;
  EXPECT_EQ(absl::StrContains(dup.out, "\"part_id\": \"other\""), false) << dup.out;
  EXPECT_TRUE(absl::StrContains(dup.out, "\"part_id\": \"base-mirror\"")) << dup.out;
  EXPECT_TRUE(absl::StrContains(dup.out, "\"mirrored\": true")) << dup.out;
  const CliResult help = RunCli({"similar", "--help"}, dir.path());
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_TRUE(absl::StrContains(help.out, "--mirrored"));
}

}  // namespace
}  // namespace isodex

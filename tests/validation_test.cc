// Validation by region growing on ground-truth multi-face nets: a free-form
// patch cut into three cross-linked faces plus its mirror image (and
// rotated copies), votes from the real pairing pipeline, true and wrong
// isometries.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <random>
#include <set>

#include "core/isometry.h"
#include "core/point_grid.h"
#include "core/validation.h"
#include "core/votes.h"
#include "tests/util/synthetic_net.h"
#include "tests/util/synthetic_scenes.h"

namespace isodex {
namespace {

using synthetic::Scene;

constexpr double kPi = 3.14159265358979323846;
constexpr double kSpacing = 0.05;

// The mirror of the bump in a tilted plane about 3 units away.
RigidTransform TrueMirror() { return RigidTransform::Mirror(Vec3(1.0, 0.2, -0.1), 3.0); }

std::vector<synthetic::FacePiece> ThreeFaces() {
  return synthetic::StripsAlongU(synthetic::FreeFormBump(), {-0.3, 0.35});
}

Scene MirrorScene(double grid_shift, bool link_faces = true) {
  return synthetic::BuildMultiFaceScene(
      synthetic::FreeFormBump(), ThreeFaces(),
      {{RigidTransform{}, 0.0}, {TrueMirror(), grid_shift}}, kSpacing,
      link_faces, 1500, 7);
}

// Votes of the pipeline, with classification tolerances for sampled data
// (shifts below 2 h and angles below 0.05 rad count as zero).
std::vector<Vote> Votes(const Scene& scene, const Vec3& reference) {
  const double diagonal = scene.box.Diagonal();
  VoteOptions options;
  options.classify.zero_shift = 2.0 * kSpacing / diagonal;
  options.classify.zero_angle = 0.05;
  return ComputeVotesWithin(scene.net, reference, diagonal, options);
}

Vec3 Centroid(const SampleNet& net) {
  Vec3 c = Vec3::Zero();
  for (const SamplePoint& p : net.points) c += p.position;
  return c / net.size();
}

// The votes of the real pipeline whose transform is `truth` (or its
// inverse) up to `tolerance` * diagonal on the scene's box: the cluster a
// perfect clustering would produce.
std::vector<Vote> TrueCluster(const Scene& scene, const std::vector<Vote>& votes,
                              const RigidTransform& truth,
                              double tolerance = 0.02) {
  const double limit = tolerance * scene.box.Diagonal();
  const RigidTransform inverse = truth.Inverse();
  const IsometryClass cls =
      ClassifyIsometry(truth, Vec3::Zero(), scene.box.Diagonal()).cls;
  std::vector<Vote> out;
  for (const Vote& v : votes) {
    if (v.params.cls != cls) continue;
    if (TransformDiscrepancy(v.transform, truth, scene.box) <= limit ||
        TransformDiscrepancy(v.transform, inverse, scene.box) <= limit)
      out.push_back(v);
  }
  return out;
}

// The member with the least summed isometry distance to the others.
int32_t Medoid(const std::vector<Vote>& cluster, double diagonal) {
  int32_t best = -1;
  double best_sum = 0.0;
  for (size_t i = 0; i < cluster.size(); ++i) {
    double sum = 0.0;
    for (size_t j = 0; j < cluster.size(); ++j)
      sum += IsometryDistance(cluster[i].params, cluster[i].midpoint,
                              cluster[j].params, cluster[j].midpoint, diagonal);
    if (best < 0 || sum < best_sum) {
      best = static_cast<int32_t>(i);
      best_sum = sum;
    }
  }
  return best;
}

std::set<int32_t> FacesOf(const std::vector<int32_t>& faces) {
  return {faces.begin(), faces.end()};
}

// A hand-made seed vote (a, b) with the true transform.
Vote SeedVote(const Scene& scene, int32_t a, int32_t b, const Vec3& reference) {
  Vote v;
  v.a = a;
  v.b = b;
  v.transform = synthetic::TrueTransform(scene, a, b);
  v.params = ClassifyIsometry(v.transform, reference, scene.box.Diagonal());
  v.midpoint = 0.5 * (scene.net.points[a].position + scene.net.points[b].position);
  return v;
}

// The net point of face `face` nearest the centre of that face's points.
int32_t CentralPoint(const SampleNet& net, int32_t face) {
  const int32_t first = net.face_first[face], count = net.face_count[face];
  Vec3 c = Vec3::Zero();
  for (int32_t i = first; i < first + count; ++i) c += net.points[i].position;
  c /= count;
  int32_t best = first;
  for (int32_t i = first; i < first + count; ++i)
    if ((net.points[i].position - c).norm() <
        (net.points[best].position - c).norm())
      best = i;
  return best;
}

// The exact image of point a under `t` among the net points, or -1.
int32_t ExactImage(const SampleNet& net, const RigidTransform& t, int32_t a) {
  const Vec3 x = t.Apply(net.points[a].position);
  for (int32_t i = 0; i < net.size(); ++i)
    if ((net.points[i].position - x).norm() < 1e-9) return i;
  return -1;
}

double PlaneAngle(const IsometryParams& p, const RigidTransform& truth,
                  const Vec3& reference, double diagonal) {
  const IsometryParams q = ClassifyIsometry(truth, reference, diagonal);
  return std::acos(std::min(1.0, std::abs(p.plane_normal.dot(q.plane_normal))));
}

// ---- Helpers -----------------------------------------------------------

TEST(TransformDiscrepancyTest, TranslationAndRotation) {
  Box3 box;
  box.Add(Vec3(0, 0, 0));
  box.Add(Vec3(2, 1, 1));
  const RigidTransform shift = RigidTransform::Translation(Vec3(0.3, -0.4, 0.0));
  EXPECT_NEAR(TransformDiscrepancy(shift, RigidTransform{}, box), 0.5, 1e-12);
  EXPECT_EQ(TransformDiscrepancy(shift, shift, box), 0.0);
  // A half-turn about the box's x edge moves the far corner (y=1, z=1) by
  // 2 sqrt(2).
  const RigidTransform turn = RigidTransform::Rotation(Vec3::UnitX(), kPi);
  EXPECT_NEAR(TransformDiscrepancy(turn, RigidTransform{}, box),
              2.0 * std::sqrt(2.0), 1e-12);
  EXPECT_EQ(TransformDiscrepancy(shift, RigidTransform{}, Box3{}), 0.0);
}

// Points spread in 3-D, and their images under t.
std::vector<Vec3> CloudPoints() {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  std::vector<Vec3> pts;
  for (int i = 0; i < 200; ++i) pts.push_back(Vec3(u(rng), u(rng), u(rng)));
  return pts;
}

std::vector<Vec3> Images(const RigidTransform& t, const std::vector<Vec3>& x) {
  std::vector<Vec3> out;
  for (const Vec3& p : x) out.push_back(t.Apply(p));
  return out;
}

Box3 BoxOf(const std::vector<Vec3>& x) {
  Box3 box;
  for (const Vec3& p : x) box.Add(p);
  return box;
}

double Rms(const RigidTransform& t, const std::vector<Vec3>& src,
           const std::vector<Vec3>& dst) {
  double s = 0.0;
  for (size_t i = 0; i < src.size(); ++i)
    s += (t.Apply(src[i]) - dst[i]).squaredNorm();
  return std::sqrt(s / src.size());
}

TEST(FitRigidInClassTest, KeepsTheClusterClass) {
  const Vec3 reference(0.1, 0.2, 0.3);
  const double diagonal = 10.0;
  const std::vector<Vec3> src = CloudPoints();
  // A screw with a tiny shift: fitted as a rotation with the same R.
  RigidTransform screw = RigidTransform::Rotation(Vec3(0, 0.3, 1), 1.0, Vec3(1, 0, 0));
  screw.translation += 1e-4 * Vec3(0, 0.3, 1).normalized();
  ASSERT_EQ(ClassifyIsometry(screw, reference, diagonal).cls,
            IsometryClass::kScrew);
  const RigidTransform rotation = FitRigidInClass(
      src, Images(screw, src), IsometryClass::kRotation, reference, diagonal);
  const IsometryParams pr = ClassifyIsometry(rotation, reference, diagonal);
  EXPECT_EQ(pr.cls, IsometryClass::kRotation);
  EXPECT_NEAR(pr.angle, 1.0, 1e-9);
  EXPECT_TRUE(rotation.rotation.isApprox(screw.rotation, 1e-9));
  EXPECT_NEAR(Rms(rotation, src, Images(screw, src)), 1e-4, 1e-9);
  // Exact mirror images: the mirror itself.
  const RigidTransform exact = FitRigidInClass(
      src, Images(TrueMirror(), src), IsometryClass::kReflection, reference,
      diagonal);
  EXPECT_LT(TransformDiscrepancy(exact, TrueMirror(), BoxOf(src)), 1e-12);
  // A glide with a tiny glide: a reflection in nearly the same plane, at
  // least as close to the data as the glide with its glide dropped.
  RigidTransform glide = TrueMirror();
  glide.translation += Vec3(0, 1e-4, 2e-4);
  const IsometryParams pg = ClassifyIsometry(glide, reference, diagonal);
  ASSERT_EQ(pg.cls, IsometryClass::kGlideReflection);
  IsometryParams dropped = pg;
  dropped.cls = IsometryClass::kReflection;
  dropped.translation = Vec3::Zero();
  const RigidTransform mirror = FitRigidInClass(
      src, Images(glide, src), IsometryClass::kReflection, reference, diagonal);
  const IsometryParams pm = ClassifyIsometry(mirror, reference, diagonal);
  EXPECT_EQ(pm.cls, IsometryClass::kReflection);
  EXPECT_NEAR(std::abs(pm.plane_normal.dot(pg.plane_normal)), 1.0, 1e-8);
  EXPECT_LE(Rms(mirror, src, Images(glide, src)),
            Rms(TransformFromParams(dropped), src, Images(glide, src)) + 1e-15);
  // A reflection tilted by a rotation of 0.5 degree about an axis oblique to
  // the plane (a rotoreflection whose fixed point is far away): the fitted
  // mirror stays among the points, within the tilt of the best one.
  const RigidTransform truth = RigidTransform::Mirror(Vec3(1, 0.2, -0.1), 0.4);
  const RigidTransform tilted =
      RigidTransform::Rotation(Vec3(0.3, 1.0, 0.2), 0.5 * kPi / 180, Vec3(0.5, 0.5, 0.0))
          .Compose(truth);
  const std::vector<Vec3> dst = Images(tilted, src);
  ASSERT_EQ(ClassifyIsometry(FitRigid(src, dst, true), reference, diagonal).cls,
            IsometryClass::kRotoreflection);
  const RigidTransform fitted =
      FitRigidInClass(src, dst, IsometryClass::kReflection, reference, diagonal);
  EXPECT_EQ(ClassifyIsometry(fitted, reference, diagonal).cls,
            IsometryClass::kReflection);
  // No worse than the untilted mirror, which is off by ~0.5 deg * radius.
  EXPECT_LE(Rms(fitted, src, dst), Rms(truth, src, dst));
  EXPECT_LT(Rms(fitted, src, dst), 0.02);
  // Exact glide images: the glide itself.
  RigidTransform exact_glide = TrueMirror();
  exact_glide.translation += Vec3(0.0, 0.4, 0.8);  // has a part along m too
  const RigidTransform glide_fit = FitRigidInClass(
      src, Images(exact_glide, src), IsometryClass::kGlideReflection,
      reference, diagonal);
  EXPECT_LT(TransformDiscrepancy(glide_fit, exact_glide, BoxOf(src)), 1e-12);
  // A translation cluster: the mean displacement, whatever the fit.
  const RigidTransform nearly = RigidTransform::Translation(Vec3(1.0, 2.0, -0.5))
                                    .Compose(RigidTransform::Rotation(Vec3::UnitZ(), 1e-3));
  const RigidTransform shift = FitRigidInClass(
      src, Images(nearly, src), IsometryClass::kTranslation, reference, diagonal);
  EXPECT_TRUE(shift.rotation.isIdentity(0.0));
  Vec3 mean = Vec3::Zero();
  for (const Vec3& p : src) mean += nearly.Apply(p) - p;
  mean /= src.size();
  EXPECT_NEAR((shift.translation - mean).norm(), 0.0, 1e-12);
  // A class the fit cannot be projected onto: the fit as it is.
  const RigidTransform kept = FitRigidInClass(
      src, Images(rotation, src), IsometryClass::kScrew, reference, diagonal);
  EXPECT_TRUE(kept.rotation.isApprox(rotation.rotation, 1e-9));
  EXPECT_LT(Rms(kept, src, Images(rotation, src)), 1e-9);
}

TEST(MultiFaceSceneTest, FacesAreCrossLinked) {
  const Scene scene = MirrorScene(0.0);
  ASSERT_EQ(scene.net.face_count.size(), 6u);
  // Cross links join faces 0-1, 1-2 (and 3-4, 4-5), nothing else.
  std::set<std::pair<int32_t, int32_t>> linked;
  for (int32_t i = 0; i < scene.net.size(); ++i)
    for (int32_t k = scene.net.CrossLinkBegin(i); k < scene.net.LinkEnd(i); ++k)
      linked.insert({scene.net.points[i].face,
                     scene.net.points[scene.net.links[k]].face});
  const std::set<std::pair<int32_t, int32_t>> expected = {
      {0, 1}, {1, 0}, {1, 2}, {2, 1}, {3, 4}, {4, 3}, {4, 5}, {5, 4}};
  EXPECT_EQ(linked, expected);
  // The mirror copy's points are exact images of the first copy's.
  const int32_t a = CentralPoint(scene.net, 1);
  EXPECT_EQ(scene.net.points[ExactImage(scene.net, TrueMirror(), a)].face, 4);
}

// ---- Growth across face borders ------------------------------------------

TEST(GrowPatchPairTest, SingleSeedCrossesFaceBorders) {
  const Scene scene = MirrorScene(0.0);
  const Vec3 reference = Centroid(scene.net);
  const double diagonal = scene.box.Diagonal();
  const int32_t a = CentralPoint(scene.net, 0);
  const int32_t b = ExactImage(scene.net, TrueMirror(), a);
  ASSERT_GE(b, 0);
  const std::optional<GrownPatchPair> pair =
      GrowPatchPair(scene.net, scene.net, TrueMirror(),
                    IsometryClass::kReflection, {SeedVote(scene, a, b, reference)},
                    reference, diagonal);
  ASSERT_TRUE(pair.has_value());
  const Symmetry s =
      SymmetryFromPatchPair(scene.net, scene.net, *pair, NetArea(scene.net));
  EXPECT_EQ(FacesOf(s.patch_a.faces), (std::set<int32_t>{0, 1, 2}));
  EXPECT_EQ(FacesOf(s.patch_b.faces), (std::set<int32_t>{3, 4, 5}));
  EXPECT_NEAR(s.coverage, 1.0, 1e-12);
  EXPECT_LT(s.rms_deviation, 1e-9);
  EXPECT_EQ(s.support, 1);
  EXPECT_EQ(s.params.cls, IsometryClass::kReflection);

  // Without cross links the growth stays on the seed's face.
  const Scene unlinked = MirrorScene(0.0, /*link_faces=*/false);
  ASSERT_EQ(unlinked.net.size(), scene.net.size());
  const std::optional<GrownPatchPair> alone =
      GrowPatchPair(unlinked.net, unlinked.net, TrueMirror(),
                    IsometryClass::kReflection,
                    {SeedVote(unlinked, a, b, reference)}, reference, diagonal);
  ASSERT_TRUE(alone.has_value());
  const Symmetry t = SymmetryFromPatchPair(unlinked.net, unlinked.net, *alone,
                                           NetArea(unlinked.net));
  EXPECT_EQ(FacesOf(t.patch_a.faces), (std::set<int32_t>{0}));
  EXPECT_EQ(FacesOf(t.patch_b.faces), (std::set<int32_t>{3}));
  EXPECT_LT(t.coverage, 0.5);
}

// The test: the mirrored pair of three-face patches, votes from the
// real pipeline, is reported as one reflection covering all six faces.
TEST(ValidateClustersTest, MirroredThreeFacePatchesAreOneReflection) {
  const Scene scene = MirrorScene(0.0);
  const Vec3 reference = Centroid(scene.net);
  const double diagonal = scene.box.Diagonal();
  const std::vector<Vote> votes = Votes(scene, reference);
  std::vector<Vote> cluster = TrueCluster(scene, votes, TrueMirror());
  ASSERT_GE(cluster.size(), 20u);
  // Two clusters of the same isometry (as an over-split clustering would
  // give), each with its own medoid: they must merge.
  std::vector<Vote> all = cluster;
  std::vector<ClusterCandidate> candidates(2);
  for (size_t i = 0; i < cluster.size(); ++i)
    candidates[i % 2].members.push_back(static_cast<int32_t>(i));
  for (ClusterCandidate& c : candidates) {
    std::vector<Vote> part;
    for (int32_t m : c.members) part.push_back(all[m]);
    c.representative = c.members[Medoid(part, diagonal)];
  }
  const ValidationResult result = ValidateClustersWithin(
      scene.net, all, candidates, reference, scene.box);
  ASSERT_EQ(result.symmetries.size(), 1u);
  EXPECT_EQ(result.cluster_symmetry, (std::vector<int32_t>{0, 0}));
  const Symmetry& s = result.symmetries[0];
  EXPECT_EQ(s.id, 0);
  EXPECT_EQ(s.params.cls, IsometryClass::kReflection);
  std::set<int32_t> faces = FacesOf(s.patch_a.faces);
  faces.insert(s.patch_b.faces.begin(), s.patch_b.faces.end());
  EXPECT_EQ(faces, (std::set<int32_t>{0, 1, 2, 3, 4, 5}));
  EXPECT_EQ(s.patch_a.faces.size(), 3u);
  EXPECT_EQ(s.patch_b.faces.size(), 3u);
  EXPECT_NEAR(s.coverage, 1.0, 1e-9);
  EXPECT_LT(s.rms_deviation, 1e-9);
  EXPECT_LT(PlaneAngle(s.params, TrueMirror(), reference, diagonal), 1e-9);
  EXPECT_LT(TransformDiscrepancy(s.transform, TrueMirror(), scene.box),
            1e-9 * diagonal);
  EXPECT_EQ(s.patch_a.points + s.patch_b.points, scene.net.size());
  EXPECT_GT(s.support, static_cast<int32_t>(cluster.size() / 2));
  EXPECT_EQ(result.correspondences[0].a.size(),
            static_cast<size_t>(s.patch_a.points));
}

// A cluster whose representative is 2 degrees off (beyond the merge
// tolerance) grows into the same reflection and merges after refinement.
TEST(ValidateClustersTest, ClustersMergeAfterRefinement) {
  const Scene scene = MirrorScene(0.0);
  const Vec3 reference = Centroid(scene.net);
  const double diagonal = scene.box.Diagonal();
  std::vector<Vote> votes = TrueCluster(scene, Votes(scene, reference),
                                        TrueMirror());
  ASSERT_GE(votes.size(), 20u);
  const int32_t n = static_cast<int32_t>(votes.size());
  // The tilted representative, pivoted at the image of its seed point.
  Vote tilted = votes[0];
  const Vec3 pivot = scene.net.points[tilted.b].position;
  tilted.transform = RigidTransform::Rotation(Vec3(0.3, 1.0, 0.2), 2.0 * kPi / 180.0, pivot)
                         .Compose(votes[0].transform);
  // Classified as a reflection within the votes' tolerances.
  tilted.params.cls = IsometryClass::kReflection;
  ASSERT_GT(TransformDiscrepancy(tilted.transform, TrueMirror(), scene.box),
            0.01 * diagonal);
  std::vector<ClusterCandidate> candidates(2);
  candidates[0].representative = Medoid(votes, diagonal);
  votes.push_back(tilted);
  // The tilted cluster is the smaller: validated second, it cannot join
  // before its growth refines it.
  for (int32_t i = 0; i < n; ++i) candidates[i % 4 == 1].members.push_back(i);
  candidates[1].representative = n;
  candidates[1].members.push_back(n);
  const ValidationResult result = ValidateClustersWithin(
      scene.net, votes, candidates, reference, scene.box);
  ASSERT_EQ(result.symmetries.size(), 1u);
  EXPECT_EQ(result.cluster_symmetry, (std::vector<int32_t>{0, 0}));
  EXPECT_EQ(result.symmetries[0].params.cls, IsometryClass::kReflection);
  EXPECT_NEAR(result.symmetries[0].coverage, 1.0, 1e-9);
  EXPECT_LT(TransformDiscrepancy(result.symmetries[0].transform, TrueMirror(),
                                 scene.box),
            1e-9 * diagonal);
}

// Votes for a 120-degree rotation and for its inverse (the same symmetry)
// in two clusters: one symmetry.
TEST(ValidateClustersTest, RotationAndItsInverseMerge) {
  const Vec3 axis_point(0.2, 3.0, -0.4), axis(0.1, 0.2, 1.0);
  const RigidTransform r1 = RigidTransform::Rotation(axis, 2 * kPi / 3, axis_point);
  const Scene scene = synthetic::BuildMultiFaceScene(
      synthetic::FreeFormBump(), ThreeFaces(),
      {{RigidTransform{}, 0.0}, {r1, 0.0}, {r1.Compose(r1), 0.0}}, kSpacing,
      true, 1500, 3);
  const Vec3 reference = Centroid(scene.net);
  const std::vector<Vote> votes = TrueCluster(scene, Votes(scene, reference), r1);
  std::vector<ClusterCandidate> candidates(2);
  for (int32_t i = 0; i < static_cast<int32_t>(votes.size()); ++i) {
    const bool forward =
        TransformDiscrepancy(votes[i].transform, r1, scene.box) <
        TransformDiscrepancy(votes[i].transform, r1.Inverse(), scene.box);
    candidates[forward ? 0 : 1].members.push_back(i);
  }
  ASSERT_GE(candidates[0].members.size(), 10u);
  ASSERT_GE(candidates[1].members.size(), 10u);
  for (ClusterCandidate& c : candidates) c.representative = c.members[0];
  const ValidationResult result = ValidateClustersWithin(
      scene.net, votes, candidates, reference, scene.box);
  ASSERT_EQ(result.symmetries.size(), 1u);
  EXPECT_EQ(result.cluster_symmetry, (std::vector<int32_t>{0, 0}));
  EXPECT_EQ(result.symmetries[0].params.cls, IsometryClass::kRotation);
  EXPECT_NEAR(result.symmetries[0].params.angle, 2 * kPi / 3, 1e-9);
  EXPECT_NEAR(result.symmetries[0].coverage, 1.0, 1e-9);
}

// The mirror copy sampled on a grid shifted by half a step: no net point is
// an exact image. The medoid vote is approximate; the refined reflection is
// close to the truth and covers nearly everything.
TEST(GrowPatchPairTest, ShiftedSamplingValidatesWithSmallDeviation) {
  const Scene scene = MirrorScene(0.5);
  const Vec3 reference = Centroid(scene.net);
  const double diagonal = scene.box.Diagonal();
  const std::vector<Vote> votes = Votes(scene, reference);
  const std::vector<Vote> cluster = TrueCluster(scene, votes, TrueMirror());
  ASSERT_GE(cluster.size(), 20u);
  const Vote& medoid = cluster[Medoid(cluster, diagonal)];
  const std::optional<GrownPatchPair> pair =
      GrowPatchPair(scene.net, scene.net, medoid.transform,
                    medoid.params.cls, cluster, reference, diagonal);
  ASSERT_TRUE(pair.has_value());
  const Symmetry s =
      SymmetryFromPatchPair(scene.net, scene.net, *pair, NetArea(scene.net));
  std::cout << "shifted grid: medoid off by "
            << TransformDiscrepancy(medoid.transform, TrueMirror(), scene.box) /
                   kSpacing
            << " h, refined off by "
            << TransformDiscrepancy(s.transform, TrueMirror(), scene.box) /
                   kSpacing
            << " h; coverage " << s.coverage << ", rms "
            << s.rms_deviation / kSpacing << " h, support " << s.support << "/"
            << cluster.size() << "\n";
  EXPECT_EQ(s.params.cls, IsometryClass::kReflection);
  EXPECT_GT(s.coverage, 0.95);
  EXPECT_LT(s.rms_deviation, 0.01 * kSpacing);
  EXPECT_LT(TransformDiscrepancy(s.transform, TrueMirror(), scene.box),
            0.01 * kSpacing);
  std::set<int32_t> faces = FacesOf(s.patch_a.faces);
  faces.insert(s.patch_b.faces.begin(), s.patch_b.faces.end());
  EXPECT_EQ(faces.size(), 6u);
}

// Three copies rotated by 120 degrees about a tilted axis: the rotation is
// no involution, so both patches cover every copy.
TEST(GrowPatchPairTest, RotationOfThreeCopies) {
  const Vec3 axis_point(0.2, 3.0, -0.4), axis(0.1, 0.2, 1.0);
  const RigidTransform r1 = RigidTransform::Rotation(axis, 2 * kPi / 3, axis_point);
  const RigidTransform r2 = r1.Compose(r1);
  const Scene scene = synthetic::BuildMultiFaceScene(
      synthetic::FreeFormBump(), ThreeFaces(),
      {{RigidTransform{}, 0.0}, {r1, 0.0}, {r2, 0.0}}, kSpacing, true, 1500, 3);
  const Vec3 reference = Centroid(scene.net);
  const double diagonal = scene.box.Diagonal();
  const std::vector<Vote> votes = Votes(scene, reference);
  const std::vector<Vote> cluster = TrueCluster(scene, votes, r1);
  ASSERT_GE(cluster.size(), 20u);
  const Vote& medoid = cluster[Medoid(cluster, diagonal)];
  const std::optional<GrownPatchPair> pair =
      GrowPatchPair(scene.net, scene.net, medoid.transform, medoid.params.cls,
                    cluster, reference, diagonal);
  ASSERT_TRUE(pair.has_value());
  const Symmetry s =
      SymmetryFromPatchPair(scene.net, scene.net, *pair, NetArea(scene.net));
  EXPECT_EQ(s.params.cls, IsometryClass::kRotation);
  EXPECT_NEAR(s.params.angle, 2 * kPi / 3, 1e-9);
  EXPECT_NEAR(std::abs(s.params.axis_direction.dot(axis.normalized())), 1.0,
              1e-12);
  EXPECT_EQ(s.patch_a.faces.size(), 9u);
  EXPECT_EQ(s.patch_b.faces.size(), 9u);
  EXPECT_NEAR(s.coverage, 1.0, 1e-9);
  EXPECT_LT(s.rms_deviation, 1e-9);
  // Each accepted point maps onto its exact image.
  for (size_t k = 0; k < pair->matches.a.size(); k += 97) {
    const int32_t a = pair->matches.a[k];
    const Vec3 image = s.transform.Apply(scene.net.points[a].position);
    EXPECT_NEAR((scene.net.points[pair->matches.b[k]].position - image).norm(),
                0.0, 1e-9);
  }
}

// A glide-reflected copy whose cluster came out a rotoreflection (its
// representative turned by 0.5 degree about the mirror normal): the simpler
// class fits as well and is reported.
TEST(GrowPatchPairTest, SimplerClassWins) {
  const Vec3 m = Vec3(1.0, 0.2, -0.1).normalized();
  RigidTransform glide = TrueMirror();
  glide.translation += 0.8 * (Vec3::UnitY() - m.y() * m);
  const Scene scene = synthetic::BuildMultiFaceScene(
      synthetic::FreeFormBump(), ThreeFaces(),
      {{RigidTransform{}, 0.0}, {glide, 0.0}}, kSpacing, true, 1500, 7);
  const Vec3 reference = Centroid(scene.net);
  const double diagonal = scene.box.Diagonal();
  ASSERT_EQ(ClassifyIsometry(glide, reference, diagonal).cls,
            IsometryClass::kGlideReflection);
  const int32_t a = CentralPoint(scene.net, 1);
  const int32_t b = ExactImage(scene.net, glide, a);
  ASSERT_GE(b, 0);
  const RigidTransform turned =
      RigidTransform::Rotation(m, 0.5 * kPi / 180.0, scene.net.points[b].position).Compose(glide);
  ASSERT_EQ(ClassifyIsometry(turned, reference, diagonal).cls,
            IsometryClass::kRotoreflection);
  ValidationOptions options;
  options.min_support_density = 0.0;
  const std::optional<GrownPatchPair> pair = GrowPatchPair(
      scene.net, scene.net, turned, IsometryClass::kRotoreflection,
      {SeedVote(scene, a, b, reference)}, reference, diagonal, options);
  ASSERT_TRUE(pair.has_value());
  EXPECT_EQ(pair->params.cls, IsometryClass::kGlideReflection);
  EXPECT_LT(TransformDiscrepancy(pair->transform, glide, scene.box),
            1e-9 * diagonal);
  EXPECT_EQ(pair->matches.a.size(), scene.net.size() / 2u);
  EXPECT_LT(pair->rms, 1e-9);
}

// ---- Wrong isometries ----------------------------------------------------

// Seeds for an arbitrary transform: the points whose image under t lands
// within h of a net point, paired with that point (what a cluster of
// spurious votes for t would hold).
std::vector<Vote> SeedsFor(const Scene& scene, const RigidTransform& t,
                           const Vec3& reference) {
  std::vector<Vec3> positions;
  for (const SamplePoint& p : scene.net.points) positions.push_back(p.position);
  PointGrid grid(positions, kSpacing);
  std::vector<Vote> seeds;
  for (int32_t a = 0; a < scene.net.size(); a += 7) {
    const int32_t b = grid.Nearest(t.Apply(positions[a]), kSpacing);
    if (b < 0 || b == a) continue;
    Vote v;
    v.a = a;
    v.b = b;
    v.transform = t;
    v.params = ClassifyIsometry(t, reference, scene.box.Diagonal());
    seeds.push_back(v);
  }
  return seeds;
}

// A random isometry that maps a random net point onto another with its
// normal (a random turn about it, mirrored when `indirect`): it agrees with
// the surface to first order there, but is no symmetry.
RigidTransform PinnedRandom(const Scene& scene, std::mt19937_64& rng,
                            bool indirect) {
  std::uniform_int_distribution<int32_t> point(0, scene.net.size() - 1);
  std::uniform_real_distribution<double> angle(-kPi, kPi);
  const SamplePoint& pa = scene.net.points[point(rng)];
  const SamplePoint& pb = scene.net.points[point(rng)];
  Mat3 r = RigidTransform::Rotation(pb.normal, angle(rng)).rotation *
           Eigen::Quaterniond::FromTwoVectors(pa.normal, pb.normal).matrix();
  if (indirect) r = r * MirrorMatrix(pa.t1);
  RigidTransform t;
  t.rotation = r;
  t.translation = pb.position - r * pa.position;
  return t;
}

TEST(GrowPatchPairTest, WrongTransformsDoNotValidate) {
  const Scene scene = MirrorScene(0.0);
  const Vec3 reference = Centroid(scene.net);
  const double diagonal = scene.box.Diagonal();
  const double area = NetArea(scene.net);
  const std::vector<Vote> votes = Votes(scene, reference);
  const std::vector<Vote> cluster = TrueCluster(scene, votes, TrueMirror());
  ASSERT_GE(cluster.size(), 20u);

  // The mirror copy's centre, where the wrong transforms are pivoted.
  const Vec3 centre = scene.net.points[CentralPoint(scene.net, 4)].position;
  std::vector<std::pair<std::string, RigidTransform>> wrong;
  wrong.push_back(
      {"rotated 10 deg",
       RigidTransform::Rotation(Vec3(0.3, 1.0, 0.2), 0.1745, centre).Compose(TrueMirror())});
  RigidTransform shifted = TrueMirror();
  shifted.translation += 5.0 * kSpacing * Vec3(0.0, 1.0, 0.3).normalized();
  wrong.push_back({"shifted 5 h", shifted});
  std::mt19937_64 rng(5);
  for (int k = 0; k < 4; ++k)
    wrong.push_back({"random " + std::to_string(k),
                     synthetic::RandomRigid(rng, k % 2 == 1, 4.0)});
  for (int k = 0; k < 8; ++k)
    wrong.push_back({"random pinned " + std::to_string(k),
                     PinnedRandom(scene, rng, k % 2 == 1)});

  for (const auto& [name, t] : wrong) {
    SCOPED_TRACE(name);
    const IsometryClass cls = ClassifyIsometry(t, reference, diagonal).cls;
    // With the true cluster's votes as seeds, and with seeds that t itself
    // maps onto the surface.
    for (const std::vector<Vote>& seeds :
         {cluster, SeedsFor(scene, t, reference)}) {
      const std::optional<GrownPatchPair> pair = GrowPatchPair(
          scene.net, scene.net, t, cls, seeds, reference, diagonal);
      const double coverage =
          pair ? SymmetryFromPatchPair(scene.net, scene.net, *pair, area)
                     .coverage
               : 0.0;
      std::cout << name << " (" << seeds.size() << " seeds): "
                << (pair ? "validated" : "rejected") << ", coverage "
                << coverage << "\n";
      // Not even a small patch validates: a chance fit around the pinned
      // point fills the tolerance band (max_rms_fraction).
      EXPECT_FALSE(pair.has_value());
      EXPECT_LT(coverage, 0.05);
    }
  }
}

TEST(GrowPatchPairTest, IdentityIsNeverReported) {
  const Scene scene = MirrorScene(0.0);
  const Vec3 reference = Centroid(scene.net);
  const double diagonal = scene.box.Diagonal();
  // A tiny rotation maps every patch onto itself within tolerance.
  const RigidTransform tiny = RigidTransform::Rotation(Vec3(0.0, 0.0, 1.0), 1e-3, reference);
  const std::vector<Vote> seeds = SeedsFor(scene, tiny, reference);
  ASSERT_FALSE(seeds.empty());
  EXPECT_FALSE(GrowPatchPair(scene.net, scene.net, tiny,
                             IsometryClass::kRotation, seeds, reference,
                             diagonal)
                   .has_value());
  EXPECT_FALSE(GrowPatchPair(scene.net, scene.net, RigidTransform{},
                             IsometryClass::kRotation, seeds, reference,
                             diagonal)
                   .has_value());
}

TEST(ValidateClustersTest, SmallPatchesAreDropped) {
  const Scene scene = MirrorScene(0.0);
  const Vec3 reference = Centroid(scene.net);
  const int32_t a = CentralPoint(scene.net, 0);
  const int32_t b = ExactImage(scene.net, TrueMirror(), a);
  const std::vector<Vote> votes = {SeedVote(scene, a, b, reference)};
  const std::vector<ClusterCandidate> candidates = {{0, {0}}};
  // Without cross links each side is one face, about a sixth of the area.
  const Scene unlinked = MirrorScene(0.0, false);
  ValidationOptions options;
  options.min_support_density = 0.0;  // one seed vote: no pairing evidence
  options.min_patch_area_fraction = 0.1;
  EXPECT_EQ(ValidateClustersWithin(unlinked.net, votes, candidates, reference,
                                   unlinked.box, options)
                .symmetries.size(),
            1u);
  options.min_patch_area_fraction = 0.25;
  const ValidationResult dropped = ValidateClustersWithin(
      unlinked.net, votes, candidates, reference, unlinked.box, options);
  EXPECT_TRUE(dropped.symmetries.empty());
  EXPECT_EQ(dropped.cluster_symmetry, (std::vector<int32_t>{-1}));
  // Linked, the same seed grows half the model on each side.
  EXPECT_EQ(ValidateClustersWithin(scene.net, votes, candidates, reference,
                                   scene.box, options)
                .symmetries.size(),
            1u);
}

}  // namespace
}  // namespace isodex

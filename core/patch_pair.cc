#include "core/patch_pair.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <map>
#include <utility>

#include "core/growth.h"
#include "core/rigid_fit.h"
#include "core/surface_icp.h"

namespace isodex {
namespace {

constexpr double kPi = 3.14159265358979323846;

Box3 NetBox(const SampleNet& net) {
  Box3 box;
  for (const SamplePoint& p : net.points) box.Add(p.position);
  return box;
}

// The classes a fit of class p.cls could be simplified to: those with a
// subset of its parameters (a translation only for nearly no rotation).
std::vector<IsometryClass> SimplerClasses(const IsometryParams& p,
                                          const ValidationOptions& options) {
  const bool small_angle =
      p.angle <= options.max_rotation_drift_deg * kPi / 180.0;
  switch (p.cls) {
    case IsometryClass::kScrew:
      if (small_angle)
        return {IsometryClass::kRotation, IsometryClass::kTranslation};
      return {IsometryClass::kRotation};
    case IsometryClass::kRotation:
      if (small_angle) return {IsometryClass::kTranslation};
      return {};
    case IsometryClass::kGlideReflection:
      return {IsometryClass::kReflection};
    case IsometryClass::kRotoreflection:
      return {IsometryClass::kReflection, IsometryClass::kGlideReflection};
    default:
      return {};
  }
}

// What every step of one patch pair's growth reads: the nets, the
// cluster's class and seeds, the surface test, and the work counter.
struct PairGrowth {
  PairGrowth(const SampleNet& a, const SampleNet& b, IsometryClass cls,
             const Vec3& reference, double diagonal,
             const ValidationOptions& options, int64_t* work)
      : a(a), b(b), cls(cls), reference(reference), diagonal(diagonal),
        options(options), work(work), same(&a == &b),
        h(std::max(a.spacing, b.spacing)), box(NetBox(a)),
        identity_tolerance(options.merge_tolerance * diagonal),
        min_points(static_cast<size_t>(
            std::max<int32_t>(3, options.min_patch_points))) {}

  // Grow under t, counting the tests.
  Growth GrowUnder(const RigidTransform& t) {
    Growth g = Grow(a, b, *test, t, oriented, involution, options);
    *work += g.tests();
    return g;
  }
  // Refine from `start` over the growth, counting the tests.
  RigidTransform Refined(const RigidTransform& start, const Growth& growth) {
    *work += std::min<int64_t>(static_cast<int64_t>(growth.points.size()),
                               std::max<int32_t>(3, options.max_refine_points)) *
             options.refine_iterations;
    return RefineOnSurface(a, b, *test, start, cls, growth, reference,
                           diagonal, h, options);
  }

  const SampleNet& a;
  const SampleNet& b;
  const IsometryClass cls;
  const Vec3& reference;
  const double diagonal;
  const ValidationOptions& options;
  int64_t* const work;
  const bool same;
  const double h;
  const Box3 box;
  const double identity_tolerance;
  const size_t min_points;
  bool involution = false;
  SurfaceTest* test = nullptr;  // shared, or owned_test
  std::optional<SurfaceTest> owned_test;
  std::vector<OrientedSeed> oriented;
};

// An isometry with the growth under it.
struct Fit {
  RigidTransform transform;
  Growth growth;
};

// Grow, refine, grow again while the patch grows or T moves; nullopt when
// the first growth is too small.
std::optional<Fit> GrownAndRefined(PairGrowth& pg, const RigidTransform& t) {
  Fit fit{t, pg.GrowUnder(t)};
  if (fit.growth.points.size() < pg.min_points) return std::nullopt;
  const double h = pg.h;
  for (int32_t round = 0; round < pg.options.growth_rounds; ++round) {
    const RigidTransform refined = pg.Refined(fit.transform, fit.growth);
    // Already converged: the growth stands as it is.
    if (TransformDiscrepancy(refined, fit.transform, pg.box) <= 1e-6 * h) break;
    Growth next = pg.GrowUnder(refined);
    if (next.points.size() < pg.min_points) break;
    const bool grew = next.points.size() > 1.01 * fit.growth.points.size();
    const bool moved =
        TransformDiscrepancy(refined, fit.transform, pg.box) > 0.01 * h;
    fit.transform = refined;
    fit.growth = std::move(next);
    if (!grew && !moved) break;
  }
  return fit;
}

// A simpler class that fits as well wins (votes of a reflection come out
// glides and rotoreflections by a hair, and so do their clusters).
void PreferSimplerClass(PairGrowth& pg, Fit* fit) {
  const SampleNet& a = pg.a;
  const ValidationOptions& options = pg.options;
  const double h = pg.h;
  const IsometryParams fitted = ClassifyIsometry(
      fit->transform, pg.reference, pg.diagonal, options.classify);
  const double tolerance = options.distance_tolerance * h;
  for (IsometryClass simpler : SimplerClasses(fitted, options)) {
    const Growth& growth = fit->growth;
    std::vector<Vec3> src, dst;
    for (size_t k = 0; k < growth.points.size(); ++k) {
      src.push_back(a.points[growth.points[k]].position);
      dst.push_back(pg.test->Foot(fit->transform, growth.points[k],
                                  growth.matches[k].b));
    }
    const RigidTransform candidate = FitRigidInClass(
        src, dst, simpler, pg.reference, pg.diagonal, options.classify);
    // The same isometry, simplified: not another symmetry of the same
    // surface (a torus maps onto itself under rotoreflections and mirrors).
    double moved = 0.0;
    for (const Vec3& x : src)
      moved = std::max(moved,
                       (candidate.Apply(x) - fit->transform.Apply(x)).norm());
    if (moved > options.seed_radius * h) continue;
    Growth alternative = pg.GrowUnder(candidate);
    if (alternative.points.size() < 0.98 * growth.points.size() ||
        Rms(alternative) > Rms(growth) + 0.1 * tolerance)
      continue;
    fit->transform = candidate;
    fit->growth = std::move(alternative);
    break;
  }
}

// Whether the refined isometry is still the cluster's t: turned by little,
// still mapping enough of the seeds that t mapped, and not the identity.
bool StillTheClusters(const PairGrowth& pg, const RigidTransform& t,
                      const RigidTransform& current) {
  const ValidationOptions& options = pg.options;
  const double turn = Eigen::AngleAxisd(current.rotation.transpose() *
                                        t.rotation)
                          .angle();
  if (turn > options.max_rotation_drift_deg * kPi / 180.0) return false;
  const double seed_radius = options.seed_radius * pg.h;
  int32_t still_mapped = 0;
  for (const OrientedSeed& s : pg.oriented)
    still_mapped += (current.Apply(pg.a.points[s.a].position) -
                     pg.b.points[s.b].position)
                        .norm() <= seed_radius;
  if (still_mapped < options.min_support_fraction * pg.oriented.size())
    return false;
  if (TransformDiscrepancy(current, RigidTransform{}, pg.box) <=
      pg.identity_tolerance)
    return false;
  return true;
}

// Ties between coincident edge points of B go to the face of B that the
// rest of q's face maps onto.
void ResolveTiesByMajorityFace(PairGrowth& pg, Fit* fit) {
  const SampleNet& a = pg.a;
  Growth& growth = fit->growth;
  // Without a tie the preferred face changes nothing (Match::tie).
  if (std::none_of(growth.matches.begin(), growth.matches.end(),
                   [](const Match& m) { return m.tie; }))
    return;
  std::map<std::pair<int32_t, int32_t>, int32_t> face_pairs;
  for (size_t k = 0; k < growth.points.size(); ++k)
    ++face_pairs[{a.points[growth.points[k]].face,
                  pg.b.points[growth.matches[k].b].face}];
  std::map<int32_t, std::pair<int32_t, int32_t>> majority;  // -> (count, face)
  for (const auto& [faces, count] : face_pairs) {
    auto& best = majority[faces.first];
    if (count > best.first) best = {count, faces.second};
  }
  for (size_t k = 0; k < growth.points.size(); ++k) {
    if (!growth.matches[k].tie) continue;
    const int32_t q = growth.points[k];
    const Match m =
        pg.test->Test(fit->transform, q, majority[a.points[q].face].second);
    if (m.b >= 0) growth.matches[k] = m;
  }
}

// The pair's transform, class, correspondences, RMS and frontier (support
// left at 0).
GrownPatchPair PairOfFit(const PairGrowth& pg, const Fit& fit) {
  const Growth& growth = fit.growth;
  GrownPatchPair pair;
  pair.transform = fit.transform;
  pair.params = ClassifyIsometry(fit.transform, pg.reference, pg.diagonal,
                                 pg.options.classify);
  double sum_sq = 0.0;
  for (size_t k = 0; k < growth.points.size(); ++k) {
    pair.matches.a.push_back(growth.points[k]);
    pair.matches.b.push_back(growth.matches[k].b);
    pair.matches.deviation.push_back(growth.matches[k].deviation);
    sum_sq += growth.matches[k].deviation * growth.matches[k].deviation;
  }
  pair.rms = std::sqrt(sum_sq / growth.points.size());
  pair.frontier = growth.rejected;
  pair.frontier_by_deviation = growth.rejected_by_deviation;
  return pair;
}

// Support: the seed votes the final isometry maps well, inside the patch.
int32_t SeedSupport(const PairGrowth& pg, const std::vector<Vote>& seeds,
                    const Fit& fit) {
  const SampleNet& a = pg.a;
  const RigidTransform& current = fit.transform;
  const double seed_radius = pg.options.seed_radius * pg.h;
  int32_t support = 0;
  for (const Vote& v : seeds) {
    const double forward =
        (current.Apply(a.points[v.a].position) - pg.b.points[v.b].position)
            .norm();
    bool ok = forward <= seed_radius && fit.growth.state[v.a] == kAccepted;
    if (!ok && pg.same) {
      const double backward =
          (current.Apply(a.points[v.b].position) - a.points[v.a].position)
              .norm();
      ok = backward <= seed_radius && fit.growth.state[v.b] == kAccepted;
    }
    support += ok;
  }
  return support;
}

}  // namespace

std::optional<GrownPatchPair> GrowPatchPairCounted(
    const SampleNet& a, const SampleNet& b, const RigidTransform& t,
    IsometryClass cls, const std::vector<Vote>& seeds, const Vec3& reference,
    double diagonal, const ValidationOptions& options, int64_t* work,
    SurfaceTest* test) {
  assert(diagonal > 0.0);
  int64_t local_work = 0;
  PairGrowth pg(a, b, cls, reference, diagonal, options,
                work == nullptr ? &local_work : work);
  if (TransformDiscrepancy(t, RigidTransform{}, pg.box) <=
      pg.identity_tolerance)
    return std::nullopt;
  pg.involution = pg.same && TransformDiscrepancy(t.Compose(t), RigidTransform{},
                                                  pg.box) <= pg.identity_tolerance;
  if (test != nullptr) {
    pg.test = test;
  } else {
    pg.owned_test.emplace(a, b, options);
    pg.test = &*pg.owned_test;
  }
  pg.oriented = OrientSeeds(a, b, t, seeds, options.seed_radius * pg.h);
  if (pg.oriented.empty()) return std::nullopt;

  std::optional<Fit> fit = GrownAndRefined(pg, t);
  if (!fit) return std::nullopt;
  PreferSimplerClass(pg, &*fit);
  if (!StillTheClusters(pg, t, fit->transform)) return std::nullopt;
  ResolveTiesByMajorityFace(pg, &*fit);

  GrownPatchPair pair = PairOfFit(pg, *fit);
  // A tight fit, or a patch that ends where the surface ends (or turns
  // away), not where the deviation reaches the tolerance.
  const double tolerance = options.distance_tolerance * pg.h;
  const bool tight = pair.rms <= options.max_rms_fraction * tolerance;
  const bool bounded =
      fit->growth.rejected_by_deviation <=
      options.max_deviation_bounded_fraction * fit->growth.rejected;
  if (!tight && !bounded) return std::nullopt;
  pair.support = SeedSupport(pg, seeds, *fit);
  return pair;
}

std::optional<GrownPatchPair> GrowPatchPair(const SampleNet& a,
                                            const SampleNet& b,
                                            const RigidTransform& t,
                                            IsometryClass cls,
                                            const std::vector<Vote>& seeds,
                                            const Vec3& reference,
                                            double diagonal,
                                            const ValidationOptions& options) {
  return GrowPatchPairCounted(a, b, t, cls, seeds, reference, diagonal,
                              options, nullptr);
}

}  // namespace isodex

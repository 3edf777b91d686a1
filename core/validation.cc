#include "core/validation.h"

#include <algorithm>
#include <cassert>
#include <limits>
#include <utility>

#include "core/growth.h"
#include "core/patch_pair.h"

namespace isodex {
namespace {

// The votes (of any cluster) whose pair the isometry maps within `radius`,
// one point of the pair in patch A; and the pairing points of patch A.
struct SupportCount {
  int64_t votes = 0;
  int64_t pairing_points = 0;
};

SupportCount CountSupport(const SampleNet& net, const std::vector<Vote>& votes,
                          const GrownPatchPair& pair, double radius) {
  std::vector<uint8_t> in_a(net.points.size(), 0);
  for (int32_t q : pair.matches.a) in_a[q] = 1;
  SupportCount c;
  for (int32_t p : net.pairing)
    c.pairing_points += in_a[p] && !net.points[p].umbilic;
  const RigidTransform& t = pair.transform;
  for (const Vote& v : votes) {
    const Vec3& pa = net.points[v.a].position;
    const Vec3& pb = net.points[v.b].position;
    c.votes += (in_a[v.a] && (t.Apply(pa) - pb).norm() <= radius) ||
               (in_a[v.b] && (t.Apply(pb) - pa).norm() <= radius);
  }
  return c;
}

// The distinct values of ids, sorted. When all are in [0, bound) (bound
// >= 0) and there are many (a patch is thousands of points; sorting it cost
// more than its growth's bookkeeping), by marks; otherwise by a sort.
std::vector<int32_t> DistinctBelow(std::vector<int32_t> ids, int32_t bound) {
  if (bound < 0 || ids.size() < 64 ||
      static_cast<int64_t>(ids.size()) * 8 < bound) {
    std::sort(ids.begin(), ids.end());
    ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
    return ids;
  }
  std::vector<uint8_t> seen(static_cast<size_t>(bound), 0);
  for (int32_t id : ids) seen[id] = 1;
  ids.clear();
  for (int32_t i = 0; i < bound; ++i)
    if (seen[i]) ids.push_back(i);
  return ids;
}

// Faces, area and count of a set of distinct net points.
Patch PatchOf(const SampleNet& net, const std::vector<int32_t>& points) {
  Patch patch;
  int32_t faces = 0;  // a bound on the face ids, -1 when one is negative
  for (int32_t p : points) {
    const int32_t face = net.points[p].face;
    patch.faces.push_back(face);
    patch.area += net.points[p].area;
    faces = faces < 0 || face < 0 ? -1 : std::max(faces, face + 1);
  }
  patch.faces = DistinctBelow(std::move(patch.faces), faces);
  patch.points = static_cast<int32_t>(points.size());
  return patch;
}

std::vector<int32_t> Distinct(std::vector<int32_t> ids) {
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  return ids;
}

// A validated isometry and the clusters that joined it.
struct Group {
  GrownPatchPair pair;
  IsometryClass cls = IsometryClass::kIdentity;
  std::vector<int32_t> seeds;  // vote indices, of every contribution
  int32_t contributions = 0;
};

// The groups of one ValidateClustersWithin run, built cluster by cluster,
// and the work (surface tests) they cost against the budget, checked
// before each growth.
class GroupBuilder {
 public:
  GroupBuilder(const SampleNet& net, const std::vector<Vote>& votes,
               const Vec3& reference, const Box3& box,
               const ValidationOptions& options)
      : net_(net), votes_(votes), reference_(reference), box_(box),
        options_(options), diagonal_(box.Diagonal()),
        seed_radius_(options.seed_radius * net.spacing),
        tolerance_(options.merge_tolerance * diagonal_),
        test_(net, net, options),
        budget_(options.max_tests_per_point > 0
                    ? static_cast<int64_t>(
                          options.max_tests_per_point *
                          static_cast<double>(net.points.size()))
                    : std::numeric_limits<int64_t>::max()) {}

  // Validates one cluster and then, up to max_splits_per_cluster times,
  // the members its isometry does not explain. Returns the group the
  // cluster's own members validated into, or -1.
  int32_t AddCluster(const ClusterCandidate& cluster);

  // Group gi's final pair: a merged group grown again from its first
  // isometry with all its seeds (kept if it covers no less). Moves the
  // group's pair out.
  GrownPatchPair TakeFinalPair(size_t gi);

  size_t group_count() const { return groups_.size(); }
  bool budget_exhausted() const { return budget_exhausted_; }

 private:
  std::vector<Vote> SeedsOf(const std::vector<int32_t>& members) const {
    std::vector<Vote> seeds;
    seeds.reserve(members.size());
    for (int32_t m : members) seeds.push_back(votes_[m]);
    return seeds;
  }
  // Whether t maps the vote's pair (either way round).
  bool Explains(const RigidTransform& t, int32_t v) const {
    const Vec3& pa = net_.points[votes_[v].a].position;
    const Vec3& pb = net_.points[votes_[v].b].position;
    return (t.Apply(pa) - pb).norm() <= seed_radius_ ||
           (t.Apply(pb) - pa).norm() <= seed_radius_;
  }
  int64_t Explained(const RigidTransform& t,
                    const std::vector<int32_t>& members) const {
    int64_t n = 0;
    for (int32_t m : members) n += Explains(t, m);
    return n;
  }
  std::pair<int32_t, int64_t> BestMember(
      const std::vector<int32_t>& members) const;
  int32_t Agreeing(const RigidTransform& t) const;
  bool OverBudget() {
    if (work_ < budget_) return false;
    budget_exhausted_ = true;
    return true;
  }
  int32_t Validate(int32_t representative,
                   const std::vector<int32_t>& members);
  int32_t ValidateOrReplace(int32_t representative,
                            const std::vector<int32_t>& members);

  const SampleNet& net_;
  const std::vector<Vote>& votes_;
  const Vec3& reference_;
  const Box3& box_;
  const ValidationOptions& options_;
  const double diagonal_;
  const double seed_radius_;
  const double tolerance_;
  SurfaceTest test_;  // shared by every growth (its index is built once)
  const int64_t budget_;
  int64_t work_ = 0;
  bool budget_exhausted_ = false;
  std::vector<Group> groups_;
};

// Among (a sample of) the members, the one whose transform explains most
// members, and how many.
std::pair<int32_t, int64_t> GroupBuilder::BestMember(
    const std::vector<int32_t>& members) const {
  constexpr size_t kSample = 64;
  const size_t stride = std::max<size_t>(1, members.size() / kSample);
  std::pair<int32_t, int64_t> best{-1, -1};
  for (size_t i = 0; i < members.size(); i += stride) {
    const int64_t n = Explained(votes_[members[i]].transform, members);
    if (n > best.second) best = {members[i], n};
  }
  return best;
}

// The group whose isometry t (or t^-1) agrees with, or -1.
int32_t GroupBuilder::Agreeing(const RigidTransform& t) const {
  const RigidTransform inverse = t.Inverse();
  for (size_t g = 0; g < groups_.size(); ++g)
    if (TransformDiscrepancy(t, groups_[g].pair.transform, box_) <=
            tolerance_ ||
        TransformDiscrepancy(inverse, groups_[g].pair.transform, box_) <=
            tolerance_)
      return static_cast<int32_t>(g);
  return -1;
}

// Validates the seeds `members` with the representative's isometry: the
// group it joins or founds, or -1.
int32_t GroupBuilder::Validate(int32_t representative,
                               const std::vector<int32_t>& members) {
  int32_t g = Agreeing(votes_[representative].transform);
  if (g < 0) {
    if (OverBudget()) return -1;
    const IsometryClass cls = votes_[representative].params.cls;
    std::optional<GrownPatchPair> pair = GrowPatchPairCounted(
        net_, net_, votes_[representative].transform, cls, SeedsOf(members),
        reference_, diagonal_, options_, &work_, &test_);
    if (!pair) return -1;
    g = Agreeing(pair->transform);
    if (g < 0) {
      groups_.push_back({std::move(*pair), cls, {}, 0});
      g = static_cast<int32_t>(groups_.size()) - 1;
    }
  }
  groups_[g].seeds.insert(groups_[g].seeds.end(), members.begin(),
                          members.end());
  ++groups_[g].contributions;
  return g;
}

// Validate, and when the representative fails, once more with the member
// that explains at least twice as many members.
int32_t GroupBuilder::ValidateOrReplace(int32_t representative,
                                        const std::vector<int32_t>& members) {
  int32_t g = Validate(representative, members);
  if (g >= 0 || members.empty()) return g;
  const std::pair<int32_t, int64_t> best = BestMember(members);
  if (best.first >= 0 && best.first != representative &&
      best.second >=
          2 * Explained(votes_[representative].transform, members))
    g = Validate(best.first, members);
  return g;
}

int32_t GroupBuilder::AddCluster(const ClusterCandidate& cluster) {
  int32_t rep = cluster.representative;
  if (rep < 0 || rep >= static_cast<int32_t>(votes_.size())) return -1;
  std::vector<int32_t> members = cluster.members;
  int32_t primary = -1;
  for (int32_t pass = 0; pass <= options_.max_splits_per_cluster; ++pass) {
    const int32_t g =
        pass == 0 ? ValidateOrReplace(rep, members) : Validate(rep, members);
    if (g < 0) break;
    if (primary < 0) primary = g;
    // A clustering can mix several symmetries: validate the rest again.
    std::vector<int32_t> rest;
    for (int32_t m : members)
      if (!Explains(groups_[g].pair.transform, m)) rest.push_back(m);
    const double needed =
        std::max<double>(options_.min_remainder_votes,
                         options_.min_remainder_fraction * members.size());
    if (static_cast<double>(rest.size()) < needed) break;
    members = std::move(rest);
    rep = BestMember(members).first;
  }
  return primary;
}

GrownPatchPair GroupBuilder::TakeFinalPair(size_t gi) {
  Group& g = groups_[gi];
  GrownPatchPair pair = std::move(g.pair);
  if (g.contributions > 1 && !OverBudget()) {
    std::optional<GrownPatchPair> merged = GrowPatchPairCounted(
        net_, net_, pair.transform, g.cls, SeedsOf(Distinct(g.seeds)),
        reference_, diagonal_, options_, &work_, &test_);
    if (merged && merged->matches.a.size() >= pair.matches.a.size())
      pair = std::move(*merged);
  }
  return pair;
}

// The order clusters are validated in: highest priority, then largest
// first.
std::vector<int32_t> ValidationOrder(
    const std::vector<ClusterCandidate>& clusters) {
  std::vector<int32_t> order(clusters.size());
  for (size_t c = 0; c < clusters.size(); ++c) order[c] = static_cast<int32_t>(c);
  std::stable_sort(order.begin(), order.end(), [&](int32_t x, int32_t y) {
    if (clusters[x].priority != clusters[y].priority)
      return clusters[x].priority > clusters[y].priority;
    return clusters[x].members.size() > clusters[y].members.size();
  });
  return order;
}

// Net area per face.
std::vector<double> FaceAreas(const SampleNet& net) {
  std::vector<double> face_area;
  for (const SamplePoint& p : net.points) {
    if (p.face >= static_cast<int32_t>(face_area.size())) face_area.resize(p.face + 1, 0.0);
    if (p.face >= 0) face_area[p.face] += p.area;
  }
  return face_area;
}

// The symmetry of a group's final pair, or nullopt when its evidence or
// its patches are too small (ValidateClustersWithin's drop rules).
std::optional<Symmetry> KeptSymmetry(const SampleNet& net,
                                     const std::vector<Vote>& votes,
                                     const GrownPatchPair& pair,
                                     const std::vector<double>& face_area,
                                     double model_area,
                                     const ValidationOptions& options) {
  const double seed_radius = options.seed_radius * net.spacing;
  // Evidence from the pairing: a true symmetry maps many pairing points
  // of its patch onto partners; a chance fit only those near its seeds.
  // (Exact fits are exempt: on a surface of revolution every point has a
  // circle of equal partners, so each of its symmetries gets few votes.)
  const SupportCount support = CountSupport(net, votes, pair, seed_radius);
  const bool exact = pair.rms <= options.exact_rms_fraction *
                                     options.distance_tolerance * net.spacing;
  if (!exact && support.votes < options.min_support_density *
                                    static_cast<double>(support.pairing_points))
    return std::nullopt;
  Symmetry s = SymmetryFromPatchPair(net, net, pair, model_area);
  s.support = static_cast<int32_t>(support.votes);
  if (options.min_face_fill > 0.0) {
    std::vector<int32_t> faces = s.patch_a.faces;
    faces.insert(faces.end(), s.patch_b.faces.begin(), s.patch_b.faces.end());
    faces = Distinct(faces);
    double faces_area = 0.0;
    for (int32_t f : faces) faces_area += face_area[f];
    if (s.coverage * model_area < options.min_face_fill * faces_area)
      return std::nullopt;
  }
  const double min_area = options.min_patch_area_fraction * model_area;
  if (std::max(s.patch_a.area, s.patch_b.area) < min_area) return std::nullopt;
  if (std::max(s.patch_a.points, s.patch_b.points) <
      options.min_patch_points)
    return std::nullopt;
  return s;
}

// A kept symmetry, its correspondences and the group it came from.
struct Kept {
  Symmetry symmetry;
  PatchCorrespondence matches;
  int32_t group = -1;
};

// The kept symmetries by coverage (then support), numbered; each
// cluster's primary group mapped to its symmetry id.
void NumberKept(std::vector<Kept> kept, size_t group_count,
                const std::vector<int32_t>& primary, ValidationResult* result) {
  std::stable_sort(kept.begin(), kept.end(), [](const Kept& x, const Kept& y) {
    if (x.symmetry.coverage != y.symmetry.coverage)
      return x.symmetry.coverage > y.symmetry.coverage;
    return x.symmetry.support > y.symmetry.support;
  });
  std::vector<int32_t> id_of_group(group_count, -1);
  for (size_t i = 0; i < kept.size(); ++i) {
    kept[i].symmetry.id = static_cast<int32_t>(i);
    id_of_group[kept[i].group] = static_cast<int32_t>(i);
    result->symmetries.push_back(std::move(kept[i].symmetry));
    result->correspondences.push_back(std::move(kept[i].matches));
  }
  for (size_t c = 0; c < primary.size(); ++c)
    if (primary[c] >= 0) result->cluster_symmetry[c] = id_of_group[primary[c]];
}

}  // namespace

double TransformDiscrepancy(const RigidTransform& t1, const RigidTransform& t2,
                            const Box3& box) {
  if (box.IsEmpty()) return 0.0;
  double worst = 0.0;
  for (int c = 0; c < 8; ++c) {
    const Vec3 x((c & 1) ? box.max.x() : box.min.x(),
                 (c & 2) ? box.max.y() : box.min.y(),
                 (c & 4) ? box.max.z() : box.min.z());
    worst = std::max(worst, (t1.Apply(x) - t2.Apply(x)).norm());
  }
  return worst;
}

double NetArea(const SampleNet& net) {
  double area = 0.0;
  for (const SamplePoint& p : net.points) area += p.area;
  return area;
}

Symmetry SymmetryFromPatchPair(const SampleNet& a, const SampleNet& b,
                               const GrownPatchPair& pair, double model_area) {
  Symmetry s;
  s.params = pair.params;
  s.transform = pair.transform;
  const std::vector<int32_t> side_a = DistinctBelow(pair.matches.a, a.size());
  const std::vector<int32_t> side_b = DistinctBelow(pair.matches.b, b.size());
  s.patch_a = PatchOf(a, side_a);
  s.patch_b = PatchOf(b, side_b);
  s.support = pair.support;
  s.rms_deviation = pair.rms;
  if (model_area <= 0.0) return s;
  if (&a == &b) {
    std::vector<int32_t> both;
    std::set_union(side_a.begin(), side_a.end(), side_b.begin(), side_b.end(),
                   std::back_inserter(both));
    double area = 0.0;
    for (int32_t p : both) area += a.points[p].area;
    s.coverage = area / model_area;
  } else {
    s.coverage = s.patch_a.area / model_area;
  }
  return s;
}

ValidationResult ValidateClustersWithin(
    const SampleNet& net, const std::vector<Vote>& votes,
    const std::vector<ClusterCandidate>& clusters, const Vec3& reference,
    const Box3& box, const ValidationOptions& options) {
  assert(box.Diagonal() > 0.0);
  ValidationResult result;
  result.cluster_symmetry.assign(clusters.size(), -1);

  // Highest priority, then largest clusters first. A cluster whose
  // representative already agrees with a validated isometry joins it
  // without a growth of its own; otherwise it is grown, and joins the one
  // its refined isometry agrees with, if any.
  GroupBuilder builder(net, votes, reference, box, options);
  std::vector<int32_t> primary(clusters.size(), -1);  // group per cluster
  for (int32_t c : ValidationOrder(clusters))
    primary[c] = builder.AddCluster(clusters[c]);

  // Regrow merged groups from the first isometry with all their seeds,
  // then drop the symmetries too weak or too small to report.
  const double model_area = NetArea(net);
  const std::vector<double> face_area = FaceAreas(net);
  std::vector<Kept> kept;
  for (size_t gi = 0; gi < builder.group_count(); ++gi) {
    GrownPatchPair pair = builder.TakeFinalPair(gi);
    std::optional<Symmetry> s =
        KeptSymmetry(net, votes, pair, face_area, model_area, options);
    if (!s) continue;
    kept.push_back({*std::move(s), std::move(pair.matches),
                    static_cast<int32_t>(gi)});
  }
  result.budget_exhausted = builder.budget_exhausted();
  NumberKept(std::move(kept), builder.group_count(), primary, &result);
  return result;
}

}  // namespace isodex

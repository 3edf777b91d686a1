#include "core/detect.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <numeric>
#include <random>

#include <Eigen/Geometry>

namespace isodex {
namespace {

using Clock = std::chrono::steady_clock;
double Ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

// A cluster found by either method, in vote indices.
struct FoundCluster {
  IsometryClass cls;
  std::vector<int32_t> members;  // indices into the vote list
  int32_t medoid;                // index into the vote list
  double spread;
};

// Seeded subsample of `ids` (kept in order) of at most `limit` items.
std::vector<int32_t> Subsample(std::vector<int32_t> ids, int32_t limit, uint64_t seed) {
  if (static_cast<int32_t>(ids.size()) <= limit) return ids;
  std::mt19937_64 rng(seed);
  for (int32_t i = 0; i < limit; ++i) {
    const size_t j = i + rng() % (ids.size() - i);
    std::swap(ids[i], ids[j]);
  }
  ids.resize(limit);
  std::sort(ids.begin(), ids.end());
  return ids;
}

absl::StatusOr<std::vector<FoundCluster>> SpectralPerClass(const std::vector<Vote>& votes,
                                                           double diagonal,
                                                           const DetectOptions& options) {
  std::array<std::vector<int32_t>, kIsometryClassCount> by_class;
  for (int32_t i = 0; i < static_cast<int32_t>(votes.size()); ++i)
    by_class[static_cast<int>(votes[i].params.cls)].push_back(i);
  std::vector<FoundCluster> found;
  for (int c = 1; c < kIsometryClassCount; ++c) {
    const IsometryClass cls = static_cast<IsometryClass>(c);
    const std::vector<int32_t> ids =
        Subsample(by_class[c], options.max_votes_per_class, options.seed + c);
    if (ids.empty()) continue;
    ClusterProblem problem;
    problem.size = static_cast<int>(ids.size());
    problem.dimension = IsometryClassDimension(cls);
    // Distances are sums of terms in [0, 1]: the space's diameter is of the
    // order of 1 whatever the votes (see ClusterProblem::extent).
    problem.extent = 1.0;
    problem.distance = [&](int i, int j) {
      const Vote& a = votes[ids[i]];
      const Vote& b = votes[ids[j]];
      return IsometryDistance(a.params, a.midpoint, b.params, b.midpoint, diagonal);
    };
    if (problem.size > options.spectral.dense_limit) {
      problem.features.reserve(ids.size());
      for (int32_t id : ids)
        problem.features.push_back(IsometryFeatures(votes[id].params, votes[id].midpoint, diagonal));
    }
    SpectralOptions spectral = options.spectral;
    spectral.seed = options.seed + 101 * c;
    absl::StatusOr<Clustering> clustering = SpectralClusters(problem, spectral);
    if (!clustering.ok()) return clustering.status();
    int taken = 0;
    for (const Cluster& cl : clustering->clusters) {
      if (taken++ >= options.max_clusters_per_class) break;
      FoundCluster f{cls, {}, ids[cl.medoid], cl.spread};
      for (int m : cl.members) f.members.push_back(ids[m]);
      found.push_back(std::move(f));
    }
  }
  return found;
}

Eigen::VectorXd SixD(const Vote& v, double diagonal) {
  const Mat3& r = v.transform.rotation;
  const Mat3 proper = r.determinant() < 0 ? Mat3(-r) : r;
  const Eigen::AngleAxisd aa(proper);
  Eigen::VectorXd x(6);
  x.head<3>() = aa.axis() * (aa.angle() / M_PI);
  x.tail<3>() = v.transform.translation / diagonal;
  return x;
}

absl::StatusOr<std::vector<FoundCluster>> MeanShiftAll(const std::vector<Vote>& votes,
                                                       double diagonal,
                                                       const DetectOptions& options) {
  std::vector<int32_t> all(votes.size());
  std::iota(all.begin(), all.end(), 0);
  const std::vector<int32_t> ids =
      Subsample(all, options.max_votes_per_class * 3, options.seed);
  std::vector<Eigen::VectorXd> points;
  points.reserve(ids.size());
  for (int32_t id : ids) points.push_back(SixD(votes[id], diagonal));
  MeanShiftOptions ms;
  ms.bandwidth = options.meanshift_bandwidth;
  ms.seed_bin_size = ms.bandwidth / 2;
  absl::StatusOr<Clustering> clustering = MeanShiftClusters(points, ms);
  if (!clustering.ok()) return clustering.status();
  std::vector<FoundCluster> found;
  int taken = 0;
  for (const Cluster& cl : clustering->clusters) {
    if (taken++ >= options.max_clusters_per_class * 4) break;
    // The cluster's class is its medoid's: the 6-D space has no classes.
    FoundCluster f{votes[ids[cl.medoid]].params.cls, {}, ids[cl.medoid], cl.spread};
    for (int m : cl.members) f.members.push_back(ids[m]);
    found.push_back(std::move(f));
  }
  return found;
}

}  // namespace

absl::StatusOr<Detection> DetectSymmetries(const SampleNet& net, const ModelInfo& info,
                                           const DetectOptions& options, DetectTrace* trace) {
  Detection detection;
  detection.net_points = net.size();
  detection.pairing_points = static_cast<int32_t>(net.pairing.size());
  detection.spacing = net.spacing;
  detection.seed = options.seed;
  if (!(info.diagonal > 0.0)) return absl::InvalidArgumentError("model diagonal must be > 0");

  const auto t0 = Clock::now();
  std::vector<Vote> votes = ComputeVotesWithin(net, info.centroid, info.diagonal, options.votes);
  if (options.boundary_votes) {
    std::vector<Vote> edge_votes =
        ComputeBoundaryVotes(net, info.centroid, info.diagonal, options.boundary);
    votes.insert(votes.end(), edge_votes.begin(), edge_votes.end());
  }
  const int32_t continuous_dropped =
      options.drop_continuous_votes
          ? DropContinuousSelfMaps(net, info.faces, &votes, options.continuous)
          : 0;
  const auto t1 = Clock::now();

  absl::StatusOr<std::vector<FoundCluster>> found =
      options.clustering == ClusteringMethod::kSpectral
          ? SpectralPerClass(votes, info.diagonal, options)
          : MeanShiftAll(votes, info.diagonal, options);
  if (!found.ok()) return found.status();
  const auto t2 = Clock::now();

  // Per-class summaries.
  std::array<int32_t, kIsometryClassCount> class_votes{};
  for (const Vote& v : votes) class_votes[static_cast<int>(v.params.cls)]++;
  std::array<int32_t, kIsometryClassCount> class_index;
  class_index.fill(-1);
  for (int c = 1; c < kIsometryClassCount; ++c) {
    if (class_votes[c] == 0) continue;
    class_index[c] = static_cast<int32_t>(detection.classes.size());
    ClassClusters cc;
    cc.cls = static_cast<IsometryClass>(c);
    cc.votes = class_votes[c];
    detection.classes.push_back(cc);
  }

  std::vector<ClusterCandidate> candidates;
  candidates.reserve(found->size());
  for (const FoundCluster& f : *found) candidates.push_back({f.medoid, f.members});
  // Whole-part hypotheses: their seed votes are appended after the
  // clustered ones (indices past every cluster's) and validated first.
  AppendFaceHypotheses(net, info, options.hypotheses, &votes, &candidates);
  ValidationResult validated = ValidateClustersWithin(net, votes, candidates, info.centroid,
                                                      info.bbox, options.validation);
  detection.validation_truncated = validated.budget_exhausted;
  if (options.complete_symmetries)
    CompleteSymmetries(net, info.centroid, info.bbox, options.validation, &validated,
                       options.completion);

  std::array<int32_t, kIsometryClassCount> clustered{};
  for (size_t k = 0; k < found->size(); ++k) {
    const FoundCluster& f = (*found)[k];
    const int c = static_cast<int>(f.cls);
    clustered[c] += static_cast<int32_t>(f.members.size());
    if (class_index[c] < 0) continue;
    ClusterSummary s;
    s.representative = votes[f.medoid].params;
    s.size = static_cast<int32_t>(f.members.size());
    s.spread = f.spread;
    s.symmetry = k < validated.cluster_symmetry.size() ? validated.cluster_symmetry[k] : -1;
    detection.classes[class_index[c]].clusters.push_back(s);
  }
  for (ClassClusters& cc : detection.classes)
    cc.noise = std::max(0, cc.votes - clustered[static_cast<int>(cc.cls)]);

  // Keep the symmetries that move their patch (see DetectOptions::min_motion);
  // renumber them and the clusters that point at them.
  std::vector<int32_t> new_id(validated.symmetries.size(), -1);
  for (size_t i = 0; i < validated.symmetries.size(); ++i) {
    const PatchCorrespondence& c = validated.correspondences[i];
    if (c.a.empty()) continue;
    Vec3 centre = Vec3::Zero();
    for (int32_t q : c.a) centre += net.points[q].position;
    centre /= static_cast<double>(c.a.size());
    double motion = 0.0, radius2 = 0.0;
    const RigidTransform& t = validated.symmetries[i].transform;
    const bool reflection =
        validated.symmetries[i].params.cls == IsometryClass::kReflection;
    const Vec3 normal = validated.symmetries[i].params.plane_normal.normalized();
    for (int32_t q : c.a) {
      const Vec3& p = net.points[q].position;
      motion += (t.Apply(p) - p).norm();
      // A reflection moves points along its normal only: compare with the
      // patch's extent along it (a thin washer's mid-plane mirror moves
      // its points little against their distance from the axis).
      radius2 += reflection ? std::pow((p - centre).dot(normal), 2) : (p - centre).squaredNorm();
    }
    motion /= static_cast<double>(c.a.size());
    const double radius = std::sqrt(radius2 / static_cast<double>(c.a.size()));
    if (motion < options.min_motion * radius) continue;
    new_id[i] = static_cast<int32_t>(detection.symmetries.size());
    detection.symmetries.push_back(std::move(validated.symmetries[i]));
    detection.symmetries.back().id = new_id[i];
  }
  for (ClassClusters& cc : detection.classes)
    for (ClusterSummary& s : cc.clusters)
      if (s.symmetry >= 0) s.symmetry = new_id[s.symmetry];
  detection.groups = FindSymmetryGroups(detection.symmetries, info, options.groups);
  const auto t4 = Clock::now();
  detection.timings.pair_ms = Ms(t0, t1);
  detection.timings.cluster_ms = Ms(t1, t2);
  detection.timings.validate_ms = Ms(t2, t4);

  if (trace) {
    trace->cluster_of_vote.assign(votes.size(), -1);
    for (size_t k = 0; k < found->size(); ++k)
      for (int32_t m : (*found)[k].members) trace->cluster_of_vote[m] = static_cast<int32_t>(k);
    trace->votes = std::move(votes);
    trace->continuous_votes_dropped = continuous_dropped;
  }
  return detection;
}

}  // namespace isodex

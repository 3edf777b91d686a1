#include "core/face_hypotheses.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <limits>
#include <memory>
#include <set>

#include "core/point_grid.h"

namespace isodex {
namespace {

constexpr double kPi = 3.14159265358979323846;

bool Near(double x, double y, double relative, double absolute) {
  return std::abs(x - y) <= relative * std::max(std::abs(x), std::abs(y)) + absolute;
}

bool SameSignature(const FaceFeatures& a, const FaceFeatures& b, double h,
                   const FaceHypothesisOptions& o) {
  if (a.surface != b.surface || !(a.area > 0.0) || !(b.area > 0.0)) return false;
  if (!Near(a.area, b.area, o.relative_area_tolerance, 0.0)) return false;
  if (!Near(a.perimeter, b.perimeter, o.relative_length_tolerance, h)) return false;
  const double scale = std::sqrt(std::max({a.moments.maxCoeff(), b.moments.maxCoeff(), 0.0}));
  for (int k = 0; k < 3; ++k) {
    const double la = std::sqrt(std::max(0.0, a.moments[k]));
    const double lb = std::sqrt(std::max(0.0, b.moments[k]));
    if (std::abs(la - lb) > o.moment_tolerance * h + o.relative_moment_tolerance * scale)
      return false;
  }
  const double kfloor = o.curvature_tolerance / h;
  if (!Near(a.mean_k1, b.mean_k1, 0.05, kfloor) || !Near(a.mean_k2, b.mean_k2, 0.05, kfloor))
    return false;
  return true;
}

// Orthonormal frame from two non-parallel vectors (Gram-Schmidt), third
// column = first x second, times `hand`.
Mat3 FrameOf(const Vec3& u1, const Vec3& u2, double hand) {
  Mat3 f;
  f.col(0) = u1.normalized();
  f.col(1) = (u2 - u2.dot(f.col(0)) * f.col(0)).normalized();
  f.col(2) = hand * f.col(0).cross(f.col(1));
  return f;
}

double Discrepancy(const RigidTransform& t1, const RigidTransform& t2, const Box3& box) {
  return TransformDiscrepancy(t1, t2, box);
}

}  // namespace

std::vector<FaceFeatures> ComputeFaceFeatures(const SampleNet& net, const ModelInfo& info) {
  const size_t faces = std::max(net.face_count.size(), info.faces.size());
  std::vector<FaceFeatures> out(faces);
  std::vector<std::map<int32_t, double>> edges(faces);
  for (const BoundarySample& b : net.boundary)
    if (b.face >= 0 && static_cast<size_t>(b.face) < faces) edges[b.face][b.edge] = b.edge_length;
  for (size_t f = 0; f < faces; ++f) {
    FaceFeatures& ff = out[f];
    if (f < info.faces.size()) ff.surface = info.faces[f].surface;
    if (f >= net.face_count.size() || net.face_count[f] == 0) continue;
    const int32_t first = net.face_first[f], end = first + net.face_count[f];
    double w = 0.0;
    Vec3 c = Vec3::Zero();
    for (int32_t i = first; i < end; ++i) {
      const SamplePoint& p = net.points[i];
      w += p.area;
      c += p.area * p.position;
      ff.mean_k1 += p.area * p.k1;
      ff.mean_k2 += p.area * p.k2;
    }
    if (!(w > 0.0)) continue;
    c /= w;
    ff.mean_k1 /= w;
    ff.mean_k2 /= w;
    Mat3 m = Mat3::Zero();
    for (int32_t i = first; i < end; ++i) {
      const Vec3 d = net.points[i].position - c;
      m += net.points[i].area * d * d.transpose();
    }
    m /= w;
    const Eigen::SelfAdjointEigenSolver<Mat3> eig(m);
    ff.moments = eig.eigenvalues();
    ff.axes = eig.eigenvectors();
    ff.centroid = c;
    ff.area = f < info.faces.size() && info.faces[f].area > 0.0 ? info.faces[f].area : w;
    for (const auto& [edge, length] : edges[f]) ff.perimeter += length;
  }
  return out;
}

namespace {

// Faces with their signatures, equal-signature lists and a grid of face
// centroids, for the face-permutation test.
struct FaceTable {
  double h = 0.0;
  std::vector<FaceFeatures> feat;
  std::vector<int32_t> by_area;  // faces with area, ascending area
  std::vector<int32_t> by_size;  // the same, largest first
  std::vector<std::vector<int32_t>> same;  // sorted, each face in its own
  double total_area = 0.0;
  double radius = 0.0;  // centroid tolerance (model units)
  std::vector<Vec3> centroids;
  std::unique_ptr<PointGrid> grid;

  FaceTable(const SampleNet& net, const ModelInfo& info, const FaceHypothesisOptions& o) {
    h = net.spacing > 0.0 ? net.spacing : 1e-3 * info.diagonal;
    feat = ComputeFaceFeatures(net, info);
    const int32_t n = static_cast<int32_t>(feat.size());
    for (int32_t f = 0; f < n; ++f)
      if (feat[f].area > 0.0) by_area.push_back(f);
    std::sort(by_area.begin(), by_area.end(),
              [&](int32_t x, int32_t y) { return feat[x].area < feat[y].area; });
    same.resize(n);
    for (size_t i = 0; i < by_area.size(); ++i) {
      const int32_t f = by_area[i];
      same[f].push_back(f);
      for (size_t j = i + 1; j < by_area.size(); ++j) {
        const int32_t g = by_area[j];
        if (feat[g].area > feat[f].area * (1.0 + o.relative_area_tolerance)) break;
        if (SameSignature(feat[f], feat[g], h, o)) {
          same[f].push_back(g);
          same[g].push_back(f);
        }
      }
    }
    for (auto& list : same) std::sort(list.begin(), list.end());
    for (int32_t f : by_area) total_area += feat[f].area;
    by_size.assign(by_area.rbegin(), by_area.rend());
    centroids.assign(n, Vec3::Constant(1e300));
    for (int32_t f : by_area) centroids[f] = feat[f].centroid;
    radius = o.centroid_tolerance * h;
    grid = std::make_unique<PointGrid>(centroids, radius, by_area);
  }

  // The area T maps face-onto-face (centroid within radius of the centroid
  // of a face of equal signature), largest face first; -1 as soon as more
  // than `allowed` area failed.
  double MappedArea(const RigidTransform& t, double allowed) const {
    double mapped = 0.0, missed = 0.0;
    std::vector<int32_t> near;
    for (int32_t f : by_size) {
      grid->Within(t.Apply(feat[f].centroid), radius, &near);
      bool ok = false;
      for (int32_t g : near)
        if (std::binary_search(same[f].begin(), same[f].end(), g)) {
          ok = true;
          break;
        }
      (ok ? mapped : missed) += feat[f].area;
      if (missed > allowed) return -1.0;
    }
    return mapped;
  }
};

}  // namespace

double FaceMappedFraction(const SampleNet& net, const ModelInfo& info, const RigidTransform& t,
                          const FaceHypothesisOptions& options) {
  if (net.points.empty() || !(info.diagonal > 0.0)) return 0.0;
  const FaceTable table(net, info, options);
  if (!(table.total_area > 0.0)) return 0.0;
  return table.MappedArea(t, std::numeric_limits<double>::infinity()) / table.total_area;
}

std::vector<FaceHypothesis> FaceHypotheses(const SampleNet& net, const ModelInfo& info,
                                           const FaceHypothesisOptions& o) {
  std::vector<FaceHypothesis> out;
  if (!o.enabled || net.points.empty() || !(info.diagonal > 0.0)) return out;
  const FaceTable table(net, info, o);
  const double h = table.h;
  const std::vector<FaceFeatures>& feat = table.feat;
  const std::vector<int32_t>& by_area = table.by_area;
  const std::vector<int32_t>& by_size = table.by_size;
  const std::vector<std::vector<int32_t>>& same = table.same;
  const double total_area = table.total_area;
  const double radius = table.radius;
  const Vec3 c = info.centroid;
  if (!(total_area > 0.0)) return out;

  // Anchors.
  auto offset = [&](int32_t f) { return Vec3(feat[f].centroid - c); };
  int32_t f1 = -1;
  for (int32_t f : by_area) {
    if (offset(f).norm() < o.min_offset * h) continue;
    if (f1 < 0 || same[f].size() < same[f1].size() ||
        (same[f].size() == same[f1].size() && offset(f).norm() > offset(f1).norm()))
      f1 = f;
  }
  if (f1 < 0) return out;
  const Vec3 u1 = offset(f1);
  const double min_sin = std::sin(o.min_anchor_angle_deg * kPi / 180.0);
  int32_t f2 = -1;
  double f2_score = 0.0;
  for (int32_t f : by_area) {
    const Vec3 u = offset(f);
    if (u.norm() < o.min_offset * h) continue;
    const double sine = u.normalized().cross(u1.normalized()).norm();
    if (sine < min_sin) continue;
    const double score = u.norm() * sine;
    if (f2 < 0 || same[f].size() < same[f2].size() ||
        (same[f].size() == same[f2].size() && score > f2_score))
      f2 = f, f2_score = score;
  }

  // Candidate rotations about the centroid: (u1, u2) -> (w1, w2).
  std::vector<std::pair<Vec3, Vec3>> images;
  Vec3 u2 = Vec3::Zero();
  if (f2 >= 0) {
    u2 = offset(f2);
    for (int32_t g1 : same[f1])
      for (int32_t g2 : same[f2])
        if (g1 != g2 || f1 == f2) images.push_back({offset(g1), offset(g2)});
  } else {
    // Fallback: an axis of f1's second moments with a distinct eigenvalue,
    // not along u1.
    const FaceFeatures& a = feat[f1];
    const double tol = o.moment_tolerance * h * h + 0.05 * a.moments.maxCoeff();
    for (int k = 0; k < 3 && u2.isZero(); ++k) {
      bool distinct = true;
      for (int j = 0; j < 3; ++j)
        if (j != k && std::abs(a.moments[j] - a.moments[k]) <= tol) distinct = false;
      const Vec3 axis = a.axes.col(k);
      if (distinct && axis.cross(u1.normalized()).norm() >= min_sin) {
        u2 = axis * u1.norm();
        for (int32_t g1 : same[f1])
          for (double sign : {1.0, -1.0})
            images.push_back({offset(g1), sign * feat[g1].axes.col(k) * u1.norm()});
      }
    }
  }
  if (u2.isZero()) return out;

  auto mapped_area = [&](const RigidTransform& t) {
    return table.MappedArea(t, (1.0 - o.min_mapped_area_fraction) * total_area);
  };

  const Mat3 fu_direct = FrameOf(u1, u2, 1.0);
  struct Scored {
    RigidTransform t;
    double area;
  };
  std::vector<Scored> accepted;
  int32_t enumerated = 0;
  const Box3& box = info.bbox;
  const double merge = 0.01 * info.diagonal;
  for (const auto& [w1, w2] : images) {
    if (enumerated >= o.max_candidates) break;
    if (std::abs(w1.norm() - u1.norm()) > radius || std::abs(w2.norm() - u2.norm()) > radius)
      continue;
    const double cu = u1.normalized().dot(u2.normalized());
    const double cw = w1.normalized().dot(w2.normalized());
    if (std::abs(cu - cw) > 0.1 || w1.normalized().cross(w2.normalized()).norm() < 0.5 * min_sin)
      continue;
    for (double hand : {1.0, -1.0}) {
      ++enumerated;
      RigidTransform t;
      t.rotation = FrameOf(w1, w2, hand) * fu_direct.transpose();
      t.translation = c - t.rotation * c;
      if (Discrepancy(t, RigidTransform{}, box) <= merge) continue;
      bool duplicate = false;
      for (const Scored& s : accepted)
        if (Discrepancy(t, s.t, box) <= merge) duplicate = true;
      if (duplicate) continue;
      const double area = mapped_area(t);
      if (area < 0.0) continue;
      accepted.push_back({t, area});
    }
  }
  std::stable_sort(accepted.begin(), accepted.end(),
                   [](const Scored& x, const Scored& y) { return x.area > y.area; });
  if (static_cast<int32_t>(accepted.size()) > o.max_hypotheses)
    accepted.resize(std::max<int32_t>(0, o.max_hypotheses));

  // Seed points: the point nearest the centroid of each of the largest
  // faces (then more points of the largest face when there are few faces).
  std::vector<int32_t> seed_points;
  for (int32_t f : by_size) {
    if (static_cast<int32_t>(seed_points.size()) >= o.seeds_per_hypothesis) break;
    const int32_t first = net.face_first[f], end = first + net.face_count[f];
    int32_t best = -1;
    double best_d = 0.0;
    for (int32_t i = first; i < end; ++i) {
      const double d = (net.points[i].position - feat[f].centroid).squaredNorm();
      if (best < 0 || d < best_d) best = i, best_d = d;
    }
    if (best >= 0) seed_points.push_back(best);
  }
  if (!by_size.empty() && static_cast<int32_t>(seed_points.size()) < o.seeds_per_hypothesis) {
    const int32_t f = by_size.front();
    const int32_t count = net.face_count[f];
    const int32_t extra = o.seeds_per_hypothesis - static_cast<int32_t>(seed_points.size());
    for (int32_t k = 0; k < extra && count > 0; ++k)
      seed_points.push_back(net.face_first[f] + static_cast<int32_t>(
                                                    (static_cast<int64_t>(k) * count) / extra));
  }
  std::vector<Vec3> positions(net.points.size());
  for (size_t i = 0; i < net.points.size(); ++i) positions[i] = net.points[i].position;
  const PointGrid points(positions, o.seed_tolerance * h);
  const double cos30 = std::cos(30.0 * kPi / 180.0);
  for (const Scored& s : accepted) {
    FaceHypothesis hyp;
    hyp.transform = s.t;
    hyp.params = ClassifyIsometry(s.t, c, info.diagonal, o.classify);
    if (hyp.params.cls == IsometryClass::kIdentity) continue;
    for (int32_t a : seed_points) {
      const int32_t b = points.Nearest(s.t.Apply(positions[a]), o.seed_tolerance * h);
      if (b < 0) continue;
      const double agree = (s.t.rotation * net.points[a].normal).dot(net.points[b].normal);
      const bool signed_normals = net.points[a].oriented && net.points[b].oriented;
      if ((signed_normals ? agree : std::abs(agree)) < cos30) continue;
      Vote v;
      v.a = a;
      v.b = b;
      v.transform = s.t;
      v.params = hyp.params;
      v.midpoint = 0.5 * (positions[a] + positions[b]);
      v.orientation_ambiguity = 0.0;
      hyp.seeds.push_back(v);
    }
    if (hyp.seeds.size() >= 3) out.push_back(std::move(hyp));
  }
  return out;
}

int32_t AppendFaceHypotheses(const SampleNet& net, const ModelInfo& info,
                             const FaceHypothesisOptions& options, std::vector<Vote>* votes,
                             std::vector<ClusterCandidate>* candidates) {
  const std::vector<FaceHypothesis> hyps = FaceHypotheses(net, info, options);
  for (const FaceHypothesis& h : hyps) {
    ClusterCandidate cand;
    cand.representative = static_cast<int32_t>(votes->size());
    for (const Vote& v : h.seeds) {
      cand.members.push_back(static_cast<int32_t>(votes->size()));
      votes->push_back(v);
    }
    cand.priority = options.priority;
    candidates->push_back(std::move(cand));
  }
  return static_cast<int32_t>(hyps.size());
}

}  // namespace isodex

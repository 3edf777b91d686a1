#include "core/face_votes.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <tuple>

#include <Eigen/Eigenvalues>

namespace isodex {
namespace {

// Point ids of each face (faces < 0 left out), by face.
std::map<int32_t, std::vector<int32_t>> PointsByFace(const SampleNet& net) {
  std::map<int32_t, std::vector<int32_t>> out;
  for (int32_t i = 0; i < net.size(); ++i)
    if (net.points[i].face >= 0) out[net.points[i].face].push_back(i);
  return out;
}

// Any unit vector perpendicular to unit n.
Vec3 Perpendicular(const Vec3& n) {
  const Vec3 seed = std::abs(n.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  return n.cross(seed).normalized();
}

// The skewness of the weighted points along unit e (about c), in units of
// `radius`; 0 when radius is 0.
double Skewness(const SampleNet& net, const std::vector<int32_t>& ids, const Vec3& c,
                const Vec3& e, double radius, double total) {
  if (radius <= 0 || total <= 0) return 0.0;
  double s = 0.0;
  for (int32_t i : ids) {
    const SamplePoint& p = net.points[i];
    const double x = (p.position - c).dot(e);
    s += p.area * x * x * x;
  }
  return s / total / (radius * radius * radius);
}

// The frame of one face's points, when the face is planar with distinct
// in-plane moments.
std::optional<PlanarFaceFrame> FrameOf(const SampleNet& net, int32_t face,
                                       const std::vector<int32_t>& ids,
                                       const FaceVoteOptions& options) {
  double total = 0.0;
  Vec3 mean_normal = Vec3::Zero(), c = Vec3::Zero();
  bool oriented = true;
  for (int32_t i : ids) {
    const SamplePoint& p = net.points[i];
    total += p.area;
    mean_normal += p.area * p.normal;
    c += p.area * p.position;
    oriented = oriented && p.oriented;
  }
  if (!(total > 0)) return std::nullopt;
  mean_normal /= total;
  if (mean_normal.norm() < options.planar_mean_normal) return std::nullopt;
  const Vec3 n = mean_normal.normalized();
  c /= total;
  const Vec3 u = Perpendicular(n), v = n.cross(u);
  Eigen::Matrix2d m = Eigen::Matrix2d::Zero();
  for (int32_t i : ids) {
    const SamplePoint& p = net.points[i];
    const Eigen::Vector2d d((p.position - c).dot(u), (p.position - c).dot(v));
    m += p.area * d * d.transpose();
  }
  m /= total;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(m);  // ascending
  const double major = std::sqrt(std::max(0.0, eig.eigenvalues()(1)));
  const double minor = std::sqrt(std::max(0.0, eig.eigenvalues()(0)));
  if (!(major > 0) || major - minor < options.degenerate_gap * major) return std::nullopt;
  Vec3 e1 = (eig.eigenvectors()(0, 1) * u + eig.eigenvectors()(1, 1) * v).normalized();
  Vec3 e2 = n.cross(e1);
  PlanarFaceFrame f;
  f.face = face;
  f.area = total;
  f.centroid = c;
  f.radius[0] = major;
  f.radius[1] = minor;
  f.oriented = oriented;
  Vec3* axes[2] = {&e1, &e2};
  for (int k = 0; k < 2; ++k) {
    const double s = Skewness(net, ids, c, *axes[k], f.radius[k], total);
    if (std::abs(s) <= options.skew_threshold) continue;
    f.skew_sign[k] = 1;
    if (s < 0) *axes[k] = -*axes[k];
  }
  f.axes.col(0) = e1;
  f.axes.col(1) = e2;
  f.axes.col(2) = n;
  double best = std::numeric_limits<double>::infinity();
  for (int32_t i : ids) {
    const double d = (net.points[i].position - c).squaredNorm();
    if (d < best) best = d, f.anchor = i;
  }
  return f;
}

// How far apart two frames' signatures are (0: equal), or -1 when they do
// not pair.
double SignatureGap(const PlanarFaceFrame& a, const PlanarFaceFrame& b, double h,
                    const FaceVoteOptions& options) {
  const double area = std::max(a.area, b.area);
  const double da = std::abs(a.area - b.area);
  if (da > options.area_tolerance * area) return -1.0;
  double gap = da / area;
  for (int k = 0; k < 2; ++k) {
    const double r = std::max(a.radius[k], b.radius[k]);
    const double dr = std::abs(a.radius[k] - b.radius[k]);
    if (dr > options.moment_tolerance * r + options.moment_spacing * h) return -1.0;
    gap += dr / r;
  }
  return gap;
}

// A seeded tie-breaker for the pair (fa, fb).
uint64_t PairHash(uint64_t seed, int32_t fa, int32_t fb) {
  uint64_t x = seed * 0x9E3779B97F4A7C15ull ^ (static_cast<uint64_t>(fa) << 32 |
                                                 static_cast<uint32_t>(fb));
  x ^= x >> 33;
  x *= 0xff51afd7ed558ccdull;
  x ^= x >> 33;
  return x;
}

// The sign choices of frame axis k: +1 when both faces fix it, both signs
// otherwise (the normal: both when either face is unoriented).
std::vector<double> AxisSigns(const PlanarFaceFrame& a, const PlanarFaceFrame& b, int k) {
  const bool fixed = k < 2 ? (a.skew_sign[k] != 0 && b.skew_sign[k] != 0)
                           : (a.oriented && b.oriented);
  return fixed ? std::vector<double>{1.0} : std::vector<double>{1.0, -1.0};
}

// b's point of `ids` nearest x.
int32_t NearestOf(const SampleNet& b, const std::vector<int32_t>& ids, const Vec3& x) {
  int32_t best = -1;
  double bd = std::numeric_limits<double>::infinity();
  for (int32_t j : ids) {
    const double d = (b.points[j].position - x).squaredNorm();
    if (d < bd) bd = d, best = j;
  }
  return best;
}

}  // namespace

std::vector<PlanarFaceFrame> PlanarFaceFrames(const SampleNet& net, bool umbilic_only,
                                              const FaceVoteOptions& options) {
  std::vector<PlanarFaceFrame> out;
  for (const auto& [face, ids] : PointsByFace(net)) {
    if (static_cast<int32_t>(ids.size()) < options.min_points) continue;
    if (umbilic_only &&
        std::any_of(ids.begin(), ids.end(), [&](int32_t i) { return !net.points[i].umbilic; }))
      continue;
    if (std::optional<PlanarFaceFrame> f = FrameOf(net, face, ids, options)) out.push_back(*f);
  }
  return out;
}

std::vector<Vote> FaceVotesBetween(const SampleNet& a, const std::vector<PlanarFaceFrame>& fa,
                                   const SampleNet& b, const std::vector<PlanarFaceFrame>& fb,
                                   const Vec3& reference, double diagonal,
                                   const FaceVoteOptions& options) {
  std::vector<Vote> votes;
  if (fa.empty() || fb.empty()) return votes;
  const double h = std::max(a.spacing, b.spacing);
  const std::map<int32_t, std::vector<int32_t>> b_faces = PointsByFace(b);
  std::vector<std::tuple<double, uint64_t, int32_t>> partners;
  for (const PlanarFaceFrame& x : fa) {
    partners.clear();
    for (int32_t k = 0; k < static_cast<int32_t>(fb.size()); ++k) {
      const double gap = SignatureGap(x, fb[k], h, options);
      if (gap >= 0) partners.emplace_back(gap, PairHash(options.seed, x.face, fb[k].face), k);
    }
    const size_t keep = std::min<size_t>(partners.size(), std::max(0, options.max_partners));
    std::partial_sort(partners.begin(), partners.begin() + keep, partners.end());
    for (size_t p = 0; p < keep; ++p) {
      const PlanarFaceFrame& y = fb[std::get<2>(partners[p])];
      const std::vector<int32_t>& y_ids = b_faces.at(y.face);
      for (double s0 : AxisSigns(x, y, 0))
        for (double s1 : AxisSigns(x, y, 1))
          for (double s2 : AxisSigns(x, y, 2)) {
            Vote v;
            v.transform.rotation = y.axes * Vec3(s0, s1, s2).asDiagonal() * x.axes.transpose();
            v.transform.translation = y.centroid - v.transform.rotation * x.centroid;
            v.params = ClassifyIsometry(v.transform, reference, diagonal, options.classify);
            if (v.params.cls == IsometryClass::kIdentity) continue;
            v.a = x.anchor;
            v.b = NearestOf(b, y_ids, v.transform.Apply(a.points[x.anchor].position));
            v.midpoint = 0.5 * (a.points[v.a].position + b.points[v.b].position);
            votes.push_back(v);
          }
    }
  }
  return votes;
}

}  // namespace isodex

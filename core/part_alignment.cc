#include "core/part_alignment.h"

#include <algorithm>
#include <array>
#include <cmath>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

namespace isodex {
namespace {

// The maps in frame coordinates that keep axis k (up to sign) and turn the
// other two by every multiple of step_deg, as rotations or reflections of
// their plane: both handednesses.
std::vector<Mat3> AboutAxis(int k, double step_deg) {
  const int steps = std::max(1, static_cast<int>(std::lround(360.0 / step_deg)));
  const int i = (k + 1) % 3, j = (k + 2) % 3;
  std::vector<Mat3> out;
  for (int s = 0; s < steps; ++s) {
    const double th = 2.0 * M_PI * s / steps;
    const double c = std::cos(th), sn = std::sin(th);
    for (int reflect = 0; reflect < 2; ++reflect)
      for (double sk : {1.0, -1.0}) {
        Mat3 m = Mat3::Zero();
        // Rotation (c -s; s c) or reflection (c s; s -c) of the (i, j) plane.
        m(i, i) = c;
        m(j, i) = sn;
        m(i, j) = reflect ? sn : -sn;
        m(j, j) = reflect ? -c : c;
        m(k, k) = sk;
        out.push_back(m);
      }
  }
  return out;
}

// A fixed near-uniform set of rotations and their mirror images: axes on a
// Fibonacci sphere, angles in steps of 20 degrees.
std::vector<Mat3> AllRotations() {
  constexpr int kAxes = 50, kAngles = 18;
  std::vector<Mat3> out;
  out.push_back(Mat3::Identity());
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  for (int a = 0; a < kAxes; ++a) {
    const double z = 1.0 - (a + 0.5) * (2.0 / kAxes);
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    const Vec3 axis(r * std::cos(golden * a), r * std::sin(golden * a), z);
    for (int s = 1; s < kAngles; ++s)
      out.push_back(Eigen::AngleAxisd(2.0 * M_PI * s / kAngles, axis).toRotationMatrix());
  }
  const size_t direct = out.size();
  for (size_t m = 0; m < direct; ++m) out.push_back(out[m] * Vec3(1, 1, -1).asDiagonal());
  return out;
}

std::vector<Mat3> SignChoices() {
  std::vector<Mat3> out;
  for (int s = 0; s < 8; ++s)
    out.push_back(Vec3((s & 1) ? -1.0 : 1.0, (s & 2) ? -1.0 : 1.0, (s & 4) ? -1.0 : 1.0)
                      .asDiagonal());
  return out;
}

// The images of a's centroid and of three points one diagonal-ish away:
// two maps are the same alignment when these agree within a distance.
std::array<Vec3, 4> Anchors(const RigidTransform& t, const InertiaFrame& f, double reach) {
  return {t.Apply(f.centroid), t.Apply(f.centroid + reach * Vec3::UnitX()),
          t.Apply(f.centroid + reach * Vec3::UnitY()), t.Apply(f.centroid + reach * Vec3::UnitZ())};
}

// t maps p's normal within acos(cos_max) of q's; either sign when one of
// them is unoriented.
bool NormalsAgree(const SamplePoint& p, const SamplePoint& q, const RigidTransform& t,
                  double cos_max) {
  const double c = t.ApplyLinear(p.normal).dot(q.normal);
  return (p.oriented && q.oriented ? c : std::abs(c)) >= cos_max;
}

bool SameAlignment(const std::array<Vec3, 4>& x, const std::array<Vec3, 4>& y, double tol) {
  for (int k = 0; k < 4; ++k)
    if ((x[k] - y[k]).norm() > tol) return false;
  return true;
}

}  // namespace

InertiaFrame InertiaOf(const SampleNet& net) {
  InertiaFrame f;
  double area = 0.0;
  for (const SamplePoint& p : net.points) {
    f.centroid += p.area * p.position;
    area += p.area;
  }
  if (!(area > 0)) return f;
  f.centroid /= area;
  Mat3 m = Mat3::Zero();
  for (const SamplePoint& p : net.points) {
    const Vec3 d = p.position - f.centroid;
    m += p.area * d * d.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Mat3> eigen(m / area);
  f.axes = eigen.eigenvectors();
  f.moments = eigen.eigenvalues();
  return f;
}

std::vector<RigidTransform> AlignmentCandidates(const SampleNet& a, const SampleNet& b,
                                                const AlignmentOptions& options) {
  const InertiaFrame fa = InertiaOf(a), fb = InertiaOf(b);
  // Degeneracy from both frames: a copy's moments are the original's.
  const Vec3 m = 0.5 * (fa.moments + fb.moments);
  const double top = std::max(m(2), 1e-300);
  const bool low = (m(1) - m(0)) <= options.degenerate_gap * top;
  const bool high = (m(2) - m(1)) <= options.degenerate_gap * top;
  std::vector<Mat3> maps;
  if (low && high) maps = AllRotations();
  else if (low) maps = AboutAxis(2, options.angle_step_deg);
  else if (high) maps = AboutAxis(0, options.angle_step_deg);
  else maps = SignChoices();
  std::vector<RigidTransform> direct, indirect;
  for (const Mat3& mm : maps) {
    RigidTransform t;
    t.rotation = fb.axes * mm * fa.axes.transpose();
    t.translation = fb.centroid - t.rotation * fa.centroid;
    (t.rotation.determinant() > 0 ? direct : indirect).push_back(t);
  }
  direct.insert(direct.end(), indirect.begin(), indirect.end());
  return direct;
}

double AlignmentScore(const SampleNet& a, const SampleNet& b, const PointGrid& b_grid,
                      const RigidTransform& t, double h, const AlignmentOptions& options) {
  const int32_t n = a.size();
  if (n == 0) return 0.0;
  const int32_t step = std::max<int32_t>(1, n / std::max(1, options.score_points));
  const double cos_max = std::cos(options.normal_tolerance_deg * M_PI / 180.0);
  int32_t tried = 0, hit = 0;
  for (int32_t i = 0; i < n; i += step) {
    ++tried;
    const int32_t j = b_grid.Nearest(t.Apply(a.points[i].position), options.score_radius * h);
    if (j >= 0 && NormalsAgree(a.points[i], b.points[j], t, cos_max)) ++hit;
  }
  return static_cast<double>(hit) / tried;
}

RigidTransform RefineByIcp(const SampleNet& a, const SampleNet& b, const PointGrid& b_grid,
                           RigidTransform t, double h) {
  const int32_t n = a.size();
  const int32_t step = std::max(1, n / 2000);
  const double cos_max = std::cos(30.0 * M_PI / 180.0);
  for (int iter = 0; iter < 6; ++iter) {
    const double radius = iter < 2 ? 2.0 * h : 1.0 * h;
    Eigen::Matrix<double, 6, 6> ata = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> atb = Eigen::Matrix<double, 6, 1>::Zero();
    int32_t used = 0;
    for (int32_t i = 0; i < n; i += step) {
      const Vec3 x = t.Apply(a.points[i].position);
      const int32_t j = b_grid.Nearest(x, radius);
      if (j < 0) continue;
      const Vec3& nb = b.points[j].normal;
      if (!NormalsAgree(a.points[i], b.points[j], t, cos_max)) continue;
      const double r = (x - b.points[j].position).dot(nb);
      Eigen::Matrix<double, 6, 1> jac;
      jac << x.cross(nb), nb;
      ata += jac * jac.transpose();
      atb -= jac * r;
      ++used;
    }
    if (used < 6) break;
    ata.diagonal().array() += 1e-9 * std::max(1.0, ata.diagonal().maxCoeff());
    const Eigen::Matrix<double, 6, 1> d = ata.ldlt().solve(atb);
    const Vec3 w = d.head<3>();
    RigidTransform u;
    if (w.norm() > 0) u.rotation = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
    u.translation = d.tail<3>();
    t = u.Compose(t);
    if (w.norm() < 1e-9 && d.tail<3>().norm() < 1e-6 * h) break;
  }
  return t;
}

std::vector<ScoredAlignment> RankedAlignments(const SampleNet& a, const SampleNet& b,
                                              const PointGrid& b_grid, double h, bool direct,
                                              bool indirect, const AlignmentOptions& options) {
  const InertiaFrame fa = InertiaOf(a);
  const double reach = std::sqrt(std::max(fa.moments.sum(), 0.0));
  std::vector<ScoredAlignment> hand[2];
  for (const RigidTransform& t : AlignmentCandidates(a, b, options)) {
    const int k = t.rotation.determinant() < 0 ? 1 : 0;
    if (!(k ? indirect : direct)) continue;
    hand[k].push_back({t, AlignmentScore(a, b, b_grid, t, h, options)});
  }
  std::vector<ScoredAlignment> out;
  const auto better = [](const ScoredAlignment& x, const ScoredAlignment& y) {
    return x.score > y.score;
  };
  for (std::vector<ScoredAlignment>& scored : hand) {
    std::stable_sort(scored.begin(), scored.end(), better);
    if (static_cast<int32_t>(scored.size()) > options.refine_per_hand)
      scored.resize(options.refine_per_hand);
    for (ScoredAlignment& s : scored) {
      s.transform = RefineByIcp(a, b, b_grid, s.transform, h);
      s.score = AlignmentScore(a, b, b_grid, s.transform, h, options);
    }
    std::stable_sort(scored.begin(), scored.end(), better);
    std::vector<std::array<Vec3, 4>> kept;
    for (const ScoredAlignment& s : scored) {
      if (static_cast<int32_t>(kept.size()) >= options.keep_per_hand) break;
      const std::array<Vec3, 4> x = Anchors(s.transform, fa, reach);
      bool dup = false;
      for (const auto& y : kept) dup = dup || SameAlignment(x, y, 2.0 * h);
      if (dup) continue;
      kept.push_back(x);
      out.push_back(s);
    }
  }
  return out;
}

}  // namespace isodex

#include "eval/sampled_surface.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

namespace isodex {
namespace {

constexpr int64_t kMaxCells = int64_t{1} << 22;

}  // namespace

SampledSurface::SampledSurface(const SampleNet& net, double tolerance, double normal_tolerance_deg,
                               uint64_t seed)
    : net_(net),
      tolerance_(tolerance),
      cos_normal_(std::cos(normal_tolerance_deg * 3.14159265358979323846 / 180.0)) {
  std::vector<double> spacing;
  Box3 box;
  for (const SamplePoint& p : net.points) {
    area_ += p.area;
    spacing.push_back(std::sqrt(std::max(0.0, p.area)));
    box.Add(p.position);
  }
  // The local spacing is sqrt(area) of a point; 1.5 times a high
  // percentile of it reaches a sample of the right face from any point of
  // the surface, trimmed borders included.
  double h = net.spacing;
  if (!spacing.empty()) {
    const size_t k = spacing.size() * 9 / 10;
    std::nth_element(spacing.begin(), spacing.begin() + k, spacing.end());
    h = std::max(h, spacing[k]);
  }
  reach_ = 1.5 * h;
  if (!(reach_ + tolerance_ > 0.0)) reach_ = 1.0;
  BuildGrid(box);
  order_.resize(net.points.size());
  std::iota(order_.begin(), order_.end(), 0);
  std::mt19937_64 rng(seed);
  std::shuffle(order_.begin(), order_.end(), rng);
}

bool SampledSurface::Contains(const Vec3& x, const Vec3& m, double tolerance) const {
  const Eigen::Vector3d g = (x - origin_) / cell_;
  const int64_t cx = static_cast<int64_t>(std::floor(g.x()));
  const int64_t cy = static_cast<int64_t>(std::floor(g.y()));
  const int64_t cz = static_cast<int64_t>(std::floor(g.z()));
  if (cx < -1 || cy < -1 || cz < -1 || cx > dims_[0] || cy > dims_[1] || cz > dims_[2])
    return false;
  if (InCell(cx, cy, cz, x, m, tolerance)) return true;
  for (int64_t ix = cx - 1; ix <= cx + 1; ++ix)
    for (int64_t iy = cy - 1; iy <= cy + 1; ++iy)
      for (int64_t iz = cz - 1; iz <= cz + 1; ++iz)
        if ((ix != cx || iy != cy || iz != cz) && InCell(ix, iy, iz, x, m, tolerance)) return true;
  return false;
}

double SampledSurface::Coverage(const RigidTransform& t, double min_coverage,
                                bool early_stop) const {
  if (order_.empty() || !(area_ > 0.0)) return 0.0;
  const double budget = (1.0 - min_coverage) * area_;
  double failed = 0.0, visited = 0.0;
  for (size_t n = 0; n < order_.size(); ++n) {
    const SamplePoint& p = net_.points[order_[n]];
    visited += p.area;
    if (!Contains(t.Apply(p.position), t.ApplyLinear(p.normal), tolerance_)) failed += p.area;
    if (!early_stop) continue;
    if (failed > budget) return std::clamp(1.0 - failed / area_, 0.0, min_coverage - 1e-9);
    if ((n + 1 == 64 && failed > 0.5 * visited) || (n + 1 == 256 && failed > 0.25 * visited))
      return std::clamp(1.0 - failed / visited, 0.0, min_coverage - 1e-9);
  }
  return std::clamp(1.0 - failed / area_, 0.0, 1.0);
}

bool SampledSurface::Refine(const Mat3& linear, double promising, double max_shift,
                            Vec3* point) const {
  const Vec3 start = *point;
  const Mat3 move = Mat3::Identity() - linear;
  Vec3 q = start;
  const std::array<double, 5> scales = {10.0, 10.0, 5.0, 2.5, 1.5};
  for (size_t round = 0; round < scales.size(); ++round) {
    const double scale = scales[round];
    const bool gate = round == 0 && order_.size() > 128;
    const size_t count = std::min<size_t>(gate ? 128 : 2048, order_.size());
    const RigidTransform t{linear, q - linear * q};
    Mat3 a = Mat3::Zero();
    Vec3 b = Vec3::Zero();
    double in = 0.0, all = 0.0;
    for (size_t n = 0; n < count; ++n) {
      const SamplePoint& p = net_.points[order_[n]];
      all += p.area;
      double r = 0.0;
      Vec3 m = Vec3::Zero();
      if (!Residual(t.Apply(p.position), t.ApplyLinear(p.normal), scale * tolerance_, &r, &m))
        continue;
      in += p.area;
      const Vec3 g = move.transpose() * m;
      a += p.area * g * g.transpose();
      b -= p.area * r * g;
    }
    if (gate) {
      if (!(all > 0.0) || in < promising * all) return false;
      continue;  // the next round, with 10 tolerances again, moves the point
    }
    if (!(all > 0.0) || in < 0.5 * all) return false;
    Eigen::JacobiSVD<Mat3> svd(a, Eigen::ComputeFullU | Eigen::ComputeFullV);
    svd.setThreshold(1e-6);
    q += svd.solve(b);
    if ((q - start).norm() > max_shift) return false;
  }
  if ((q - start).norm() < 1e-3 * tolerance_) return false;
  *point = q;
  return true;
}

void SampledSurface::BuildGrid(const Box3& box) {
  origin_ = box.IsEmpty() ? Vec3::Zero() : box.min;
  const Vec3 extent = box.IsEmpty() ? Vec3::Zero() : Vec3(box.max - box.min);
  cell_ = reach_ + 3.0 * tolerance_;
  auto count = [&](double c) { return (extent / c).array().floor().cast<int64_t>() + 1; };
  while (count(cell_).prod() > kMaxCells) cell_ *= 1.25;
  const Eigen::Array<int64_t, 3, 1> n = count(cell_);
  dims_ = {n[0], n[1], n[2]};
  std::vector<int64_t> key(net_.points.size());
  cell_start_.assign(n.prod() + 1, 0);
  for (size_t i = 0; i < net_.points.size(); ++i) {
    const Vec3 g = (net_.points[i].position - origin_) / cell_;
    const int64_t cx = std::clamp<int64_t>(static_cast<int64_t>(g.x()), 0, n[0] - 1);
    const int64_t cy = std::clamp<int64_t>(static_cast<int64_t>(g.y()), 0, n[1] - 1);
    const int64_t cz = std::clamp<int64_t>(static_cast<int64_t>(g.z()), 0, n[2] - 1);
    key[i] = (cx * n[1] + cy) * n[2] + cz;
    ++cell_start_[key[i] + 1];
  }
  for (size_t c = 1; c < cell_start_.size(); ++c) cell_start_[c] += cell_start_[c - 1];
  patches_.resize(net_.points.size());
  std::vector<int32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
  for (size_t i = 0; i < net_.points.size(); ++i) {
    const SamplePoint& p = net_.points[i];
    patches_[fill[key[i]]++] = {p.position, p.normal, p.t1, p.t2, p.k1, p.k2};
  }
}

bool SampledSurface::Residual(const Vec3& x, const Vec3& m, double bound, double* r,
                              Vec3* normal) const {
  const Eigen::Vector3d g = (x - origin_) / cell_;
  const int64_t cx = static_cast<int64_t>(std::floor(g.x()));
  const int64_t cy = static_cast<int64_t>(std::floor(g.y()));
  const int64_t cz = static_cast<int64_t>(std::floor(g.z()));
  const double reach2 = (reach_ + bound) * (reach_ + bound);
  bool found = false;
  for (int64_t ix = std::max<int64_t>(cx - 1, 0); ix <= std::min(cx + 1, dims_[0] - 1); ++ix)
    for (int64_t iy = std::max<int64_t>(cy - 1, 0); iy <= std::min(cy + 1, dims_[1] - 1); ++iy)
      for (int64_t iz = std::max<int64_t>(cz - 1, 0); iz <= std::min(cz + 1, dims_[2] - 1); ++iz) {
        const int64_t c = (ix * dims_[1] + iy) * dims_[2] + iz;
        for (int32_t j = cell_start_[c]; j < cell_start_[c + 1]; ++j) {
          if ((patches_[j].position - x).squaredNorm() > reach2) continue;
          double rj;
          Vec3 nj;
          if (!PatchResidual(patches_[j], x, &rj, &nj) || std::abs(rj) > bound ||
              std::abs(nj.dot(m)) < cos_normal_ || (found && std::abs(rj) >= std::abs(*r)))
            continue;
          *r = rj;
          *normal = nj;
          found = true;
        }
      }
  return found;
}

bool SampledSurface::InCell(int64_t ix, int64_t iy, int64_t iz, const Vec3& x, const Vec3& m,
                            double tolerance) const {
  if (ix < 0 || iy < 0 || iz < 0 || ix >= dims_[0] || iy >= dims_[1] || iz >= dims_[2])
    return false;
  const int64_t c = (ix * dims_[1] + iy) * dims_[2] + iz;
  const double r = reach_ + tolerance;
  for (int32_t j = cell_start_[c]; j < cell_start_[c + 1]; ++j)
    if ((patches_[j].position - x).squaredNorm() <= r * r && OnPatch(patches_[j], x, m, tolerance))
      return true;
  return false;
}

bool SampledSurface::OnPatch(const Patch& p, const Vec3& x, const Vec3& m, double tolerance) const {
  if ((x - p.position).squaredNorm() <= tolerance * tolerance) return true;
  double r;
  Vec3 n;
  return PatchResidual(p, x, &r, &n) && std::abs(r) <= tolerance &&
         std::abs(n.dot(m)) >= cos_normal_;
}

bool SampledSurface::PatchResidual(const Patch& p, const Vec3& x, double* r, Vec3* normal) {
  const Vec3 v = x - p.position;
  const double a = v.dot(p.t1), b = v.dot(p.t2);
  const double q2 = 1.0 - p.k1 * p.k1 * a * a - p.k2 * p.k2 * b * b;
  if (q2 < 0.01) return false;
  const double q = std::sqrt(q2);
  const double s = p.k1 * a * a + p.k2 * b * b;
  *r = v.dot(p.normal) - s / (1.0 + q);
  const double d = (1.0 + q) * (1.0 + q);
  const double za = (2.0 * p.k1 * a * (1.0 + q) + s * p.k1 * p.k1 * a / q) / d;
  const double zb = (2.0 * p.k2 * b * (1.0 + q) + s * p.k2 * p.k2 * b / q) / d;
  *normal = (p.normal - za * p.t1 - zb * p.t2).normalized();
  return true;
}

}  // namespace isodex

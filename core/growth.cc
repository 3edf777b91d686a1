#include "core/growth.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <deque>
#include <unordered_map>
#include <utility>

namespace isodex {
namespace {

constexpr double kPi = 3.14159265358979323846;

}  // namespace

LocalSurface SurfaceBelow(const SamplePoint& p, const Vec3& x) {
  const Vec3 d = x - p.position;
  const double x1 = d.dot(p.t1), x2 = d.dot(p.t2);
  LocalSurface s;
  s.height = d.dot(p.normal) - 0.5 * (p.k1 * x1 * x1 + p.k2 * x2 * x2);
  s.normal =
      (p.normal - p.k1 * x1 * p.t1 - p.k2 * x2 * p.t2).normalized();
  return s;
}

LocalSurface SurfaceNear(const SamplePoint& p, const Vec3& x, bool exact) {
  constexpr double kRelative = 0.02;
  const double big = std::max(std::abs(p.k1), std::abs(p.k2));
  if (!exact || !(big > 0) || !std::isfinite(big)) return SurfaceBelow(p, x);
  // A cylinder: curvature k around, centre line through c = p + n / k (on
  // the normal's side when k > 0, the surface z = k x^2 / 2 bending
  // towards it) along the other principal direction; v is x - c less its
  // component along the axis.
  double k = 0.0;
  Vec3 axis = Vec3::Zero();
  if (std::abs(p.k2) <= kRelative * big) {
    k = p.k1;
    axis = p.t2;
  } else if (std::abs(p.k1) <= kRelative * big) {
    k = p.k2;
    axis = p.t1;
  } else {
    return SurfaceBelow(p, x);  // a sphere (k1 = k2) among them: see growth.h
  }
  const Vec3 c = p.position + p.normal / k;
  Vec3 v = x - c;
  v -= v.dot(axis) * axis;
  const double rho = v.norm();
  if (!(rho > 0)) return SurfaceBelow(p, x);
  const double r = 1.0 / std::abs(k);
  LocalSurface s;
  // k > 0: the normal points at the axis, x above the surface is nearer it.
  s.height = k > 0 ? r - rho : rho - r;
  s.normal = k > 0 ? Vec3(-v / rho) : Vec3(v / rho);
  return s;
}

BallIndex::BallIndex(const std::vector<Vec3>& points, double radius,
                     double max_dense_cells_per_point)
    : points_(points), radius_(radius), cell_(2.0 * radius) {
  if (points.empty()) return;
  for (int a = 0; a < 3; ++a) {
    lo_[a] = hi_[a] = Fine(points[0](a));
    for (const Vec3& p : points) {
      lo_[a] = std::min(lo_[a], Fine(p(a)));
      hi_[a] = std::max(hi_[a], Fine(p(a)));
    }
    size_[a] = hi_[a] - lo_[a] + 1;
  }
  const double cells = static_cast<double>(size_[0]) *
                       static_cast<double>(size_[1]) *
                       static_cast<double>(size_[2]);
  dense_ = max_dense_cells_per_point > 0.0 &&
           cells <= max_dense_cells_per_point *
                            static_cast<double>(points.size()) +
                        4096.0;
  if (dense_) {
    BuildDense();
  } else {
    BuildHashed();
  }
  KeepSortedPositions();
}

void BallIndex::Scan(int32_t begin, int32_t end, const Vec3& x,
                     std::vector<int32_t>* out) const {
  const double r2 = radius_ * radius_;
  for (int32_t n = begin; n < end; ++n)
    if ((sorted_[n] - x).squaredNorm() <= r2) out->push_back(order_[n]);
}

void BallIndex::ScanKeys(int32_t begin, int32_t end, const Vec3& x,
                         std::vector<uint64_t>* out) const {
  const double r2 = radius_ * radius_;
  for (int32_t n = begin; n < end; ++n)
    if ((sorted_[n] - x).squaredNorm() <= r2) out->push_back(key_[n]);
}

void BallIndex::Within(const Vec3& x, std::vector<int32_t>* out,
                       std::vector<uint64_t>* scratch) const {
  out->clear();
  if (points_.empty()) return;
  int64_t lo[3], hi[3];
  if (dense_) {
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::max(Fine(x(a) - radius_), lo_[a]);
      hi[a] = std::min(Fine(x(a) + radius_), hi_[a]);
      if (lo[a] > hi[a]) return;
    }
    std::vector<uint64_t> local;
    std::vector<uint64_t>& keys = scratch ? *scratch : local;
    keys.clear();
    // Three consecutive cells of an (x, y) row are one range.
    for (int64_t i = lo[0]; i <= hi[0]; ++i)
      for (int64_t j = lo[1]; j <= hi[1]; ++j) {
        const int64_t row =
            ((i - lo_[0]) * size_[1] + (j - lo_[1])) * size_[2] - lo_[2];
        ScanKeys(start_[static_cast<size_t>(row + lo[2])],
                 start_[static_cast<size_t>(row + hi[2] + 1)], x, &keys);
      }
    // (coarse cell, id) order: the keys' integer order.
    std::sort(keys.begin(), keys.end());
    out->resize(keys.size());
    for (size_t k = 0; k < keys.size(); ++k)
      (*out)[k] = static_cast<int32_t>(keys[k] & 0xffffffffu);
    return;
  }
  for (int a = 0; a < 3; ++a) {
    lo[a] = Cell(x(a) - radius_);
    hi[a] = Cell(x(a) + radius_);
  }
  for (int64_t i = lo[0]; i <= hi[0]; ++i)
    for (int64_t j = lo[1]; j <= hi[1]; ++j)
      for (int64_t k = lo[2]; k <= hi[2]; ++k) {
        const auto it = cells_.find(Key(i, j, k));
        if (it != cells_.end())
          Scan(it->second.first, it->second.second, x, out);
      }
}

// Counting sort by fine cell (ids increasing within a cell); per point the
// rank of its cell of side 2 r in (x, y, z) order.
void BallIndex::BuildDense() {
  const size_t cells = static_cast<size_t>(size_[0] * size_[1] * size_[2]);
  start_.assign(cells + 1, 0);
  int64_t coarse_lo[3], coarse_size[3];
  for (int a = 0; a < 3; ++a) {
    coarse_lo[a] = Cell(points_[0](a));
    int64_t coarse_hi = coarse_lo[a];
    for (const Vec3& p : points_) {
      coarse_lo[a] = std::min(coarse_lo[a], Cell(p(a)));
      coarse_hi = std::max(coarse_hi, Cell(p(a)));
    }
    coarse_size[a] = coarse_hi - coarse_lo[a] + 1;
  }
  std::vector<size_t> cell_of(points_.size());
  coarse_.resize(points_.size());
  for (size_t i = 0; i < points_.size(); ++i) {
    const Vec3& p = points_[i];
    cell_of[i] = static_cast<size_t>(
        ((Fine(p.x()) - lo_[0]) * size_[1] + (Fine(p.y()) - lo_[1])) *
            size_[2] +
        (Fine(p.z()) - lo_[2]));
    ++start_[cell_of[i] + 1];
    coarse_[i] = ((Cell(p.x()) - coarse_lo[0]) * coarse_size[1] +
                  (Cell(p.y()) - coarse_lo[1])) *
                     coarse_size[2] +
                 (Cell(p.z()) - coarse_lo[2]);
  }
  for (size_t c = 0; c < cells; ++c) start_[c + 1] += start_[c];
  order_.resize(points_.size());
  std::vector<int32_t> fill(start_.begin(), start_.end() - 1);
  for (size_t i = 0; i < points_.size(); ++i)
    order_[fill[cell_of[i]]++] = static_cast<int32_t>(i);
}

void BallIndex::BuildHashed() {
  std::vector<std::pair<int64_t, int32_t>> keyed;
  keyed.reserve(points_.size());
  for (int32_t i = 0; i < static_cast<int32_t>(points_.size()); ++i) {
    const Vec3& p = points_[i];
    keyed.push_back({Key(Cell(p.x()), Cell(p.y()), Cell(p.z())), i});
  }
  std::sort(keyed.begin(), keyed.end());
  order_.reserve(keyed.size());
  cells_.reserve(keyed.size() / 4 + 1);
  for (size_t k = 0; k < keyed.size(); ++k) {
    if (k == 0 || keyed[k].first != keyed[k - 1].first)
      cells_[keyed[k].first] = {static_cast<int32_t>(k),
                                static_cast<int32_t>(k)};
    cells_[keyed[k].first].second = static_cast<int32_t>(k) + 1;
    order_.push_back(keyed[k].second);
  }
}

void BallIndex::KeepSortedPositions() {
  sorted_.reserve(order_.size());
  for (int32_t id : order_) sorted_.push_back(points_[id]);
  if (!dense_) return;
  key_.reserve(order_.size());
  for (int32_t id : order_)
    key_.push_back((static_cast<uint64_t>(coarse_[id]) << 32) |
                   static_cast<uint32_t>(id));
  std::vector<int64_t>().swap(coarse_);  // only key_ reads it
}

SurfaceTest::SurfaceTest(const SampleNet& a, const SampleNet& b,
                         const ValidationOptions& options)
    : a_(a), b_(b) {
  const double h = std::max(a.spacing, b.spacing);
  radius_ = options.match_radius * h;
  height_tolerance_ = options.distance_tolerance * h;
  cos_normal_ = std::cos(options.normal_tolerance_deg * kPi / 180.0);
  cos_twice_normal_ =
      std::cos(std::min(90.0, 2.0 * options.normal_tolerance_deg) * kPi / 180.0);
  tie_ = 1e-3 * h;
  exact_ = options.exact_surfaces;
  positions_.reserve(b.points.size());
  for (const SamplePoint& p : b.points) positions_.push_back(p.position);
  index_ = std::make_unique<BallIndex>(positions_, radius_);
}

SurfaceTest::~SurfaceTest() = default;

Match SurfaceTest::Test(const RigidTransform& t, int32_t q,
                        int32_t preferred_face) {
  const SamplePoint& pq = a_.points[q];
  const Vec3 x = t.Apply(pq.position);
  const Vec3 n = t.ApplyLinear(pq.normal);
  index_->Within(x, &near_, &near_keys_);
  Match best;
  best.rejection = Rejection::kOffSurface;
  double best_d = 0.0;
  bool tie = false;
  for (int32_t p : near_) {
    const double d = (positions_[p] - x).norm();
    if (best.b >= 0 && d > best_d + tie_) continue;
    if (best.b >= 0 && d >= best_d - tie_) {
      tie = true;
      if (!Preferred(p, best.b, preferred_face)) continue;
    }
    const LocalSurface s = SurfaceNear(b_.points[p], x, exact_);
    // A normal of arbitrary sign (SamplePoint::oriented) agrees either way.
    const double cos_raw = n.dot(s.normal);
    const double cos_angle =
        pq.oriented && b_.points[p].oriented ? cos_raw : std::abs(cos_raw);
    if (cos_angle < cos_normal_ || std::abs(s.height) > height_tolerance_) {
      if (cos_angle >= cos_twice_normal_) {
        best.rejection = Rejection::kDeviation;
      } else if (best.rejection == Rejection::kOffSurface) {
        best.rejection = Rejection::kTurnedAway;
      }
      continue;
    }
    best = {p, std::abs(s.height), Rejection::kNone};
    best_d = d;
  }
  best.tie = best.b >= 0 && tie;
  return best;
}

bool SurfaceTest::Preferred(int32_t p, int32_t current,
                            int32_t preferred_face) const {
  const bool p_on = b_.points[p].face == preferred_face;
  const bool c_on = b_.points[current].face == preferred_face;
  if (p_on != c_on) return p_on;
  return p < current;
}

Vec3 SurfaceTest::Foot(const RigidTransform& t, int32_t q,
                       int32_t match) const {
  const Vec3 x = t.Apply(a_.points[q].position);
  const SamplePoint& p = b_.points[match];
  if (!exact_) return x - SurfaceBelow(p, x).height * p.normal;
  const LocalSurface s = SurfaceNear(p, x, true);
  return x - s.height * s.normal;
}

LocalSurface SurfaceTest::Surface(int32_t match, const Vec3& x) const {
  return SurfaceNear(b_.points[match], x, exact_);
}

Growth Grow(const SampleNet& a, const SampleNet& b, SurfaceTest& test,
            const RigidTransform& t, const std::vector<OrientedSeed>& seeds,
            bool skip_mirrored_seeds, const ValidationOptions& options) {
  Growth g;
  g.state.assign(a.points.size(), kUnvisited);
  // Points of B already used as images (only looked at when a == b).
  std::vector<uint8_t> is_image(skip_mirrored_seeds ? b.points.size() : 0, 0);
  std::deque<int32_t> queue;
  auto visit = [&](int32_t q) {
    const Match m = test.Test(t, q);
    if (m.b < 0) {
      g.state[q] = kRejected;
      ++g.rejected;
      g.rejected_by_deviation += m.rejection == Rejection::kDeviation;
      return false;
    }
    g.state[q] = kAccepted;
    g.points.push_back(q);
    g.matches.push_back(m);
    if (skip_mirrored_seeds) is_image[m.b] = 1;
    queue.push_back(q);
    return true;
  };
  int32_t tried = 0;
  for (const OrientedSeed& s : seeds) {
    if (g.state[s.a] != kUnvisited) continue;
    // An involution's pair seen the other way round is already covered.
    if (skip_mirrored_seeds &&
        (g.state[s.b] == kAccepted || is_image[s.a]))
      continue;
    if (tried >= options.max_seeds) break;
    ++tried;
    if (!visit(s.a)) continue;
    // Breadth-first over grid and cross links.
    while (!queue.empty()) {
      const int32_t q = queue.front();
      queue.pop_front();
      for (int32_t k = a.LinkBegin(q); k < a.LinkEnd(q); ++k) {
        const int32_t r = a.links[k];
        if (g.state[r] == kUnvisited) visit(r);
      }
    }
  }
  return g;
}

std::vector<OrientedSeed> OrientSeeds(const SampleNet& a, const SampleNet& b,
                                      const RigidTransform& t,
                                      const std::vector<Vote>& votes,
                                      double radius) {
  const bool same = &a == &b;
  std::vector<OrientedSeed> seeds;
  seeds.reserve(votes.size());
  for (const Vote& v : votes) {
    assert(v.a >= 0 && v.a < a.size() && v.b >= 0 && v.b < b.size());
    OrientedSeed s{v.a, v.b,
                   (t.Apply(a.points[v.a].position) - b.points[v.b].position)
                       .norm()};
    if (same) {
      const double swapped =
          (t.Apply(a.points[v.b].position) - a.points[v.a].position).norm();
      if (swapped < s.residual) s = {v.b, v.a, swapped};
    }
    if (s.residual <= radius) seeds.push_back(s);
  }
  std::stable_sort(seeds.begin(), seeds.end(),
                   [](const OrientedSeed& x, const OrientedSeed& y) {
                     return x.residual < y.residual;
                   });
  return seeds;
}

double Rms(const Growth& g) {
  double sum = 0.0;
  for (const Match& m : g.matches) sum += m.deviation * m.deviation;
  return g.matches.empty() ? 0.0 : std::sqrt(sum / g.matches.size());
}

}  // namespace isodex

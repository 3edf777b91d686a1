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

// Points bucketed in cubic cells of side 2 r: a ball of radius r meets at
// most two cells per axis, 8 in all (PointGrid's cells of side r need 27
// lookups per query, and the lookups dominate the growth's cost).
class BallIndex {
 public:
  BallIndex(const std::vector<Vec3>& points, double radius)
      : points_(points), radius_(radius), cell_(2.0 * radius) {
    std::vector<std::pair<int64_t, int32_t>> keyed;
    keyed.reserve(points.size());
    for (int32_t i = 0; i < static_cast<int32_t>(points.size()); ++i) {
      const Vec3& p = points[i];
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

  // The ids of the points within the radius of x, in no particular order.
  void Within(const Vec3& x, std::vector<int32_t>* out) const {
    out->clear();
    int64_t lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      lo[a] = Cell(x(a) - radius_);
      hi[a] = Cell(x(a) + radius_);
    }
    const double r2 = radius_ * radius_;
    for (int64_t i = lo[0]; i <= hi[0]; ++i)
      for (int64_t j = lo[1]; j <= hi[1]; ++j)
        for (int64_t k = lo[2]; k <= hi[2]; ++k) {
          const auto it = cells_.find(Key(i, j, k));
          if (it == cells_.end()) continue;
          for (int32_t n = it->second.first; n < it->second.second; ++n) {
            const int32_t id = order_[n];
            if ((points_[id] - x).squaredNorm() <= r2) out->push_back(id);
          }
        }
  }

 private:
  int64_t Cell(double c) const {
    return static_cast<int64_t>(std::floor(c / cell_));
  }
  // 21 bits per axis; a collision only costs distance checks.
  static int64_t Key(int64_t x, int64_t y, int64_t z) {
    constexpr int64_t kMask = (int64_t{1} << 21) - 1;
    return ((x & kMask) << 42) | ((y & kMask) << 21) | (z & kMask);
  }

  const std::vector<Vec3>& points_;
  double radius_;
  double cell_;
  std::unordered_map<int64_t, std::pair<int32_t, int32_t>> cells_;
  std::vector<int32_t> order_;  // point ids, cell by cell
};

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
  index_->Within(x, &near_);
  Match best;
  best.rejection = Rejection::kOffSurface;
  double best_d = 0.0;
  for (int32_t p : near_) {
    const double d = (positions_[p] - x).norm();
    if (best.b >= 0 && d > best_d + tie_) continue;
    if (best.b >= 0 && d >= best_d - tie_ &&
        !Preferred(p, best.b, preferred_face))
      continue;
    const LocalSurface s = SurfaceBelow(b_.points[p], x);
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
  return x - SurfaceBelow(p, x).height * p.normal;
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

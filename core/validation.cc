#include "core/validation.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <deque>
#include <limits>
#include <map>
#include <memory>
#include <unordered_map>
#include <utility>

#include <Eigen/Eigenvalues>

namespace isodex {
namespace {

constexpr double kPi = 3.14159265358979323846;

// State of a net point of A during one growth.
enum : uint8_t { kUnvisited = 0, kAccepted = 1, kRejected = 2 };

// A seed pair oriented so that T maps a onto (near) b.
struct OrientedSeed {
  int32_t a = -1;
  int32_t b = -1;
  double residual = 0.0;  // |T(pa) - pb|
};

// The match of one point of A under T, or b == -1 when it is rejected.
// Why a point of A was rejected.
enum class Rejection : uint8_t {
  kNone = 0,
  kOffSurface,  // no point of B within the match radius of T(q)
  kTurnedAway,  // points of B near, their normals off by over twice the
                // normal tolerance (another surface: an edge, a wall)
  kDeviation,   // the surface of B there, missed by a little: the height
                // or the normal (within twice its tolerance) off
};

struct Match {
  int32_t b = -1;
  double deviation = 0.0;  // |height of T(q) above b's osculating quadric|
  Rejection rejection = Rejection::kNone;  // when b == -1
};

// The surface of B near net point p, to second order: in p's frame
// (t1, t2, n) the height over the tangent plane is (k1 x1^2 + k2 x2^2) / 2
// (SamplePoint's curvature convention) and the normal tilts to
// n - k1 x1 t1 - k2 x2 t2.
struct LocalSurface {
  double height = 0.0;  // of x above the quadric, along n
  Vec3 normal;          // unit, of the quadric below x
};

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

// The acceptance test of ValidationOptions against net B, through a grid
// index over B's positions.
class SurfaceTest {
 public:
  SurfaceTest(const SampleNet& a, const SampleNet& b,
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

  // The nearest point p of B within the match radius of T(q) whose local
  // surface passes T(q) closely, with a normal agreeing with R n_q. Points
  // equally near (the copies of one edge point on the faces that share the
  // edge) are ties: one on `preferred_face`, if any, wins, otherwise the
  // lowest index.
  Match Test(const RigidTransform& t, int32_t q, int32_t preferred_face = -1) {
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
      const double cos_angle = n.dot(s.normal);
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

  // Whether p beats `current` as a tie.
  bool Preferred(int32_t p, int32_t current, int32_t preferred_face) const {
    const bool p_on = b_.points[p].face == preferred_face;
    const bool c_on = b_.points[current].face == preferred_face;
    if (p_on != c_on) return p_on;
    return p < current;
  }

  // T(q) moved along its match's normal onto the match's local surface.
  Vec3 Foot(const RigidTransform& t, int32_t q, int32_t match) const {
    const Vec3 x = t.Apply(a_.points[q].position);
    const SamplePoint& p = b_.points[match];
    return x - SurfaceBelow(p, x).height * p.normal;
  }

 private:
  const SampleNet& a_;
  const SampleNet& b_;
  double radius_ = 0.0;
  double height_tolerance_ = 0.0;
  double cos_normal_ = 1.0;
  double cos_twice_normal_ = 1.0;
  double tie_ = 0.0;  // distances this close are ties
  std::vector<Vec3> positions_;
  std::unique_ptr<BallIndex> index_;  // over positions_
  std::vector<int32_t> near_;        // scratch
};

// The result of one growth: accepted points of A in growth order, their
// matches, and the per-point state.
struct Growth {
  std::vector<int32_t> points;
  std::vector<Match> matches;
  std::vector<uint8_t> state;  // per point of A
  // Rejected points (the growth's frontier), and those of them rejected
  // for missing the surface by a little (Rejection::kDeviation).
  int64_t rejected = 0;
  int64_t rejected_by_deviation = 0;
  int64_t tests() const { return static_cast<int64_t>(points.size()) + rejected; }
};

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

// Point-to-surface least squares (ICP): Gauss-Newton steps on the heights
// of (a subset of) the accepted points' images above their matches' local
// surfaces, the matches found again under each new T; after each step T is
// brought back into class `cls` (FitRigidInClass of the points onto their
// images under the step's T). A slide along the surface leaves the heights
// unchanged: the damping keeps such undetermined motions at zero.
RigidTransform Refine(const SampleNet& a, const SampleNet& b,
                      SurfaceTest& test, const RigidTransform& start,
                      IsometryClass cls, const Growth& growth,
                      const Vec3& reference, double diagonal, double h,
                      const ValidationOptions& options) {
  using Vec6 = Eigen::Matrix<double, 6, 1>;
  using Mat6 = Eigen::Matrix<double, 6, 6>;
  const size_t n = growth.points.size();
  const size_t limit =
      static_cast<size_t>(std::max<int32_t>(3, options.max_refine_points));
  const size_t stride = (n + limit - 1) / limit;
  RigidTransform t = start;
  std::vector<Vec3> src, images, normals;
  std::vector<double> heights;
  double previous_change = std::numeric_limits<double>::infinity();
  for (int32_t it = 0; it < options.refine_iterations; ++it) {
    src.clear();
    images.clear();
    normals.clear();
    heights.clear();
    Vec3 centre = Vec3::Zero();
    for (size_t k = 0; k < n; k += stride) {
      const int32_t q = growth.points[k];
      const Match m = test.Test(t, q);
      if (m.b < 0) continue;
      const Vec3 x = t.Apply(a.points[q].position);
      const LocalSurface s = SurfaceBelow(b.points[m.b], x);
      src.push_back(a.points[q].position);
      images.push_back(x);
      normals.push_back(s.normal);
      heights.push_back(s.height);
      centre += x;
    }
    if (src.size() < 6) break;
    centre /= static_cast<double>(src.size());
    // Linearised: x -> x + w x (x - centre) + d lowers height by
    // n.(w x (x - centre) + d).
    Mat6 jtj = Mat6::Zero();
    Vec6 jtr = Vec6::Zero();
    for (size_t i = 0; i < src.size(); ++i) {
      Vec6 row;
      row << (images[i] - centre).cross(normals[i]), normals[i];
      jtj += row * row.transpose();
      jtr += row * heights[i];
    }
    const double damping = 1e-9 * jtj.trace() + 1e-300;
    const Vec6 step = (jtj + damping * Mat6::Identity()).ldlt().solve(-jtr);
    const Vec3 w = step.head<3>();
    RigidTransform motion;
    if (w.norm() > 0.0)
      motion.rotation = Eigen::AngleAxisd(w.norm(), w.normalized()).matrix();
    motion.translation = centre + step.tail<3>() - motion.rotation * centre;
    std::vector<Vec3> moved;
    moved.reserve(src.size());
    for (const Vec3& x : images) moved.push_back(motion.Apply(x));
    const RigidTransform next =
        FitRigidInClass(src, moved, cls, reference, diagonal, options.classify);
    double change = 0.0;
    for (size_t i = 0; i < src.size(); ++i)
      change = std::max(change, (next.Apply(src[i]) - images[i]).norm());
    // Not converging (a loose fit): keep the last T, the growth decides.
    if (change > previous_change) break;
    t = next;
    if (change <= 1e-6 * h) break;
    previous_change = change;
  }
  return t;
}

// Orients each vote so that T maps its a onto its b (swapping when the
// nets are the same and T maps b onto a better), keeps those that map
// within `radius`, best first.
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

// RMS of a growth's deviations (0 when empty).
double Rms(const Growth& g) {
  double sum = 0.0;
  for (const Match& m : g.matches) sum += m.deviation * m.deviation;
  return g.matches.empty() ? 0.0 : std::sqrt(sum / g.matches.size());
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

Box3 NetBox(const SampleNet& net) {
  Box3 box;
  for (const SamplePoint& p : net.points) box.Add(p.position);
  return box;
}

// Faces, area and count of a set of distinct net points.
Patch PatchOf(const SampleNet& net, const std::vector<int32_t>& points) {
  Patch patch;
  for (int32_t p : points) {
    patch.faces.push_back(net.points[p].face);
    patch.area += net.points[p].area;
  }
  std::sort(patch.faces.begin(), patch.faces.end());
  patch.faces.erase(std::unique(patch.faces.begin(), patch.faces.end()),
                    patch.faces.end());
  patch.points = static_cast<int32_t>(points.size());
  return patch;
}

std::vector<int32_t> Distinct(std::vector<int32_t> ids) {
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  return ids;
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

RigidTransform FitRigidInClass(const std::vector<Vec3>& src,
                               const std::vector<Vec3>& dst, IsometryClass cls,
                               const Vec3& reference, double diagonal,
                               const ClassifyOptions& options) {
  assert(src.size() == dst.size());
  if (src.empty()) return RigidTransform{};
  const double count = static_cast<double>(src.size());
  switch (cls) {
    case IsometryClass::kTranslation: {
      RigidTransform out;
      for (size_t i = 0; i < src.size(); ++i) out.translation += dst[i] - src[i];
      out.translation /= count;
      return out;
    }
    case IsometryClass::kReflection: {
      // With u = x - y and w = (x + y) / 2, |M(x) - y|^2 for the mirror
      // m.x = d is |u|^2 - (m.u)^2 + 4 (m.w - d)^2: d = mean(m.w) and m the
      // eigenvector of 4 Cov(w) - sum u u^T of least eigenvalue.
      Vec3 mean_w = Vec3::Zero();
      for (size_t i = 0; i < src.size(); ++i) mean_w += 0.5 * (src[i] + dst[i]);
      mean_w /= count;
      Mat3 cost = Mat3::Zero();
      for (size_t i = 0; i < src.size(); ++i) {
        const Vec3 u = src[i] - dst[i];
        const Vec3 w = 0.5 * (src[i] + dst[i]) - mean_w;
        cost += 4.0 * w * w.transpose() - u * u.transpose();
      }
      const Eigen::SelfAdjointEigenSolver<Mat3> eigen(cost);
      const Vec3 m = eigen.eigenvectors().col(0).normalized();
      RigidTransform out;
      out.rotation = Mat3::Identity() - 2.0 * m * m.transpose();
      out.translation = 2.0 * mean_w.dot(m) * m;
      return out;
    }
    case IsometryClass::kGlideReflection: {
      // R = I - 2 m m^T with t free: on the centred points, |R x - y|^2
      // sums to const + 4 m^T sym(sum x y^T) m, so m is the least
      // eigenvector of sym(sum x y^T) and t = mean(y) - R mean(x).
      Vec3 mean_x = Vec3::Zero(), mean_y = Vec3::Zero();
      for (size_t i = 0; i < src.size(); ++i) {
        mean_x += src[i];
        mean_y += dst[i];
      }
      mean_x /= count;
      mean_y /= count;
      Mat3 cross = Mat3::Zero();
      for (size_t i = 0; i < src.size(); ++i)
        cross += (src[i] - mean_x) * (dst[i] - mean_y).transpose();
      const Eigen::SelfAdjointEigenSolver<Mat3> eigen(
          Mat3(0.5 * (cross + cross.transpose())));
      const Vec3 m = eigen.eigenvectors().col(0).normalized();
      RigidTransform out;
      out.rotation = Mat3::Identity() - 2.0 * m * m.transpose();
      out.translation = mean_y - out.rotation * mean_x;
      return out;
    }
    case IsometryClass::kRotation: {
      // For the fitted R the least-squares t is t* = mean(y) - R mean(x);
      // a rotation's t is normal to the axis: t* projected.
      const RigidTransform fit = FitRigid(src, dst, false);
      IsometryParams p = ClassifyIsometry(fit, reference, diagonal, options);
      if (p.cls != IsometryClass::kScrew) return fit;
      p.cls = IsometryClass::kRotation;
      p.translation = Vec3::Zero();
      return TransformFromParams(p);
    }
    default:
      return FitRigid(src, dst, IsIndirect(cls));
  }
}

namespace {

// GrowPatchPair, adding the surface tests it ran (growth visits and
// refinement matches) to *work.
std::optional<GrownPatchPair> GrowPatchPairCounted(
    const SampleNet& a, const SampleNet& b, const RigidTransform& t,
    IsometryClass cls, const std::vector<Vote>& seeds, const Vec3& reference,
    double diagonal, const ValidationOptions& options, int64_t* work) {
  assert(diagonal > 0.0);
  int64_t local_work = 0;
  if (work == nullptr) work = &local_work;
  auto Grow = [&](const SampleNet& ga, const SampleNet& gb, SurfaceTest& gt,
                  const RigidTransform& gtr,
                  const std::vector<OrientedSeed>& gs, bool skip,
                  const ValidationOptions& go) {
    Growth g = isodex::Grow(ga, gb, gt, gtr, gs, skip, go);
    *work += g.tests();
    return g;
  };
  auto Refine = [&](const SampleNet& ra, const SampleNet& rb, SurfaceTest& rt,
                    const RigidTransform& start, IsometryClass rc,
                    const Growth& growth, const Vec3& rr, double rd, double rh,
                    const ValidationOptions& ro) {
    *work += std::min<int64_t>(static_cast<int64_t>(growth.points.size()),
                               std::max<int32_t>(3, ro.max_refine_points)) *
             ro.refine_iterations;
    return isodex::Refine(ra, rb, rt, start, rc, growth, rr, rd, rh, ro);
  };
  const bool same = &a == &b;
  const double h = std::max(a.spacing, b.spacing);
  const Box3 box = NetBox(a);
  const double identity_tolerance = options.merge_tolerance * diagonal;
  if (TransformDiscrepancy(t, RigidTransform{}, box) <= identity_tolerance)
    return std::nullopt;
  const size_t min_points =
      static_cast<size_t>(std::max<int32_t>(3, options.min_patch_points));
  const bool involution =
      same && TransformDiscrepancy(t.Compose(t), RigidTransform{}, box) <=
                  identity_tolerance;

  SurfaceTest test(a, b, options);
  const std::vector<OrientedSeed> oriented =
      OrientSeeds(a, b, t, seeds, options.seed_radius * h);
  if (oriented.empty()) return std::nullopt;

  // Grow, refine, grow again while the patch grows or T moves.
  RigidTransform current = t;
  Growth growth = Grow(a, b, test, current, oriented, involution, options);
  if (growth.points.size() < min_points) return std::nullopt;
  for (int32_t round = 0; round < options.growth_rounds; ++round) {
    const RigidTransform refined = Refine(a, b, test, current, cls, growth,
                                          reference, diagonal, h, options);
    // Already converged: the growth stands as it is.
    if (TransformDiscrepancy(refined, current, box) <= 1e-6 * h) break;
    Growth next = Grow(a, b, test, refined, oriented, involution, options);
    if (next.points.size() < min_points) break;
    const bool grew = next.points.size() > 1.01 * growth.points.size();
    const bool moved = TransformDiscrepancy(refined, current, box) > 0.01 * h;
    current = refined;
    growth = std::move(next);
    if (!grew && !moved) break;
  }

  // A simpler class that fits as well wins (votes of a reflection come out
  // glides and rotoreflections by a hair, and so do their clusters).
  const IsometryParams fitted =
      ClassifyIsometry(current, reference, diagonal, options.classify);
  const double tolerance = options.distance_tolerance * h;
  for (IsometryClass simpler : SimplerClasses(fitted, options)) {
    std::vector<Vec3> src, dst;
    for (size_t k = 0; k < growth.points.size(); ++k) {
      src.push_back(a.points[growth.points[k]].position);
      dst.push_back(test.Foot(current, growth.points[k], growth.matches[k].b));
    }
    const RigidTransform candidate = FitRigidInClass(
        src, dst, simpler, reference, diagonal, options.classify);
    // The same isometry, simplified: not another symmetry of the same
    // surface (a torus maps onto itself under rotoreflections and mirrors).
    double moved = 0.0;
    for (const Vec3& x : src)
      moved = std::max(moved, (candidate.Apply(x) - current.Apply(x)).norm());
    if (moved > options.seed_radius * h) continue;
    Growth alternative =
        Grow(a, b, test, candidate, oriented, involution, options);
    if (alternative.points.size() < 0.98 * growth.points.size() ||
        Rms(alternative) > Rms(growth) + 0.1 * tolerance)
      continue;
    current = candidate;
    growth = std::move(alternative);
    break;
  }

  // The refined isometry must still be the cluster's: turned by little,
  // and still mapping enough of the seeds that the cluster's T mapped.
  const double turn = Eigen::AngleAxisd(current.rotation.transpose() *
                                        t.rotation)
                          .angle();
  if (turn > options.max_rotation_drift_deg * kPi / 180.0) return std::nullopt;
  const double seed_radius = options.seed_radius * h;
  int32_t still_mapped = 0;
  for (const OrientedSeed& s : oriented)
    still_mapped += (current.Apply(a.points[s.a].position) -
                     b.points[s.b].position)
                        .norm() <= seed_radius;
  if (still_mapped < options.min_support_fraction * oriented.size())
    return std::nullopt;
  if (TransformDiscrepancy(current, RigidTransform{}, box) <=
      identity_tolerance)
    return std::nullopt;

  // Ties between coincident edge points of B go to the face of B that the
  // rest of q's face maps onto.
  std::map<std::pair<int32_t, int32_t>, int32_t> face_pairs;
  for (size_t k = 0; k < growth.points.size(); ++k)
    ++face_pairs[{a.points[growth.points[k]].face,
                  b.points[growth.matches[k].b].face}];
  std::map<int32_t, std::pair<int32_t, int32_t>> majority;  // -> (count, face)
  for (const auto& [faces, count] : face_pairs) {
    auto& best = majority[faces.first];
    if (count > best.first) best = {count, faces.second};
  }
  for (size_t k = 0; k < growth.points.size(); ++k) {
    const int32_t q = growth.points[k];
    const Match m = test.Test(current, q, majority[a.points[q].face].second);
    if (m.b >= 0) growth.matches[k] = m;
  }

  GrownPatchPair pair;
  pair.transform = current;
  pair.params = ClassifyIsometry(current, reference, diagonal, options.classify);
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
  // A tight fit, or a patch that ends where the surface ends (or turns
  // away), not where the deviation reaches the tolerance.
  const bool tight = pair.rms <= options.max_rms_fraction * tolerance;
  const bool bounded = growth.rejected_by_deviation <=
                       options.max_deviation_bounded_fraction * growth.rejected;
  if (!tight && !bounded) return std::nullopt;
  // Support: the seed votes the final isometry maps well, inside the patch.
  for (const Vote& v : seeds) {
    const double forward =
        (current.Apply(a.points[v.a].position) - b.points[v.b].position).norm();
    bool ok = forward <= seed_radius && growth.state[v.a] == kAccepted;
    if (!ok && same) {
      const double backward =
          (current.Apply(a.points[v.b].position) - a.points[v.a].position)
              .norm();
      ok = backward <= seed_radius && growth.state[v.b] == kAccepted;
    }
    pair.support += ok;
  }
  return pair;
}

}  // namespace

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

Symmetry SymmetryFromPatchPair(const SampleNet& a, const SampleNet& b,
                               const GrownPatchPair& pair, double model_area) {
  Symmetry s;
  s.params = pair.params;
  s.transform = pair.transform;
  const std::vector<int32_t> side_a = Distinct(pair.matches.a);
  const std::vector<int32_t> side_b = Distinct(pair.matches.b);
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
  const double diagonal = box.Diagonal();
  assert(diagonal > 0.0);
  ValidationResult result;
  result.cluster_symmetry.assign(clusters.size(), -1);
  const double seed_radius = options.seed_radius * net.spacing;
  const double tolerance = options.merge_tolerance * diagonal;

  auto seeds_of = [&](const std::vector<int32_t>& members) {
    std::vector<Vote> seeds;
    seeds.reserve(members.size());
    for (int32_t m : members) seeds.push_back(votes[m]);
    return seeds;
  };
  // Whether t maps the vote's pair (either way round).
  auto explains = [&](const RigidTransform& t, int32_t v) {
    const Vec3& pa = net.points[votes[v].a].position;
    const Vec3& pb = net.points[votes[v].b].position;
    return (t.Apply(pa) - pb).norm() <= seed_radius ||
           (t.Apply(pb) - pa).norm() <= seed_radius;
  };
  auto explained = [&](const RigidTransform& t,
                       const std::vector<int32_t>& members) {
    int64_t n = 0;
    for (int32_t m : members) n += explains(t, m);
    return n;
  };
  // Among (a sample of) the members, the one whose transform explains most
  // members, and how many.
  auto best_member = [&](const std::vector<int32_t>& members) {
    constexpr size_t kSample = 64;
    const size_t stride = std::max<size_t>(1, members.size() / kSample);
    std::pair<int32_t, int64_t> best{-1, -1};
    for (size_t i = 0; i < members.size(); i += stride) {
      const int64_t n = explained(votes[members[i]].transform, members);
      if (n > best.second) best = {members[i], n};
    }
    return best;
  };

  struct Group {
    GrownPatchPair pair;
    IsometryClass cls = IsometryClass::kIdentity;
    std::vector<int32_t> seeds;  // vote indices, of every contribution
    int32_t contributions = 0;
  };
  std::vector<Group> groups;
  // The group whose isometry t (or t^-1) agrees with, or -1.
  auto agreeing = [&](const RigidTransform& t) -> int32_t {
    const RigidTransform inverse = t.Inverse();
    for (size_t g = 0; g < groups.size(); ++g)
      if (TransformDiscrepancy(t, groups[g].pair.transform, box) <= tolerance ||
          TransformDiscrepancy(inverse, groups[g].pair.transform, box) <=
              tolerance)
        return static_cast<int32_t>(g);
    return -1;
  };
  // Validates the seeds `members` with the representative's isometry: the
  // group it joins or founds, or -1.
  // Work budget (surface tests), checked before each growth.
  int64_t work = 0;
  const int64_t budget =
      options.max_tests_per_point > 0
          ? static_cast<int64_t>(options.max_tests_per_point *
                                 static_cast<double>(net.points.size()))
          : std::numeric_limits<int64_t>::max();
  auto over_budget = [&]() {
    if (work < budget) return false;
    result.budget_exhausted = true;
    return true;
  };
  auto validate = [&](int32_t representative,
                      const std::vector<int32_t>& members) -> int32_t {
    int32_t g = agreeing(votes[representative].transform);
    if (g < 0) {
      if (over_budget()) return -1;
      const IsometryClass cls = votes[representative].params.cls;
      std::optional<GrownPatchPair> pair =
          GrowPatchPairCounted(net, net, votes[representative].transform,
                               cls, seeds_of(members), reference, diagonal,
                               options, &work);
      if (!pair) return -1;
      g = agreeing(pair->transform);
      if (g < 0) {
        groups.push_back({std::move(*pair), cls, {}, 0});
        g = static_cast<int32_t>(groups.size()) - 1;
      }
    }
    groups[g].seeds.insert(groups[g].seeds.end(), members.begin(),
                           members.end());
    ++groups[g].contributions;
    return g;
  };

  // Highest priority, then largest clusters first. A cluster whose
  // representative already agrees
  // with a validated isometry joins it without a growth of its own;
  // otherwise it is grown, and joins the one its refined isometry agrees
  // with, if any. A representative that fails is replaced once by the
  // member that explains clearly more members; the members a validated
  // isometry does not explain are validated again (a clustering can mix
  // several symmetries).
  std::vector<int32_t> order(clusters.size());
  for (size_t c = 0; c < clusters.size(); ++c) order[c] = static_cast<int32_t>(c);
  std::stable_sort(order.begin(), order.end(), [&](int32_t x, int32_t y) {
    if (clusters[x].priority != clusters[y].priority)
      return clusters[x].priority > clusters[y].priority;
    return clusters[x].members.size() > clusters[y].members.size();
  });
  std::vector<int32_t> primary(clusters.size(), -1);  // group per cluster
  for (int32_t c : order) {
    int32_t rep = clusters[c].representative;
    if (rep < 0 || rep >= static_cast<int32_t>(votes.size())) continue;
    std::vector<int32_t> members = clusters[c].members;
    for (int32_t pass = 0; pass <= options.max_splits_per_cluster; ++pass) {
      int32_t g = validate(rep, members);
      if (g < 0 && pass == 0 && !members.empty()) {
        const std::pair<int32_t, int64_t> best = best_member(members);
        if (best.first >= 0 && best.first != rep &&
            best.second >= 2 * explained(votes[rep].transform, members)) {
          rep = best.first;
          g = validate(rep, members);
        }
      }
      if (g < 0) break;
      if (primary[c] < 0) primary[c] = g;
      std::vector<int32_t> rest;
      for (int32_t m : members)
        if (!explains(groups[g].pair.transform, m)) rest.push_back(m);
      const double needed =
          std::max<double>(options.min_remainder_votes,
                           options.min_remainder_fraction * members.size());
      if (static_cast<double>(rest.size()) < needed) break;
      members = std::move(rest);
      rep = best_member(members).first;
    }
  }

  // Regrow merged groups from the first isometry with all their seeds.
  const double model_area = NetArea(net);
  std::vector<double> face_area;  // net area per face
  for (const SamplePoint& p : net.points) {
    if (p.face >= static_cast<int32_t>(face_area.size())) face_area.resize(p.face + 1, 0.0);
    if (p.face >= 0) face_area[p.face] += p.area;
  }
  struct Kept {
    Symmetry symmetry;
    PatchCorrespondence matches;
    int32_t group = -1;
  };
  std::vector<Kept> kept;
  for (size_t gi = 0; gi < groups.size(); ++gi) {
    Group& g = groups[gi];
    GrownPatchPair pair = std::move(g.pair);
    if (g.contributions > 1 && !over_budget()) {
      std::optional<GrownPatchPair> merged =
          GrowPatchPairCounted(net, net, pair.transform, g.cls,
                               seeds_of(Distinct(g.seeds)), reference,
                               diagonal, options, &work);
      if (merged && merged->matches.a.size() >= pair.matches.a.size())
        pair = std::move(*merged);
    }
    // Evidence from the pairing: a true symmetry maps many pairing points
    // of its patch onto partners; a chance fit only those near its seeds.
    // (Exact fits are exempt: on a surface of revolution every point has a
    // circle of equal partners, so each of its symmetries gets few votes.)
    const SupportCount support = CountSupport(net, votes, pair, seed_radius);
    const bool exact = pair.rms <= options.exact_rms_fraction *
                                       options.distance_tolerance * net.spacing;
    if (!exact && support.votes < options.min_support_density *
                                      static_cast<double>(support.pairing_points))
      continue;
    Symmetry s = SymmetryFromPatchPair(net, net, pair, model_area);
    s.support = static_cast<int32_t>(support.votes);
    if (options.min_face_fill > 0.0) {
      std::vector<int32_t> faces = s.patch_a.faces;
      faces.insert(faces.end(), s.patch_b.faces.begin(), s.patch_b.faces.end());
      faces = Distinct(faces);
      double faces_area = 0.0;
      for (int32_t f : faces) faces_area += face_area[f];
      if (s.coverage * model_area < options.min_face_fill * faces_area) continue;
    }
    const double min_area = options.min_patch_area_fraction * model_area;
    if (std::max(s.patch_a.area, s.patch_b.area) < min_area) continue;
    if (std::max(s.patch_a.points, s.patch_b.points) <
        options.min_patch_points)
      continue;
    kept.push_back({std::move(s), std::move(pair.matches),
                    static_cast<int32_t>(gi)});
  }
  std::stable_sort(kept.begin(), kept.end(), [](const Kept& x, const Kept& y) {
    if (x.symmetry.coverage != y.symmetry.coverage)
      return x.symmetry.coverage > y.symmetry.coverage;
    return x.symmetry.support > y.symmetry.support;
  });
  std::vector<int32_t> id_of_group(groups.size(), -1);
  for (size_t i = 0; i < kept.size(); ++i) {
    kept[i].symmetry.id = static_cast<int32_t>(i);
    id_of_group[kept[i].group] = static_cast<int32_t>(i);
    result.symmetries.push_back(std::move(kept[i].symmetry));
    result.correspondences.push_back(std::move(kept[i].matches));
  }
  for (size_t c = 0; c < clusters.size(); ++c)
    if (primary[c] >= 0) result.cluster_symmetry[c] = id_of_group[primary[c]];
  return result;
}

}  // namespace isodex

#include "core/orientation.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <utility>

namespace isodex {
namespace {

constexpr double kPi = 3.14159265358979323846;

// The four candidates, in the order ties are resolved.
constexpr std::array<std::array<int, 2>, 4> kCandidates = {
    {{1, 1}, {1, -1}, {-1, 1}, {-1, -1}}};

// ---- Neighbourhoods -------------------------------------------------------

struct Neighbour {
  int32_t id;
  int32_t hop;
};

// Breadth-first walk over the net's links with a reusable visit stamp.
class NeighbourhoodWalker {
 public:
  explicit NeighbourhoodWalker(const SampleNet& net)
      : net_(net), stamp_(net.points.size(), 0) {}

  // Points within `hops` hops of `centre` (the centre first, hop 0) whose
  // normals agree with the centre's; a rejected point is not walked through.
  void Collect(int32_t centre, int32_t hops, double min_normal_dot,
               std::vector<Neighbour>* out) {
    out->clear();
    ++current_;
    const Vec3& n0 = net_.points[centre].normal;
    stamp_[centre] = current_;
    out->push_back({centre, 0});
    size_t layer_begin = 0;
    for (int32_t hop = 1; hop <= hops; ++hop) {
      const size_t layer_end = out->size();
      for (size_t k = layer_begin; k < layer_end; ++k) {
        const int32_t p = (*out)[k].id;
        for (int32_t l = net_.LinkBegin(p); l < net_.LinkEnd(p); ++l) {
          const int32_t q = net_.links[l];
          if (stamp_[q] == current_) continue;
          stamp_[q] = current_;
          if (net_.points[q].normal.dot(n0) < min_normal_dot) continue;
          out->push_back({q, hop});
        }
      }
      layer_begin = layer_end;
      if (layer_begin == out->size()) break;
    }
  }

 private:
  const SampleNet& net_;
  std::vector<uint32_t> stamp_;
  uint32_t current_ = 0;
};

// ---- Geometric method: cubic height functions -----------------------------

// Monomials x^p y^q of degree <= 3, in this order.
constexpr int kMonomials = 10;
constexpr std::array<std::array<int, 2>, kMonomials> kExponents = {
    {{0, 0}, {1, 0}, {0, 1}, {2, 0}, {1, 1}, {0, 2}, {3, 0}, {2, 1}, {1, 2},
     {0, 3}}};
using MonomialVector = Eigen::Matrix<double, kMonomials, 1>;
using MonomialMatrix = Eigen::Matrix<double, kMonomials, kMonomials>;

MonomialVector Monomials(double x, double y) {
  MonomialVector m;
  const double x2 = x * x, y2 = y * y;
  m << 1.0, x, y, x2, x * y, y2, x2 * x, x2 * y, x * y2, y2 * y;
  return m;
}

// Sign of each monomial under (x, y) -> (s1 x, s2 y).
MonomialVector FlipSigns(int s1, int s2) {
  MonomialVector f;
  for (int k = 0; k < kMonomials; ++k)
    f(k) = ((kExponents[k][0] % 2 && s1 < 0) != (kExponents[k][1] % 2 && s2 < 0))
               ? -1.0
               : 1.0;
  return f;
}

// A point's neighbourhood in its own frame (x = d.t1, y = d.t2, z = d.n),
// reduced to the moments that the squared distances to any height function
// need, and its own cubic height function z = jet . Monomials(x, y).
struct JetShape {
  MonomialMatrix gram = MonomialMatrix::Zero();  // sum m m^T
  MonomialVector zm = MonomialVector::Zero();    // sum z m
  double zz = 0.0;                               // sum z^2
  int32_t count = 0;
  MonomialVector jet = MonomialVector::Zero();
};

JetShape ComputeJetShape(const SampleNet& net,
                         const std::vector<Neighbour>& hood) {
  JetShape s;
  const SamplePoint& c = net.points[hood.front().id];
  std::vector<Vec3> local(hood.size());
  double radial_sq = 0.0;
  for (size_t k = 0; k < hood.size(); ++k) {
    const Vec3 d = net.points[hood[k].id].position - c.position;
    local[k] = Vec3(d.dot(c.t1), d.dot(c.t2), d.dot(c.normal));
    radial_sq += local[k].x() * local[k].x() + local[k].y() * local[k].y();
  }
  s.count = static_cast<int32_t>(hood.size());
  // The fit runs in coordinates scaled to the neighbourhood size for
  // conditioning; the moments stay in model units so that shapes of
  // different points (and nets) combine.
  const double scale =
      hood.size() > 1 ? std::sqrt(radial_sq / (hood.size() - 1)) : 1.0;
  const double inv = scale > 0.0 ? 1.0 / scale : 1.0;
  MonomialMatrix fit_gram = MonomialMatrix::Zero();
  MonomialVector fit_rhs = MonomialVector::Zero();
  for (const Vec3& p : local) {
    const MonomialVector m = Monomials(p.x(), p.y());
    s.gram.selfadjointView<Eigen::Lower>().rankUpdate(m);
    s.zm += p.z() * m;
    s.zz += p.z() * p.z();
    const MonomialVector mn = Monomials(p.x() * inv, p.y() * inv);
    fit_gram.selfadjointView<Eigen::Lower>().rankUpdate(mn);
    fit_rhs += (p.z() * inv) * mn;
  }
  s.gram = s.gram.selfadjointView<Eigen::Lower>();
  fit_gram = fit_gram.selfadjointView<Eigen::Lower>();
  // A light ridge keeps small neighbourhoods (corners, 1 hop) solvable.
  const double ridge = 1e-6 * (fit_gram.trace() / kMonomials + 1e-300);
  fit_gram.diagonal().array() += ridge;
  const MonomialVector scaled = fit_gram.ldlt().solve(fit_rhs);
  for (int k = 0; k < kMonomials; ++k) {
    const int degree = kExponents[k][0] + kExponents[k][1];
    s.jet(k) = scaled(k) * std::pow(scale, 1 - degree);
  }
  return s;
}

// Sum of squared height differences of `points`' neighbourhood to the
// height function `jet` (already sign-flipped).
double SquaredDistanceToJet(const JetShape& points,
                            const MonomialVector& jet) {
  const double r = points.zz - 2.0 * jet.dot(points.zm) +
                   jet.dot(points.gram * jet);
  return std::max(r, 0.0);
}

// ---- Curvature ring method ------------------------------------------------

// Per hop ring r = 1..hops, ring_samples angles, (k1, k2) at each: entry
// ((r - 1) * ring_samples + k) * 2 + {0, 1}. A ring without points is
// marked invalid.
struct RingShape {
  std::vector<double> samples;
  std::vector<uint8_t> valid;
};

RingShape ComputeRingShape(const SampleNet& net,
                           const std::vector<Neighbour>& hood, int32_t hops,
                           int32_t ring_samples) {
  RingShape s;
  s.samples.assign(static_cast<size_t>(hops) * ring_samples * 2, 0.0);
  s.valid.assign(hops, 0);
  const SamplePoint& c = net.points[hood.front().id];
  struct Entry {
    double angle, k1, k2;
  };
  std::vector<Entry> ring;
  for (int32_t r = 1; r <= hops; ++r) {
    ring.clear();
    for (const Neighbour& n : hood) {
      if (n.hop != r) continue;
      const SamplePoint& q = net.points[n.id];
      const Vec3 d = q.position - c.position;
      ring.push_back({std::atan2(d.dot(c.t2), d.dot(c.t1)), q.k1, q.k2});
    }
    if (ring.empty()) continue;
    s.valid[r - 1] = 1;
    std::sort(ring.begin(), ring.end(),
              [](const Entry& x, const Entry& y) { return x.angle < y.angle; });
    const size_t m = ring.size();
    for (int32_t k = 0; k < ring_samples; ++k) {
      double target = 2.0 * kPi * k / ring_samples;
      if (target > kPi) target -= 2.0 * kPi;  // atan2 range
      const size_t hi_index =
          std::lower_bound(ring.begin(), ring.end(), target,
                           [](const Entry& e, double t) { return e.angle < t; }) -
          ring.begin();
      const Entry& hi = ring[hi_index % m];
      const Entry& lo = ring[(hi_index + m - 1) % m];
      const double a_hi = hi.angle + (hi_index == m ? 2.0 * kPi : 0.0);
      const double a_lo = lo.angle - (hi_index == 0 ? 2.0 * kPi : 0.0);
      const double span = a_hi - a_lo;
      const double w = span > 0.0 ? (target - a_lo) / span : 0.5;
      double* out = &s.samples[((r - 1) * ring_samples + k) * 2];
      out[0] = (1.0 - w) * lo.k1 + w * hi.k1;
      out[1] = (1.0 - w) * lo.k2 + w * hi.k2;
    }
  }
  return s;
}

// Index of the own-frame sample of a point that lies at candidate angle
// sample k when its frame is (s1 t1, s2 t2): angle a -> atan2(s2 sin a,
// s1 cos a).
int32_t CandidateSample(int32_t k, int s1, int s2, int32_t n) {
  if (s1 > 0 && s2 > 0) return k;
  if (s1 > 0) return (n - k) % n;                // -a
  if (s2 > 0) return (n / 2 - k + n) % n;        // pi - a
  return (k + n / 2) % n;                        // a + pi
}

// ---- Per-net descriptor cache ---------------------------------------------

struct PointShapes {
  std::vector<int32_t> slot;  // per net point: index into the shapes, or -1
  std::vector<JetShape> jets;
  std::vector<RingShape> rings;
};

void AddShapes(const SampleNet& net, const std::vector<int32_t>& ids,
               const OrientationOptions& options, PointShapes* shapes) {
  shapes->slot.assign(net.points.size(), -1);
  NeighbourhoodWalker walker(net);
  std::vector<Neighbour> hood;
  for (int32_t id : ids) {
    assert(id >= 0 && id < net.size());
    if (shapes->slot[id] >= 0) continue;
    walker.Collect(id, options.hops, options.min_normal_dot, &hood);
    if (options.method == OrientationMethod::kGeometric) {
      shapes->slot[id] = static_cast<int32_t>(shapes->jets.size());
      shapes->jets.push_back(ComputeJetShape(net, hood));
    } else {
      shapes->slot[id] = static_cast<int32_t>(shapes->rings.size());
      shapes->rings.push_back(
          ComputeRingShape(net, hood, options.hops, options.ring_samples));
    }
  }
}

FrameOrientation Choose(const std::array<double, 4>& mismatch,
                        const std::array<double, 4>& rms) {
  int best = 0;
  for (int c = 1; c < 4; ++c)
    if (mismatch[c] < mismatch[best]) best = c;
  double second = -1.0;
  for (int c = 0; c < 4; ++c)
    if (c != best && (second < 0.0 || mismatch[c] < second))
      second = mismatch[c];
  FrameOrientation o;
  o.s1 = kCandidates[best][0];
  o.s2 = kCandidates[best][1];
  o.residual = rms[best];
  o.ambiguity = second > 0.0 ? mismatch[best] / second : 1.0;
  return o;
}

FrameOrientation OrientGeometric(const JetShape& i, const JetShape& j) {
  std::array<double, 4> mismatch, rms;
  const double count = std::max(i.count + j.count, 1);
  for (int c = 0; c < 4; ++c) {
    const MonomialVector flip = FlipSigns(kCandidates[c][0], kCandidates[c][1]);
    // The candidate frame maps i's local coordinates onto j's local
    // coordinates with t1, t2 flipped: i's points meet j's surface at
    // (s1 x, s2 y), and j's points meet i's surface likewise.
    mismatch[c] =
        SquaredDistanceToJet(i, flip.cwiseProduct(j.jet)) +
        SquaredDistanceToJet(j, flip.cwiseProduct(i.jet));
    rms[c] = std::sqrt(mismatch[c] / count);
  }
  return Choose(mismatch, rms);
}

FrameOrientation OrientRing(const RingShape& i, const RingShape& j,
                            int32_t hops, int32_t n) {
  std::array<double, 4> mismatch, rms;
  int32_t rings = 0;
  for (int32_t r = 0; r < hops; ++r) rings += i.valid[r] && j.valid[r];
  for (int c = 0; c < 4; ++c) {
    double sum = 0.0;
    for (int32_t r = 0; r < hops; ++r) {
      if (!i.valid[r] || !j.valid[r]) continue;
      for (int32_t k = 0; k < n; ++k) {
        const double* a = &i.samples[(r * n + k) * 2];
        const double* b = &j.samples[
            (r * n + CandidateSample(k, kCandidates[c][0], kCandidates[c][1],
                                     n)) *
            2];
        sum += (a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]);
      }
    }
    mismatch[c] = sum;
    rms[c] = rings > 0 ? std::sqrt(sum / (2.0 * n * rings)) : 0.0;
  }
  return Choose(mismatch, rms);
}

}  // namespace

Mat3 OrientedFrame(const SamplePoint& p, int s1, int s2) {
  Mat3 f;
  f.col(0) = p.normal;
  f.col(1) = s1 * p.t1;
  f.col(2) = s2 * p.t2;
  return f;
}

std::vector<FrameOrientation> OrientPairs(const SampleNet& a,
                                          const SampleNet& b,
                                          const std::vector<PointPair>& pairs,
                                          const OrientationOptions& options) {
  assert(options.hops >= 1);
  assert(options.ring_samples >= 4 && options.ring_samples % 2 == 0);
  const bool same = &a == &b;
  std::vector<int32_t> a_ids, b_ids;
  a_ids.reserve(pairs.size() * (same ? 2 : 1));
  b_ids.reserve(pairs.size());
  for (const PointPair& p : pairs) {
    a_ids.push_back(p.a);
    (same ? a_ids : b_ids).push_back(p.b);
  }
  PointShapes a_shapes, b_shapes;
  AddShapes(a, a_ids, options, &a_shapes);
  if (!same) AddShapes(b, b_ids, options, &b_shapes);
  const PointShapes& bs = same ? a_shapes : b_shapes;

  std::vector<FrameOrientation> out;
  out.reserve(pairs.size());
  for (const PointPair& p : pairs) {
    const int32_t sa = a_shapes.slot[p.a], sb = bs.slot[p.b];
    if (options.method == OrientationMethod::kGeometric) {
      out.push_back(OrientGeometric(a_shapes.jets[sa], bs.jets[sb]));
    } else {
      out.push_back(OrientRing(a_shapes.rings[sa], bs.rings[sb], options.hops,
                               options.ring_samples));
    }
  }
  return out;
}

FrameOrientation OrientPair(const SampleNet& a, int32_t i, const SampleNet& b,
                            int32_t j, const OrientationOptions& options) {
  return OrientPairs(a, b, {PointPair{i, j}}, options).front();
}

}  // namespace isodex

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

// `size` leading entries of `hood` (the centre first) are used.
JetShape ComputeJetShape(const SampleNet& net,
                         const std::vector<Neighbour>& hood, size_t size) {
  JetShape s;
  const SamplePoint& c = net.points[hood.front().id];
  std::vector<Vec3> local(size);
  double radial_sq = 0.0;
  for (size_t k = 0; k < size; ++k) {
    const Vec3 d = net.points[hood[k].id].position - c.position;
    local[k] = Vec3(d.dot(c.t1), d.dot(c.t2), d.dot(c.normal));
    radial_sq += local[k].x() * local[k].x() + local[k].y() * local[k].y();
  }
  s.count = static_cast<int32_t>(size);
  // The fit runs in coordinates scaled to the neighbourhood size for
  // conditioning; the moments stay in model units so that shapes of
  // different points (and nets) combine. With one hop (9 points, 10
  // coefficients) the ridge below makes it the minimum-norm cubic through
  // the 3 x 3 stencil.
  const double scale = size > 1 ? std::sqrt(radial_sq / (size - 1)) : 1.0;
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
  s.gram.triangularView<Eigen::StrictlyUpper>() = s.gram.transpose();
  fit_gram.triangularView<Eigen::StrictlyUpper>() = fit_gram.transpose();
  // A light ridge keeps small neighbourhoods (corners, 1 hop) solvable; the
  // trace is at least 1 (the centre's constant monomial).
  const double ridge = 1e-6 * fit_gram.trace() / kMonomials;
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

// Writes a point's rings: per hop ring r = 1..hops, ring_samples angles,
// (k1, k2) at each, entry ((r - 1) * ring_samples + k) * 2 + {0, 1} of
// `samples`; valid[r - 1] is 0 for a ring without points.
void ComputeRingShape(const SampleNet& net, const std::vector<Neighbour>& hood,
                      int32_t hops, int32_t ring_samples, double* samples,
                      uint8_t* valid) {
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
    valid[r - 1] = ring.empty() ? 0 : 1;
    if (ring.empty()) continue;
    std::sort(ring.begin(), ring.end(),
              [](const Entry& x, const Entry& y) { return x.angle < y.angle; });
    // Linear interpolation in angle, around the circle.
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
      double* out = &samples[((r - 1) * ring_samples + k) * 2];
      out[0] = (1.0 - w) * lo.k1 + w * hi.k1;
      out[1] = (1.0 - w) * lo.k2 + w * hi.k2;
    }
  }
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

bool UsesJets(OrientationMethod m) {
  return m != OrientationMethod::kCurvatureRing;
}
bool UsesRings(OrientationMethod m) {
  return m != OrientationMethod::kGeometric;
}

// Descriptors of the points of one net that occur in the pairs; slot[id]
// indexes them (-1: not computed). Rings are stored flat: ring_stride
// doubles and ring_hops validity flags per slot.
struct PointShapes {
  std::vector<int32_t> slot;
  std::vector<JetShape> jets;
  std::vector<double> ring_samples;
  std::vector<uint8_t> ring_valid;
  size_t ring_stride = 0;

  const double* Samples(int32_t s) const {
    return &ring_samples[s * ring_stride];
  }
  const uint8_t* Valid(int32_t s, int32_t hops) const {
    return &ring_valid[static_cast<size_t>(s) * hops];
  }
};

void AddShapes(const SampleNet& net, const std::vector<int32_t>& ids,
               const OrientationOptions& options, PointShapes* shapes) {
  const bool jets = UsesJets(options.method);
  const bool rings = UsesRings(options.method);
  const int32_t walk_hops = std::max(jets ? options.geometric_hops : 0,
                                     rings ? options.ring_hops : 0);
  shapes->slot.assign(net.points.size(), -1);
  shapes->ring_stride =
      static_cast<size_t>(options.ring_hops) * options.ring_samples * 2;
  NeighbourhoodWalker walker(net);
  std::vector<Neighbour> hood;
  int32_t count = 0;
  for (int32_t id : ids) {
    assert(id >= 0 && id < net.size());
    if (shapes->slot[id] >= 0) continue;
    shapes->slot[id] = count++;
    walker.Collect(id, walk_hops, options.min_normal_dot, &hood);
    if (jets) {
      // The walk is breadth first: the first hops form a prefix.
      size_t size = 0;
      while (size < hood.size() && hood[size].hop <= options.geometric_hops)
        ++size;
      shapes->jets.push_back(ComputeJetShape(net, hood, size));
    }
    if (rings) {
      shapes->ring_samples.resize(count * shapes->ring_stride);
      shapes->ring_valid.resize(static_cast<size_t>(count) * options.ring_hops);
      ComputeRingShape(net, hood, options.ring_hops, options.ring_samples,
                       &shapes->ring_samples[(count - 1) * shapes->ring_stride],
                       &shapes->ring_valid[static_cast<size_t>(count - 1) *
                                           options.ring_hops]);
    }
  }
}

// ---- Scoring the four candidates ------------------------------------------

// Per candidate: the mismatch to minimise and its RMS for reporting.
struct Scores {
  std::array<double, 4> mismatch = {};
  std::array<double, 4> rms = {};
};

Scores GeometricScores(const JetShape& i, const JetShape& j) {
  Scores s;
  const double count = std::max(i.count + j.count, 1);
  static const std::array<MonomialVector, 4> kFlips = [] {
    std::array<MonomialVector, 4> f;
    for (int c = 0; c < 4; ++c)
      f[c] = FlipSigns(kCandidates[c][0], kCandidates[c][1]);
    return f;
  }();
  for (int c = 0; c < 4; ++c) {
    const MonomialVector& flip = kFlips[c];
    // The candidate frame maps i's local coordinates onto j's local
    // coordinates with t1, t2 flipped: i's points meet j's surface at
    // (s1 x, s2 y), and j's points meet i's surface likewise.
    s.mismatch[c] = SquaredDistanceToJet(i, flip.cwiseProduct(j.jet)) +
                    SquaredDistanceToJet(j, flip.cwiseProduct(i.jet));
    s.rms[c] = std::sqrt(s.mismatch[c] / count);
  }
  return s;
}

// Rings of i against rings of j read at the candidate's angles.
Scores RingScores(const double* i_samples, const uint8_t* i_valid,
                  const double* j_samples, const uint8_t* j_valid,
                  int32_t hops, int32_t n) {
  Scores s;
  int32_t rings = 0;
  for (int32_t r = 0; r < hops; ++r) rings += i_valid[r] && j_valid[r];
  for (int c = 0; c < 4; ++c) {
    double sum = 0.0;
    for (int32_t r = 0; r < hops; ++r) {
      if (!i_valid[r] || !j_valid[r]) continue;
      for (int32_t k = 0; k < n; ++k) {
        const double* a = &i_samples[(r * n + k) * 2];
        const double* b = &j_samples[
            (r * n + CandidateSample(k, kCandidates[c][0], kCandidates[c][1],
                                     n)) *
            2];
        sum += (a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]);
      }
    }
    s.mismatch[c] = sum;
    s.rms[c] = rings > 0 ? std::sqrt(sum / (2.0 * n * rings)) : 0.0;
  }
  return s;
}

// Mismatches as shares of their sum; equal shares when there is no
// evidence at all.
std::array<double, 4> Shares(const std::array<double, 4>& m) {
  const double total = m[0] + m[1] + m[2] + m[3];
  std::array<double, 4> out;
  for (int c = 0; c < 4; ++c) out[c] = total > 0.0 ? m[c] / total : 0.25;
  return out;
}

FrameOrientation Choose(const std::array<double, 4>& score,
                        const std::array<double, 4>& rms) {
  int best = 0;
  for (int c = 1; c < 4; ++c)
    if (score[c] < score[best]) best = c;
  double second = -1.0;
  for (int c = 0; c < 4; ++c)
    if (c != best && (second < 0.0 || score[c] < second)) second = score[c];
  FrameOrientation o;
  o.s1 = kCandidates[best][0];
  o.s2 = kCandidates[best][1];
  o.residual = rms[best];
  o.ambiguity = second > 0.0 ? score[best] / second : 1.0;
  return o;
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
                                          const OrientationOptions& requested) {
  OrientationOptions options = requested;
  if (options.geometric_hops <= 0)
    options.geometric_hops =
        options.method == OrientationMethod::kCombined ? 1 : 3;
  assert(options.ring_hops >= 1);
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

  const OrientationMethod method = options.method;
  const int32_t ring_hops = options.ring_hops;
  std::vector<FrameOrientation> out;
  out.reserve(pairs.size());
  for (const PointPair& p : pairs) {
    const int32_t sa = a_shapes.slot[p.a], sb = bs.slot[p.b];
    Scores geometric, ring;
    if (UsesJets(method))
      geometric = GeometricScores(a_shapes.jets[sa], bs.jets[sb]);
    if (UsesRings(method))
      ring = RingScores(a_shapes.Samples(sa), a_shapes.Valid(sa, ring_hops),
                        bs.Samples(sb), bs.Valid(sb, ring_hops), ring_hops,
                        options.ring_samples);
    switch (method) {
      case OrientationMethod::kGeometric:
        out.push_back(Choose(geometric.mismatch, geometric.rms));
        break;
      case OrientationMethod::kCurvatureRing:
        out.push_back(Choose(ring.mismatch, ring.rms));
        break;
      case OrientationMethod::kCombined: {
        const std::array<double, 4> g = Shares(geometric.mismatch);
        const std::array<double, 4> r = Shares(ring.mismatch);
        std::array<double, 4> product;
        for (int c = 0; c < 4; ++c) product[c] = g[c] * r[c];
        out.push_back(Choose(product, geometric.rms));
        break;
      }
    }
  }
  return out;
}

FrameOrientation OrientPair(const SampleNet& a, int32_t i, const SampleNet& b,
                            int32_t j, const OrientationOptions& options) {
  return OrientPairs(a, b, {PointPair{i, j}}, options).front();
}

}  // namespace isodex

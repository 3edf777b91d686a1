#include "core/pairing.h"

#include <flann/algorithms/dist.h>
#include <flann/algorithms/kdtree_single_index.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <memory>

namespace isodex {
namespace {

// Signature space. A point maps to (asinh(k1 / f), asinh(k2 / f), jitter),
// f the curvature floor. asinh(k / f) is linear (k / f) for |k| << f and
// sign(k) log(2 |k| / f) for |k| >> f, so the relative tolerance becomes a
// fixed radius: a matching pair (see SignaturesMatch) differs by at most
// tol / (1 - tol) in each of the first two coordinates, hence lies within
// kSignatureRadiusFactor * tol / (1 - tol) in the plane. The k-d tree only
// proposes candidates; SignaturesMatch decides.
//
// The third coordinate is a small deterministic pseudo-random jitter per
// point. Faces of constant curvature (cylinders, cones' rulings, tori's
// circles) give thousands of exactly equal signatures: without it, the
// search would visit all of them for every query (quadratic work) and the
// bounded set of partners would be whatever the tree order yields
// (clustered in one spot). With it, ties are broken by a random-like key, so
// partners spread over the face and the bounded search prunes.
constexpr double kSignatureRadiusFactor = 1.4142135623730951;  // sqrt(2)
constexpr double kJitterFraction = 0.05;  // of the signature radius

uint64_t SplitMix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

double Jitter(int32_t id, uint64_t salt) {
  return static_cast<double>(SplitMix64(static_cast<uint64_t>(id) ^ salt) >>
                             11) *
         0x1.0p-53;
}

double NetDiagonal(const SampleNet& net) {
  Box3 box;
  for (const SamplePoint& p : net.points) box.Add(p.position);
  return box.Diagonal();
}

double ResolveFloor(const PairingOptions& options, const SampleNet& a,
                    const SampleNet& b) {
  if (options.curvature_floor > 0.0) return options.curvature_floor;
  const double diagonal = std::max(NetDiagonal(a), NetDiagonal(b));
  return diagonal > 0.0 ? 1.0 / diagonal : 1.0;
}

// Sorted, unique, non-umbilic ids.
std::vector<int32_t> Eligible(const SampleNet& net,
                              const std::vector<int32_t>& ids) {
  std::vector<int32_t> out;
  out.reserve(ids.size());
  for (int32_t id : ids) {
    assert(id >= 0 && id < net.size());
    if (!net.points[id].umbilic) out.push_back(id);
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

struct SignatureSpace {
  double floor;
  double jitter_scale;
  double search_radius_sq;

  void Fill(const SamplePoint& p, int32_t id, uint64_t salt,
            float* out) const {
    out[0] = static_cast<float>(std::asinh(p.k1 / floor));
    out[1] = static_cast<float>(std::asinh(p.k2 / floor));
    out[2] = static_cast<float>(jitter_scale * Jitter(id, salt));
  }
};

constexpr uint64_t kTreeSalt = 0x5EEDC0FFEEull;
constexpr uint64_t kQuerySalt = 0xA11CEB0Bull;

// For each a-id, its matching b-ids nearest in signature space first, at
// most max_partners, skipping b == a when `same_net`. Emits (a, b).
std::vector<PointPair> QueryPartners(const SampleNet& a,
                                     const std::vector<int32_t>& a_ids,
                                     const SampleNet& b,
                                     const std::vector<int32_t>& b_ids,
                                     const PairingOptions& options,
                                     bool same_net) {
  std::vector<PointPair> pairs;
  const int32_t max_partners = options.max_partners_per_point;
  if (a_ids.empty() || b_ids.empty() || max_partners <= 0) return pairs;
  const double tol = options.relative_tolerance;
  assert(tol > 0.0 && tol < 1.0);

  SignatureSpace space;
  space.floor = ResolveFloor(options, a, b);
  const double radius = kSignatureRadiusFactor * tol / (1.0 - tol);
  space.jitter_scale = kJitterFraction * radius;
  // Slightly enlarged for float rounding of the coordinates.
  space.search_radius_sq =
      1.001 * (radius * radius + space.jitter_scale * space.jitter_scale);

  // One tree over the b side; in the same net, queries use the same jitter
  // so that a point finds itself at distance 0 (and skips it).
  const uint64_t query_salt = same_net ? kTreeSalt : kQuerySalt;
  std::vector<float> tree_data(3 * b_ids.size());
  for (size_t k = 0; k < b_ids.size(); ++k)
    space.Fill(b.points[b_ids[k]], b_ids[k], kTreeSalt, &tree_data[3 * k]);
  std::vector<float> query_data(3 * a_ids.size());
  for (size_t k = 0; k < a_ids.size(); ++k)
    space.Fill(a.points[a_ids[k]], a_ids[k], query_salt, &query_data[3 * k]);

  flann::Matrix<float> tree_matrix(tree_data.data(), b_ids.size(), 3);
  // Exact single-tree index; no randomness, so results are deterministic.
  flann::KDTreeSingleIndex<flann::L2<float>> index(
      tree_matrix, flann::KDTreeSingleIndexParams(10));
  index.buildIndex();

  // Room for the point itself and for candidates that the exact test drops.
  const int32_t cap = 2 * max_partners + 2;
  flann::SearchParams params(flann::FLANN_CHECKS_UNLIMITED, 0.0f, true);
  params.max_neighbors = cap;
  std::vector<size_t> found(static_cast<size_t>(cap));
  std::vector<float> dists(static_cast<size_t>(cap));
  flann::Matrix<size_t> found_matrix(found.data(), 1, cap);
  flann::Matrix<float> dist_matrix(dists.data(), 1, cap);

  pairs.reserve(a_ids.size() * static_cast<size_t>(max_partners));
  const double min_separation_sq =
      same_net ? std::pow(options.min_separation * a.spacing, 2) : -1.0;
  for (size_t k = 0; k < a_ids.size(); ++k) {
    flann::Matrix<float> query(&query_data[3 * k], 1, 3);
    std::fill(found.begin(), found.end(), static_cast<size_t>(-1));
    index.radiusSearch(query, found_matrix, dist_matrix,
                       static_cast<float>(space.search_radius_sq), params);
    const int32_t ia = a_ids[k];
    const SamplePoint& pa = a.points[ia];
    int32_t kept = 0;
    for (int32_t c = 0; c < cap && kept < max_partners; ++c) {
      if (found[c] == static_cast<size_t>(-1)) break;
      const int32_t ib = b_ids[found[c]];
      if (same_net && ib == ia) continue;
      const SamplePoint& pb = b.points[ib];
      if (!SignaturesMatch(pa, pb, tol, space.floor)) continue;
      if (same_net &&
          (pa.position - pb.position).squaredNorm() < min_separation_sq)
        continue;
      pairs.push_back({ia, ib});
      ++kept;
    }
  }
  return pairs;
}

}  // namespace

bool SignaturesMatch(const SamplePoint& p, const SamplePoint& q,
                     double relative_tolerance, double curvature_floor) {
  auto close = [&](double x, double y) {
    const double scale =
        std::max({std::abs(x), std::abs(y), curvature_floor});
    return std::abs(x - y) <= relative_tolerance * scale;
  };
  return close(p.k1, q.k1) && close(p.k2, q.k2);
}

std::vector<PointPair> PairPointsWithin(const SampleNet& net,
                                        const std::vector<int32_t>& ids,
                                        const PairingOptions& options) {
  const std::vector<int32_t> eligible = Eligible(net, ids);
  if (eligible.size() < 2) return {};
  std::vector<PointPair> pairs =
      QueryPartners(net, eligible, net, eligible, options, true);
  for (PointPair& p : pairs)
    if (p.a > p.b) std::swap(p.a, p.b);
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  return pairs;
}

std::vector<PointPair> PairPointsBetween(const SampleNet& a,
                                         const std::vector<int32_t>& a_ids,
                                         const SampleNet& b,
                                         const std::vector<int32_t>& b_ids,
                                         const PairingOptions& options) {
  std::vector<PointPair> pairs = QueryPartners(
      a, Eligible(a, a_ids), b, Eligible(b, b_ids), options, false);
  std::sort(pairs.begin(), pairs.end());
  return pairs;
}

SampleNet FlippedNet(const SampleNet& net) {
  SampleNet out = net;
  for (SamplePoint& p : out.points) {
    p.normal = -p.normal;
    std::swap(p.t1, p.t2);
    const double k1 = p.k1;
    p.k1 = -p.k2;
    p.k2 = -k1;
  }
  return out;
}

std::vector<PointPair> PairFlippedPoints(const SampleNet& a, const SampleNet& a_flipped,
                                         const std::vector<int32_t>& a_ids,
                                         const SampleNet& b,
                                         const std::vector<int32_t>& b_ids, bool same_net,
                                         const PairingOptions& options) {
  const auto any_unoriented = [](const SampleNet& net, const std::vector<int32_t>& ids) {
    for (int32_t i : ids)
      if (!net.points[i].oriented) return true;
    return false;
  };
  if (!any_unoriented(a, a_ids) && !any_unoriented(b, b_ids)) return {};
  std::vector<PointPair> pairs = QueryPartners(a_flipped, Eligible(a_flipped, a_ids), b,
                                               Eligible(b, b_ids), options, same_net);
  pairs.erase(std::remove_if(pairs.begin(), pairs.end(),
                             [&](const PointPair& p) {
                               return a.points[p.a].oriented && b.points[p.b].oriented;
                             }),
              pairs.end());
  if (same_net)
    for (PointPair& p : pairs)
      if (p.a > p.b) std::swap(p.a, p.b);
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  return pairs;
}

}  // namespace isodex

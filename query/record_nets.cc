// The nets and descriptors of stored records (declared in
// query/similar_search.h).
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <random>
#include <set>
#include <unordered_map>

#include "core/descriptors.h"
#include "core/model_match.h"
#include "query/similar_search.h"

namespace isodex {
namespace {

double SpacingOf(const PartRecord& r) {
  if (r.signature_spacing > 0) return r.signature_spacing;  // stored thinned
  if (r.detection.spacing > 0) return r.detection.spacing;
  int64_t n = 0;
  for (const FaceSignatures& f : r.signatures) n += static_cast<int64_t>(f.points.size());
  return n > 0 && r.model.area > 0 ? std::sqrt(r.model.area / static_cast<double>(n)) : 1.0;
}

// The points of a record's stored signatures (faces: all when empty), each
// standing for its face's area over the face's point count.
std::vector<SamplePoint> PointsFromRecord(const PartRecord& record,
                                          const std::vector<int32_t>& faces) {
  const std::set<int32_t> keep(faces.begin(), faces.end());
  std::vector<SamplePoint> points;
  for (const FaceSignatures& fs : record.signatures) {
    if (!keep.empty() && !keep.count(fs.face)) continue;
    if (fs.points.empty()) continue;
    const double area =
        fs.face >= 0 && fs.face < static_cast<int32_t>(record.model.faces.size())
            ? record.model.faces[fs.face].area / static_cast<double>(fs.points.size())
            : 0.0;
    for (const StoredSignature& s : fs.points) {
      SamplePoint p;
      p.position = s.position.cast<double>();
      p.normal = s.normal.cast<double>().normalized();
      p.t1 = s.t1.cast<double>();
      p.t1 = (p.t1 - p.t1.dot(p.normal) * p.normal).normalized();
      p.t2 = p.normal.cross(p.t1);
      p.k1 = s.k1;
      p.k2 = s.k2;
      p.umbilic = s.umbilic;
      p.oriented = s.oriented;
      p.face = fs.face;
      p.area = area;
      points.push_back(p);
    }
  }
  return points;
}

// One pass of the greedy Poisson-disk thinning: the points (in `order`)
// kept when no kept point of their face lies within r.
std::vector<int32_t> DiskThinned(const std::vector<SamplePoint>& points,
                                 const std::vector<int32_t>& order, double r,
                                 int32_t max_points) {
  std::vector<int32_t> kept;
  const double inv = 1.0 / r;
  std::unordered_map<int64_t, std::vector<int32_t>> grid;
  grid.reserve(static_cast<size_t>(2 * max_points));
  auto cell = [&](const Vec3& x, int k) { return static_cast<int64_t>(std::floor(x[k] * inv)); };
  auto key = [](int64_t x, int64_t y, int64_t z) {
    return ((x & 0x1FFFFF) << 42) | ((y & 0x1FFFFF) << 21) | (z & 0x1FFFFF);
  };
  const double r2 = r * r;
  for (int32_t i : order) {
    const Vec3& x = points[i].position;
    const int64_t cx = cell(x, 0), cy = cell(x, 1), cz = cell(x, 2);
    bool near = false;
    for (int64_t dx = -1; dx <= 1 && !near; ++dx)
      for (int64_t dy = -1; dy <= 1 && !near; ++dy)
        for (int64_t dz = -1; dz <= 1 && !near; ++dz) {
          auto it = grid.find(key(cx + dx, cy + dy, cz + dz));
          if (it == grid.end()) continue;
          for (int32_t j : it->second)
            if (points[j].face == points[i].face &&
                (points[j].position - x).squaredNorm() < r2) {
              near = true;
              break;
            }
        }
    if (near) continue;
    grid[key(cx, cy, cz)].push_back(i);
    kept.push_back(i);
  }
  return kept;
}

// The kept points in index order, each standing for its face's area over
// the face's kept count.
std::vector<SamplePoint> WithFaceAreaSpread(const std::vector<SamplePoint>& points,
                                            std::vector<int32_t> kept) {
  std::map<int32_t, std::pair<double, int32_t>> face_area;  // face -> (area, kept)
  for (const SamplePoint& p : points) face_area[p.face].first += p.area;
  std::sort(kept.begin(), kept.end());
  for (int32_t i : kept) face_area[points[i].face].second++;
  std::vector<SamplePoint> out;
  out.reserve(kept.size());
  for (int32_t i : kept) {
    SamplePoint p = points[i];
    const auto& fa = face_area[p.face];
    p.area = fa.first / std::max(1, fa.second);
    out.push_back(p);
  }
  return out;
}

// The number of points no thinning removes: min(kThinnedFacePoints, the
// face's points) for each face.
int64_t FloorPoints(const std::vector<SamplePoint>& points) {
  std::unordered_map<int32_t, int32_t> per_face;
  for (const SamplePoint& p : points) per_face[p.face]++;
  int64_t floor = 0;
  for (const auto& [face, count] : per_face) floor += std::min(count, kThinnedFacePoints);
  return floor;
}

// Tops up each face of `kept` (indices into points) that holds fewer than
// min(kThinnedFacePoints, its points) with its points farthest from the
// face's kept ones (farthest-point order, ties in `order`), so that a small
// face keeps enough points for a frame of its own (a planar face votes only
// with FaceVoteOptions::min_points).
void AddFaceFloor(const std::vector<SamplePoint>& points, const std::vector<int32_t>& order,
                  std::vector<int32_t>* kept) {
  std::vector<uint8_t> is_kept(points.size(), 0);
  for (int32_t i : *kept) is_kept[i] = 1;
  std::unordered_map<int32_t, std::vector<int32_t>> face_points;
  for (int32_t i : order) face_points[points[i].face].push_back(i);
  for (const auto& [face, all] : face_points) {
    const size_t want = std::min<size_t>(all.size(), static_cast<size_t>(kThinnedFacePoints));
    // Squared distance of each of the face's points to its nearest kept
    // point of the face (kept points: -1).
    std::vector<double> d2(all.size(), std::numeric_limits<double>::infinity());
    size_t have = 0;
    auto take = [&](size_t t) {
      d2[t] = -1.0;
      ++have;
      for (size_t s = 0; s < all.size(); ++s)
        if (d2[s] >= 0)
          d2[s] = std::min(d2[s], (points[all[s]].position - points[all[t]].position).squaredNorm());
    };
    for (size_t s = 0; s < all.size(); ++s)
      if (is_kept[all[s]]) take(s);
    while (have < want) {
      size_t best = all.size();
      for (size_t s = 0; s < all.size(); ++s)
        if (d2[s] >= 0 && (best == all.size() || d2[s] > d2[best])) best = s;
      if (best == all.size()) break;
      kept->push_back(all[best]);
      take(best);
    }
  }
}

// Greedy Poisson-disk thinning per face (ThinnedNetFromRecord), then the
// per-face floor (AddFaceFloor). Returns the kept points (areas adjusted)
// and sets *scale to sqrt(n / disk-thinned kept): the spacing is that of
// the disk packing, which the floor does not change on the larger faces.
std::vector<SamplePoint> ThinPoints(std::vector<SamplePoint> points, int32_t max_points,
                                    uint64_t seed, double* scale) {
  *scale = 1.0;
  const int32_t n = static_cast<int32_t>(points.size());
  // Up to 1.1 max_points plus the per-face floor (what the thinning itself
  // may leave): as stored.
  if (max_points <= 0 || n <= 1.1 * max_points + static_cast<double>(FloorPoints(points)))
    return points;
  double total = 0.0;
  for (const SamplePoint& p : points) total += p.area;
  if (!(total > 0)) return points;
  std::vector<int32_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::mt19937_64 rng(seed);
  std::shuffle(order.begin(), order.end(), rng);
  // A maximal random disk packing holds about 0.7 / r^2 points per area;
  // on a regular stored grid the count jumps near the grid step, so r is
  // bisected, keeping the largest result of at most 1.1 max_points (or
  // the smallest one when none is).
  double r = std::sqrt(0.7 * total / max_points);
  double lo = 0.0, hi = 0.0;  // r keeping too many / too few (0: unknown)
  std::vector<int32_t> kept, best;
  for (int pass = 0; pass < 6; ++pass) {
    kept = DiskThinned(points, order, r, max_points);
    const double ratio = static_cast<double>(kept.size()) / max_points;
    const bool fits = ratio <= 1.1;
    if (best.empty() || (fits && (best.size() > 1.1 * max_points || kept.size() > best.size())) ||
        (!fits && best.size() > 1.1 * max_points && kept.size() < best.size()))
      best = kept;
    if (fits && ratio >= 0.8) break;
    if (fits) hi = r; else lo = r;
    r = lo > 0 && hi > 0 ? 0.5 * (lo + hi) : r * std::sqrt(ratio);
  }
  const size_t packed = best.size();
  AddFaceFloor(points, order, &best);
  std::vector<SamplePoint> out = WithFaceAreaSpread(points, std::move(best));
  *scale = std::sqrt(static_cast<double>(n) / std::max<size_t>(1, packed));
  return out;
}

}  // namespace

SampleNet NetFromRecord(const PartRecord& record, const std::vector<int32_t>& faces,
                        int32_t pairing_points) {
  return NetFromPoints(PointsFromRecord(record, faces), SpacingOf(record), pairing_points);
}

SampleNet ThinnedNetFromRecord(const PartRecord& record, const std::vector<int32_t>& faces,
                               int32_t pairing_points, int32_t max_points, uint64_t seed) {
  double scale = 1.0;
  std::vector<SamplePoint> points =
      ThinPoints(PointsFromRecord(record, faces), max_points, seed, &scale);
  return NetFromPoints(std::move(points), SpacingOf(record) * scale, pairing_points);
}

void ThinRecordSignatures(PartRecord* record, int32_t max_points, uint64_t seed) {
  const SampleNet net = ThinnedNetFromRecord(*record, {}, 0, max_points, seed);
  int64_t stored = 0;
  for (const FaceSignatures& f : record->signatures) stored += static_cast<int64_t>(f.points.size());
  if (static_cast<int64_t>(net.points.size()) == stored) return;  // kept as they are
  record->signatures = SignaturesFromNet(net);
  record->signature_spacing = net.spacing;
}

PartDescriptors DescriptorsFromRecord(const PartRecord& record) {
  const SampleNet net = NetFromRecord(record, {}, 0);
  Descriptors d = ComputeDescriptors(net, record.model);
  PartDescriptors out;
  out.global = std::move(d.global);
  out.per_face = std::move(d.per_face);
  return out;
}

}  // namespace isodex

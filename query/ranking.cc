#include "query/ranking.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

#include "storage/vector_rows.h"

namespace isodex {
namespace {

// Per query face (k in [0, nf)), each part's best face distance: slot s of
// part slot_key[s] holds best[s * nf + k] (infinity: not seen); `worst` the
// farthest distance seen.
struct FaceDistances {
  std::vector<int64_t> slot_key;
  std::vector<double> best;
  double worst = 0.0;
};

absl::StatusOr<FaceDistances> NearestFaces(const VectorIndex& face,
                                           const RankOptions& options,
                                           const PartDescriptors& desc,
                                           const std::vector<int32_t>& faces,
                                           int64_t self_key) {
  const size_t nf = faces.size();
  const double kNone = std::numeric_limits<double>::infinity();
  std::unordered_map<int64_t, int32_t> slot;  // key -> slot
  FaceDistances out;
  const float eps = EpsFor(face, options.approximate_above, options.face_eps);
  for (size_t k = 0; k < nf; ++k) {
    const int32_t f = faces[k];
    if (f >= static_cast<int32_t>(desc.per_face.size()) ||
        static_cast<int32_t>(desc.per_face[f].size()) != face.dims())
      continue;
    absl::StatusOr<std::vector<Neighbor>> nn =
        face.Knn(desc.per_face[f], options.face_neighbours, eps);
    if (!nn.ok()) return nn.status();
    for (const Neighbor& n : *nn) {
      const int64_t key = RowKey(n.id);
      if (key == self_key) continue;
      out.worst = std::max(out.worst, static_cast<double>(n.distance));
      auto [it, added] = slot.try_emplace(key, static_cast<int32_t>(out.slot_key.size()));
      if (added) {
        out.slot_key.push_back(key);
        out.best.resize(out.best.size() + nf, kNone);
      }
      double& b = out.best[static_cast<size_t>(it->second) * nf + k];
      b = std::min(b, static_cast<double>(n.distance));
    }
  }
  return out;
}

// An area-weighted median: the query faces in order of distance, the
// best ones making up half of the query's area, their area-weighted
// mean distance. Small faces of a part sampled coarsely (a feature
// inside a larger part gets fewer points, a small fillet none) have
// noisy descriptors or none, and must not hide it. Face areas come
// from the descriptors (0.5 ln area, core/descriptors.h).
RankedParts AreaWeightedMedians(const FaceDistances& fd, const PartDescriptors& desc,
                                const std::vector<int32_t>& faces) {
  const size_t nf = faces.size();
  const double kNone = std::numeric_limits<double>::infinity();
  std::vector<double> area(nf, 1.0);
  double total = 0.0;
  for (size_t k = 0; k < nf; ++k) {
    if (faces[k] < static_cast<int32_t>(desc.per_face.size()) &&
        desc.per_face[faces[k]].size() > 11)
      area[k] = std::exp(2.0 * desc.per_face[faces[k]][11]);
    total += area[k];
  }
  std::vector<std::pair<double, double>> per_face(nf);  // (distance, area)
  RankedParts ranked;
  ranked.reserve(fd.slot_key.size());
  for (size_t s = 0; s < fd.slot_key.size(); ++s) {
    for (size_t k = 0; k < nf; ++k) {
      const double b = fd.best[s * nf + k];
      per_face[k] = {b == kNone ? fd.worst + 1.0 : b, area[k]};
    }
    std::sort(per_face.begin(), per_face.end());
    double d = 0.0, a = 0.0;
    for (const auto& [dist, ar] : per_face) {
      d += dist * ar;
      a += ar;
      if (a >= 0.5 * total) break;
    }
    ranked.push_back({a > 0 ? d / a : fd.worst + 1.0, fd.slot_key[s]});
  }
  return ranked;
}

// Face queries: the parts by area-weighted median face distance, at most
// `want`, nearest first.
absl::StatusOr<RankedParts> RankByFaces(const VectorIndex& face, const RankOptions& options,
                                        const PartDescriptors& desc,
                                        const std::vector<int32_t>& faces, int64_t self_key,
                                        int32_t want) {
  absl::StatusOr<FaceDistances> fd = NearestFaces(face, options, desc, faces, self_key);
  if (!fd.ok()) return fd.status();
  RankedParts ranked = AreaWeightedMedians(*fd, desc, faces);
  if (static_cast<int32_t>(ranked.size()) > want) {
    std::partial_sort(ranked.begin(), ranked.begin() + want, ranked.end());
    ranked.resize(want);
  } else {
    std::sort(ranked.begin(), ranked.end());
  }
  return ranked;
}

}  // namespace

float EpsFor(const VectorIndex& index, int64_t approximate_above, float eps) {
  return approximate_above > 0 && index.size() > approximate_above ? eps : 0.0f;
}

absl::StatusOr<RankedParts> RankParts(const VectorIndex& global, const VectorIndex& face,
                                      const RankOptions& options, const PartDescriptors& desc,
                                      const std::vector<int32_t>& faces, int64_t self_key,
                                      int32_t want) {
  RankedParts ranked;
  if (faces.empty()) {
    if (global.size() > 0 && static_cast<int32_t>(desc.global.size()) == global.dims()) {
      const float eps = EpsFor(global, options.approximate_above, options.global_eps);
      absl::StatusOr<std::vector<Neighbor>> nn = global.Knn(desc.global, want + 1, eps);
      if (!nn.ok()) return nn.status();
      for (const Neighbor& n : *nn)
        if (RowKey(n.id) != self_key) ranked.push_back({n.distance, RowKey(n.id)});
    }
  } else if (face.size() > 0) {
    absl::StatusOr<RankedParts> by_faces =
        RankByFaces(face, options, desc, faces, self_key, want);
    if (!by_faces.ok()) return by_faces.status();
    ranked = *std::move(by_faces);
  }
  if (static_cast<int32_t>(ranked.size()) > want) ranked.resize(want);
  return ranked;
}

}  // namespace isodex

#include "core/spectral_merge.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>

namespace isodex {
namespace spectral {
namespace {

// A pair of parts needs this many boundary items to be adjacent.
constexpr int kMinBoundary = 3;

// The q-quantile (0 <= q <= 1, nearest rank) of a sample; -inf if empty.
double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return -std::numeric_limits<double>::infinity();
  const size_t rank = std::min(
      v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size())));
  std::nth_element(v.begin(), v.begin() + rank, v.end());
  return v[rank];
}

// Squared standard error of the median of a sample, from its median absolute
// deviation: (1.2533 * 1.4826 MAD)^2 / n (normal approximation).
double MedianVariance(const std::vector<double>& v) {
  if (v.size() < 2) return 0.0;
  const double med = Quantile(v, 0.5);
  std::vector<double> dev(v.size());
  for (size_t i = 0; i < v.size(); ++i) dev[i] = std::abs(v[i] - med);
  const double sd = 1.4826 * Quantile(dev, 0.5);
  return 1.5708 * sd * sd / static_cast<double>(v.size());
}

bool TagsConflict(const Tags& x, const Tags& y) {
  for (const auto& [split_x, sibling_x] : x) {
    for (const auto& [split_y, sibling_y] : y) {
      if (split_x == split_y && sibling_x != sibling_y) return true;
    }
  }
  return false;
}

// True when `item` is among the first k entries of `list`.
bool InFirstNeighbors(const std::vector<std::pair<int, double>>& list, int item,
                      int k) {
  const int end = std::min<int>(k, list.size());
  for (int r = 0; r < end; ++r) {
    if (list[r].first == item) return true;
  }
  return false;
}

// The log densities of each part's items and of each pair of parts'
// boundary items.
struct PartDensities {
  std::vector<std::vector<double>> part;
  std::map<std::pair<int, int>, std::vector<double>> boundary;
};

PartDensities DensitiesOfParts(const Context& ctx,
                               const std::vector<int>& label, int k, int kb) {
  const int n = static_cast<int>(label.size());
  PartDensities densities;
  densities.part.resize(k);
  std::vector<int> seen;
  for (int i = 0; i < n; ++i) {
    const int a = label[i];
    if (a < 0) continue;
    densities.part[a].push_back(ctx.log_density[i]);
    seen.clear();
    const auto& list = ctx.neighbors[i];
    for (int r = 0; r < std::min<int>(kb, list.size()); ++r) {
      const int j = list[r].first;
      const int b = label[j];
      if (b < 0 || b == a ||
          std::find(seen.begin(), seen.end(), b) != seen.end() ||
          !InFirstNeighbors(ctx.neighbors[j], i, kb)) {
        continue;
      }
      seen.push_back(b);
      densities.boundary[{std::min(a, b), std::max(a, b)}].push_back(
          ctx.log_density[i]);
    }
  }
  return densities;
}

// A pair of parts no density valley separates.
struct Candidate {
  double valley;
  int a, b;
};

// The pairs of adjacent parts whose boundary is no valley, in order of
// decreasing valley ratio.
std::vector<Candidate> MergeCandidates(const PartDensities& densities,
                                       const std::vector<Tags>& tags,
                                       const SpectralOptions& o) {
  const int k = static_cast<int>(densities.part.size());
  const double log_threshold = std::log(o.merge_valley);
  std::vector<double> peak(k), var(k);
  for (int a = 0; a < k; ++a) {
    peak[a] = Quantile(densities.part[a], o.valley_quantile);
    var[a] = MedianVariance(densities.part[a]);
  }
  std::vector<Candidate> candidates;
  for (const auto& [ab, border] : densities.boundary) {
    if (static_cast<int>(border.size()) < kMinBoundary ||
        TagsConflict(tags[ab.first], tags[ab.second])) {
      continue;
    }
    const int low = peak[ab.first] <= peak[ab.second] ? ab.first : ab.second;
    const double valley = Quantile(border, o.valley_quantile) - peak[low];
    const double se = std::sqrt(MedianVariance(border) + var[low]);
    if (valley >= log_threshold - o.valley_significance * se) {
      candidates.push_back({valley, ab.first, ab.second});
    }
  }
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const Candidate& x, const Candidate& y) {
                     return x.valley > y.valley;
                   });
  return candidates;
}

// Merges each candidate pair whose parts are both still unmerged this
// round; compacts labels and tags. Returns the new number of parts.
int MergePairs(const std::vector<Candidate>& candidates, int k,
               std::vector<int>* labels, std::vector<Tags>* tags) {
  std::vector<int> target(k);
  std::iota(target.begin(), target.end(), 0);
  std::vector<char> used(k, 0);
  for (const Candidate& c : candidates) {
    if (used[c.a] || used[c.b]) continue;
    used[c.a] = used[c.b] = 1;
    target[c.b] = c.a;
    (*tags)[c.a].insert((*tags)[c.a].end(), (*tags)[c.b].begin(),
                        (*tags)[c.b].end());
  }
  std::vector<int> compact(k, -1);
  std::vector<Tags> new_tags;
  int next = 0;
  for (int a = 0; a < k; ++a) {
    if (target[a] == a) {
      compact[a] = next++;
      new_tags.push_back(std::move((*tags)[a]));
    }
  }
  *tags = std::move(new_tags);
  for (int& l : *labels) {
    if (l >= 0) l = compact[target[l]];
  }
  return next;
}

}  // namespace

void MergePartsWithoutValley(const Context& ctx, std::vector<int>* labels,
                             int* n_parts, std::vector<Tags>* tags) {
  const SpectralOptions& o = *ctx.options;
  const int kb = std::min(o.density_neighbors, o.knn);
  while (*n_parts > 1) {
    const int k = *n_parts;
    const std::vector<Candidate> candidates =
        MergeCandidates(DensitiesOfParts(ctx, *labels, k, kb), *tags, o);
    if (candidates.empty()) break;
    *n_parts = MergePairs(candidates, k, labels, tags);
  }
}

}  // namespace spectral
}  // namespace isodex

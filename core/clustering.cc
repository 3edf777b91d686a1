#include "core/clustering.h"

#include <algorithm>

#include <cassert>
#include <cstddef>
#include <cstdint>
#include <map>
#include <utility>

namespace isodex {
namespace {

double Choose2(double n) { return 0.5 * n * (n - 1.0); }

}  // namespace

double AdjustedRandIndex(const std::vector<int>& a, const std::vector<int>& b) {
  assert(a.size() == b.size());
  const double n = static_cast<double>(a.size());
  if (a.size() < 2) return 1.0;
  // Contingency table and its marginals.
  std::map<std::pair<int, int>, int64_t> table;
  std::map<int, int64_t> rows, cols;
  for (size_t i = 0; i < a.size(); ++i) {
    ++table[{a[i], b[i]}];
    ++rows[a[i]];
    ++cols[b[i]];
  }
  double index = 0.0, sum_rows = 0.0, sum_cols = 0.0;
  for (const auto& [key, count] : table) index += Choose2(count);
  for (const auto& [key, count] : rows) sum_rows += Choose2(count);
  for (const auto& [key, count] : cols) sum_cols += Choose2(count);
  const double expected = sum_rows * sum_cols / Choose2(n);
  const double maximum = 0.5 * (sum_rows + sum_cols);
  if (maximum == expected) {
    // Both trivial (one group or all singletons): defined by equality.
    return (rows.size() == cols.size() && table.size() == rows.size()) ? 1.0
                                                                       : 0.0;
  }
  return (index - expected) / (maximum - expected);
}

void SetOrderedClusters(std::vector<Cluster> clusters, Clustering* result) {
  std::sort(clusters.begin(), clusters.end(), [](const Cluster& a, const Cluster& b) {
    if (a.weight != b.weight) return a.weight > b.weight;
    if (a.density != b.density) return a.density > b.density;
    return a.members[0] < b.members[0];
  });
  for (size_t c = 0; c < clusters.size(); ++c)
    for (int i : clusters[c].members) result->labels[i] = static_cast<int>(c);
  result->k = static_cast<int>(clusters.size());
  result->clusters = std::move(clusters);
}

}  // namespace isodex

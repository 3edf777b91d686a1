// Candidate ranking of a similar search by the descriptor indexes (internal
// to query/similar_search).
#ifndef ISODEX_QUERY_RANKING_H_
#define ISODEX_QUERY_RANKING_H_

#include <cstdint>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "storage/part_record.h"
#include "storage/vector_index.h"

namespace isodex {

// Candidates as (descriptor distance, store key), nearest first.
using RankedParts = std::vector<std::pair<double, int64_t>>;

struct RankOptions {
  // Feature queries: nearest face descriptors looked up per query face.
  int32_t face_neighbours = 1024;
  // An index of more rows than this is searched approximately, with
  // VectorIndex::Knn's eps: global_eps for the global descriptors,
  // face_eps for the face descriptors (SimilarOptions).
  int64_t approximate_above = 0;
  float global_eps = 0.0f;
  float face_eps = 0.0f;
};

// The eps to search `index` with: `eps` above approximate_above rows
// (when that is > 0), else 0 (exact).
float EpsFor(const VectorIndex& index, int64_t approximate_above, float eps);

// Whole-part queries (`faces` empty): the want nearest parts by global
// descriptor (none when the index is empty or the query's descriptor has
// another dimension). Feature queries: per query face its
// `face_neighbours` nearest face descriptors; a part's distance is an
// area-weighted median over the query faces of its best face's distance (a
// face it lacks counts as the farthest distance seen, plus one). The part
// `self_key` (-1: none) is left out; at most `want` parts. Errors of the
// index's Knn are passed on.
absl::StatusOr<RankedParts> RankParts(const VectorIndex& global, const VectorIndex& face,
                                      const RankOptions& options, const PartDescriptors& desc,
                                      const std::vector<int32_t>& faces, int64_t self_key,
                                      int32_t want);

}  // namespace isodex

#endif  // ISODEX_QUERY_RANKING_H_

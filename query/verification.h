// Verification of a similar-search candidate against the query (internal to
// query/similar_search): the query's net and info, and the best admitted
// match between two nets, scored.
#ifndef ISODEX_QUERY_VERIFICATION_H_
#define ISODEX_QUERY_VERIFICATION_H_

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "core/model_info.h"
#include "core/sample_net.h"
#include "query/net_cache.h"
#include "query/similar_search.h"

namespace isodex {

// InvalidArgument naming `name` and its face range when a face of `faces`
// is not one of the record's.
absl::Status CheckFaces(const PartRecord& r, const std::vector<int32_t>& faces,
                        const std::string& name);

// The faces sorted, without repeats.
std::vector<int32_t> DistinctFaces(std::vector<int32_t> faces);

// The query's net for verification: the prepared net of the whole part
// (restricted to `faces` when not empty) with its pairing subset.
SampleNet QueryNet(const PreparedNet& prepared, const std::vector<int32_t>& faces,
                   int32_t pairing_points);

// The query's model info: the part's, or for a feature query (faces not
// empty) the box, diagonal, area and centroid of its net.
ModelInfo QueryInfo(const ModelInfo& model, const SampleNet& net,
                    const std::vector<int32_t>& faces);

// The best-scoring match of the query net onto the candidate's admitted by
// `mode` (MatchModels), as a result for `cand_id` (rank and descriptor
// distance 0); nullopt when none validates. `self_maps`: the query part's
// (PreparedNet::self_maps), used by whole-part queries only.
std::optional<SimilarResult> BestMatch(const SampleNet& qnet, const ModelInfo& qinfo,
                                       bool feature_query,
                                       const std::vector<RigidTransform>& self_maps,
                                       const std::string& cand_id, const SampleNet& cnet,
                                       const ModelInfo& cinfo, MirroredMode mode);

}  // namespace isodex

#endif  // ISODEX_QUERY_VERIFICATION_H_

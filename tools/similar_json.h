// The isodex.similar/1 JSON of a similar-parts response: written by
// `isodex similar --json` and by `isodex query similar` (the same document
// locally and over gRPC; tests/grpc_service_test.cc compares the two).
#ifndef ISODEX_TOOLS_SIMILAR_JSON_H_
#define ISODEX_TOOLS_SIMILAR_JSON_H_

#include <nlohmann/json.hpp>

#include "query/similar_search.h"

namespace isodex::cli {

nlohmann::json SimilarResponseJson(const SimilarResponse& r);

}  // namespace isodex::cli

#endif  // ISODEX_TOOLS_SIMILAR_JSON_H_

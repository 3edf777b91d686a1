// The one place where isodex values meet the isodex.v1 protobuf messages
// and gRPC statuses: conversions both ways (the server fills messages from
// the store's values, the client turns them back), request validation
// helpers and the status mapping. Used only inside query/.
#ifndef ISODEX_QUERY_PROTO_CONVERT_H_
#define ISODEX_QUERY_PROTO_CONVERT_H_

#include <grpcpp/support/status.h>

#include <optional>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/detection.h"
#include "core/model_info.h"
#include "isodex/v1/isodex.pb.h"
#include "query/similar_search.h"
#include "storage/part_record.h"
#include "storage/part_store.h"

namespace isodex {

// --- status codes (absl and gRPC use the same numbering) ---
// The server's only mapping from an error to the status a client sees.
grpc::Status ToGrpcStatus(const absl::Status& status);
// The client's inverse.
absl::Status FromGrpcStatus(const grpc::Status& status);

// --- enums ---
v1::ModelFormat ToProto(ModelFormat f);
// InvalidArgument naming `field` for an unknown value; nullopt for
// UNSPECIFIED.
absl::StatusOr<std::optional<ModelFormat>> FromProto(v1::ModelFormat f, const char* field);
v1::PartStatus ToProto(PartStatus s);
v1::IsometryClass ToProto(IsometryClass c);
IsometryClass FromProto(v1::IsometryClass c);
// The file extension a model of that format is read with (".model" for
// none: recognised by its content).
std::string ExtensionOf(std::optional<ModelFormat> f);

// --- values to messages (server) ---
void ToProto(const PartSummary& s, v1::Part* out);
void ToProto(const ModelInfo& m, v1::ModelInfo* out);
void ToProto(const Detection& d, v1::Detection* out);
void ToProto(const SimilarResponse& r, v1::FindSimilarPartsResponse* out);

// --- requests to values (server): InvalidArgument naming the field ---
// page_size in [0, kMaxPageSize] (0: 100), page_token, status_filter.
absl::StatusOr<ListOptions> FromProto(const v1::ListPartsRequest& r);
// top_k in [0, 1000] (0: 10), min_score in [0, 1], mirrored, face_ids and
// part_id; the uploaded model is the caller's (it must be detected).
absl::StatusOr<SimilarQuery> FromProto(const v1::FindSimilarPartsRequest& r);

// --- messages to values (client) ---
PartSummary FromProto(const v1::Part& p);
ModelInfo FromProto(const v1::ModelInfo& m);
Detection FromProto(const v1::Detection& d);
SimilarResponse FromProto(const v1::FindSimilarPartsResponse& r);

}  // namespace isodex

#endif  // ISODEX_QUERY_PROTO_CONVERT_H_

// A client of the isodex gRPC service returning isodex values (no gRPC or
// protobuf type in this header): `isodex query` and the load generator
// use it. Errors are the server's status (same code, same message) or the
// channel's (UNAVAILABLE when the server cannot be reached).
#ifndef ISODEX_QUERY_CLIENT_H_
#define ISODEX_QUERY_CLIENT_H_

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/detection.h"
#include "core/model_info.h"
#include "query/similar_search.h"
#include "storage/part_record.h"
#include "storage/part_store.h"

namespace isodex {

struct ClientOptions {
  // host:port (or unix:path) of the server.
  std::string server = "127.0.0.1:50051";
  // PEM file of the CA that signed the server's certificate: use TLS.
  std::string tls_ca_file;
  // PEM client certificate and key, for servers that require them.
  std::string tls_cert_file, tls_key_file;
  // Override of the name checked against the server's certificate.
  std::string tls_server_name;
  // Bearer token sent with every call (empty: none).
  std::string token;
  // Deadline of each call, seconds (> 0).
  double deadline_s = 30.0;
};

// A stored part as GetSymmetries returns it.
struct PartDetection {
  PartSummary part;
  ModelInfo model;
  Detection detection;
};

struct IndexPartResult {
  bool unchanged = false;  // the same content was stored already
  PartDetection stored;
};

// The query of FindSimilarParts: a stored part or a local model file.
struct RemoteSimilarQuery {
  std::string part_id;
  std::string model_path;  // sent as bytes; the format from its extension
  std::vector<int32_t> faces;
  int32_t top_k = 10;
  double min_score = 0.0;
  MirroredMode mirrored = MirroredMode::kInclude;
};

struct RemoteListPage {
  ListPage page;
  int64_t total_count = 0;
};

class QueryClient {
 public:
  // InvalidArgument when a TLS file cannot be read or the options are
  // inconsistent. Does not connect yet (the first call does).
  static absl::StatusOr<std::unique_ptr<QueryClient>> Connect(const ClientOptions& options);
  ~QueryClient();

  // Thread-safe: several threads may call at once over one channel.
  absl::StatusOr<PartSummary> GetPart(const std::string& part_id);
  absl::StatusOr<RemoteListPage> ListParts(const ListOptions& options);
  absl::StatusOr<PartDetection> GetSymmetries(const std::string& part_id);
  absl::StatusOr<SimilarResponse> FindSimilarParts(const RemoteSimilarQuery& query);
  // Streams `bytes` in chunks of `chunk_bytes`.
  absl::StatusOr<IndexPartResult> IndexPart(const std::string& part_id, const std::string& bytes,
                                            std::optional<ModelFormat> format, bool reindex,
                                            int64_t chunk_bytes = 1 << 20);
  // Reads the file and calls IndexPart (format from the extension).
  absl::StatusOr<IndexPartResult> IndexFile(const std::string& part_id, const std::string& path,
                                            bool reindex);
  absl::Status DeletePart(const std::string& part_id);
  // grpc.health.v1 Check of `service` ("" = the whole server): "SERVING",
  // "NOT_SERVING", ...
  absl::StatusOr<std::string> Health(const std::string& service = "");

  const ClientOptions& options() const;

 private:
  struct Impl;
  explicit QueryClient(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace isodex

#endif  // ISODEX_QUERY_CLIENT_H_

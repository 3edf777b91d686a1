#include "query/client.h"

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <fstream>
#include <sstream>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "isodex/v1/isodex.grpc.pb.h"
#include "query/proto_convert.h"

namespace isodex {
namespace {

absl::StatusOr<std::string> ReadFile(const std::string& path, const std::string& what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::InvalidArgumentError(absl::StrCat(what, " ", path, ": cannot be read"));
  std::ostringstream s;
  s << in.rdbuf();
  if (in.bad()) return absl::InvalidArgumentError(absl::StrCat(what, " ", path, ": read error"));
  return s.str();
}

PartDetection FromProto(const v1::Part& p, const v1::ModelInfo& m, const v1::Detection& d) {
  PartDetection out;
  out.part = isodex::FromProto(p);
  out.model = isodex::FromProto(m);
  out.detection = isodex::FromProto(d);
  return out;
}

}  // namespace

struct QueryClient::Impl {
  ClientOptions options;
  std::shared_ptr<grpc::Channel> channel;
  std::unique_ptr<v1::Isodex::Stub> stub;
  std::unique_ptr<grpc::health::v1::Health::Stub> health;

  void Prepare(grpc::ClientContext& ctx) const {
    ctx.set_deadline(std::chrono::system_clock::now() +
                     std::chrono::duration_cast<std::chrono::system_clock::duration>(
                         std::chrono::duration<double>(options.deadline_s)));
    if (!options.token.empty()) ctx.AddMetadata("authorization", "Bearer " + options.token);
  }
};

absl::StatusOr<std::unique_ptr<QueryClient>> QueryClient::Connect(const ClientOptions& options) {
  if (options.server.empty()) return absl::InvalidArgumentError("--server: empty address");
  if (!(options.deadline_s > 0))
    return absl::InvalidArgumentError("--deadline must be > 0 seconds");
  if (options.tls_cert_file.empty() != options.tls_key_file.empty())
    return absl::InvalidArgumentError("--tls-cert and --tls-key must be given together");
  if (!options.tls_cert_file.empty() && options.tls_ca_file.empty())
    return absl::InvalidArgumentError("--tls-cert needs --tls-ca (client certificates need TLS)");
  std::shared_ptr<grpc::ChannelCredentials> credentials;
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(256 << 20);
  args.SetMaxSendMessageSize(1100 << 20);
  if (!options.tls_ca_file.empty()) {
    grpc::SslCredentialsOptions ssl;
    absl::StatusOr<std::string> ca = ReadFile(options.tls_ca_file, "--tls-ca");
    if (!ca.ok()) return ca.status();
    ssl.pem_root_certs = *ca;
    if (!options.tls_cert_file.empty()) {
      absl::StatusOr<std::string> cert = ReadFile(options.tls_cert_file, "--tls-cert");
      if (!cert.ok()) return cert.status();
      absl::StatusOr<std::string> key = ReadFile(options.tls_key_file, "--tls-key");
      if (!key.ok()) return key.status();
      ssl.pem_cert_chain = *cert;
      ssl.pem_private_key = *key;
    }
    credentials = grpc::SslCredentials(ssl);
    if (!options.tls_server_name.empty())
      args.SetSslTargetNameOverride(options.tls_server_name);
  } else {
    credentials = grpc::InsecureChannelCredentials();
  }
  auto impl = std::make_unique<Impl>();
  impl->options = options;
  impl->channel = grpc::CreateCustomChannel(options.server, credentials, args);
  impl->stub = v1::Isodex::NewStub(impl->channel);
  impl->health = grpc::health::v1::Health::NewStub(impl->channel);
  return std::unique_ptr<QueryClient>(new QueryClient(std::move(impl)));
}

QueryClient::QueryClient(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
QueryClient::~QueryClient() = default;

const ClientOptions& QueryClient::options() const { return impl_->options; }

absl::StatusOr<PartSummary> QueryClient::GetPart(const std::string& part_id) {
  grpc::ClientContext ctx;
  impl_->Prepare(ctx);
  v1::GetPartRequest req;
  req.set_part_id(part_id);
  v1::Part resp;
  if (absl::Status s = FromGrpcStatus(impl_->stub->GetPart(&ctx, req, &resp)); !s.ok()) return s;
  return isodex::FromProto(resp);
}

absl::StatusOr<RemoteListPage> QueryClient::ListParts(const ListOptions& options) {
  grpc::ClientContext ctx;
  impl_->Prepare(ctx);
  v1::ListPartsRequest req;
  req.set_page_size(options.page_size);
  req.set_page_token(options.page_token);
  if (options.status) req.set_status_filter(ToProto(*options.status));
  v1::ListPartsResponse resp;
  if (absl::Status s = FromGrpcStatus(impl_->stub->ListParts(&ctx, req, &resp)); !s.ok())
    return s;
  RemoteListPage out;
  for (const v1::Part& p : resp.parts()) out.page.parts.push_back(isodex::FromProto(p));
  out.page.next_page_token = resp.next_page_token();
  out.total_count = resp.total_count();
  return out;
}

absl::StatusOr<PartDetection> QueryClient::GetSymmetries(const std::string& part_id) {
  grpc::ClientContext ctx;
  impl_->Prepare(ctx);
  v1::GetSymmetriesRequest req;
  req.set_part_id(part_id);
  v1::GetSymmetriesResponse resp;
  if (absl::Status s = FromGrpcStatus(impl_->stub->GetSymmetries(&ctx, req, &resp)); !s.ok())
    return s;
  return FromProto(resp.part(), resp.model(), resp.detection());
}

absl::StatusOr<SimilarResponse> QueryClient::FindSimilarParts(const RemoteSimilarQuery& query) {
  v1::FindSimilarPartsRequest req;
  if (!query.model_path.empty()) {
    absl::StatusOr<std::string> bytes = ReadFile(query.model_path, "model");
    if (!bytes.ok()) return bytes.status();
    req.mutable_model()->set_data(*std::move(bytes));
    const std::optional<ModelFormat> f = FormatFromExtension(query.model_path);
    req.mutable_model()->set_format(f ? ToProto(*f) : v1::MODEL_FORMAT_UNSPECIFIED);
  } else {
    req.set_part_id(query.part_id);
  }
  req.set_top_k(query.top_k);
  req.set_min_score(query.min_score);
  req.set_mirrored(query.mirrored == MirroredMode::kExclude ? v1::MIRRORED_MODE_EXCLUDE
                   : query.mirrored == MirroredMode::kOnly  ? v1::MIRRORED_MODE_ONLY
                                                            : v1::MIRRORED_MODE_INCLUDE);
  for (int32_t f : query.faces) req.add_face_ids(f);
  grpc::ClientContext ctx;
  impl_->Prepare(ctx);
  v1::FindSimilarPartsResponse resp;
  if (absl::Status s = FromGrpcStatus(impl_->stub->FindSimilarParts(&ctx, req, &resp)); !s.ok())
    return s;
  return isodex::FromProto(resp);
}

absl::StatusOr<IndexPartResult> QueryClient::IndexPart(const std::string& part_id,
                                                       const std::string& bytes,
                                                       std::optional<ModelFormat> format,
                                                       bool reindex, int64_t chunk_bytes) {
  if (chunk_bytes < 1) chunk_bytes = 1 << 20;
  grpc::ClientContext ctx;
  impl_->Prepare(ctx);
  v1::IndexPartResponse resp;
  std::unique_ptr<grpc::ClientWriter<v1::IndexPartChunk>> writer =
      impl_->stub->IndexPart(&ctx, &resp);
  size_t at = 0;
  bool first = true;
  do {
    v1::IndexPartChunk chunk;
    if (first) {
      chunk.set_part_id(part_id);
      chunk.set_format(format ? ToProto(*format) : v1::MODEL_FORMAT_UNSPECIFIED);
      chunk.set_reindex(reindex);
      first = false;
    }
    const size_t n = std::min<size_t>(static_cast<size_t>(chunk_bytes), bytes.size() - at);
    chunk.set_data(bytes.substr(at, n));
    at += n;
    // A failed write means the server ended the call (e.g. the upload is
    // too large): its status comes from Finish.
    if (!writer->Write(chunk)) break;
  } while (at < bytes.size());
  writer->WritesDone();
  if (absl::Status s = FromGrpcStatus(writer->Finish()); !s.ok()) return s;
  IndexPartResult out;
  out.unchanged = resp.outcome() == v1::INDEX_OUTCOME_UNCHANGED;
  out.stored = FromProto(resp.part(), resp.model(), resp.detection());
  return out;
}

absl::StatusOr<IndexPartResult> QueryClient::IndexFile(const std::string& part_id,
                                                       const std::string& path, bool reindex) {
  absl::StatusOr<std::string> bytes = ReadFile(path, "model");
  if (!bytes.ok()) return bytes.status();
  return IndexPart(part_id, *bytes, FormatFromExtension(path), reindex);
}

absl::Status QueryClient::DeletePart(const std::string& part_id) {
  grpc::ClientContext ctx;
  impl_->Prepare(ctx);
  v1::DeletePartRequest req;
  req.set_part_id(part_id);
  v1::DeletePartResponse resp;
  return FromGrpcStatus(impl_->stub->DeletePart(&ctx, req, &resp));
}

absl::StatusOr<std::string> QueryClient::Health(const std::string& service) {
  grpc::ClientContext ctx;
  impl_->Prepare(ctx);
  grpc::health::v1::HealthCheckRequest req;
  req.set_service(service);
  grpc::health::v1::HealthCheckResponse resp;
  if (absl::Status s = FromGrpcStatus(impl_->health->Check(&ctx, req, &resp)); !s.ok()) return s;
  return grpc::health::v1::HealthCheckResponse::ServingStatus_Name(resp.status());
}

}  // namespace isodex

#include "query/server.h"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <pthread.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <ctime>
#include <deque>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <sstream>
#include <thread>
#include <unordered_map>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/status_macros.h"
#include "indexer/indexer.h"
#include "indexer/sha256.h"
#include "isodex/v1/isodex.grpc.pb.h"
#include "query/detector_process.h"
#include "query/proto_convert.h"
#include "storage/sqlite_store.h"
#include "query/similar_search.h"

namespace isodex {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

absl::StatusOr<std::string> ReadSmallFile(const std::string& path, const char* option) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    return absl::InvalidArgumentError(absl::StrCat(option, " ", path, ": cannot be read"));
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Read connections, one per concurrent call (SqliteStore is not
// thread-safe), reused.
class StorePool {
 public:
  explicit StorePool(std::string path) : path_(std::move(path)) {}

  class Lease {
   public:
    Lease(StorePool* pool, std::unique_ptr<SqliteStore> store)
        : pool_(pool), store_(std::move(store)) {}
    Lease(Lease&&) = default;
    ~Lease() {
      if (store_) pool_->Release(std::move(store_));
    }
    SqliteStore& operator*() { return *store_; }
    SqliteStore* operator->() { return store_.get(); }

   private:
    StorePool* pool_;
    std::unique_ptr<SqliteStore> store_;
  };

  absl::StatusOr<Lease> Acquire() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!free_.empty()) {
        std::unique_ptr<SqliteStore> s = std::move(free_.back());
        free_.pop_back();
        return Lease(this, std::move(s));
      }
    }
    SqliteStoreOptions options;
    options.read_only = true;
    options.create = false;
    absl::StatusOr<std::unique_ptr<SqliteStore>> s = SqliteStore::Open(path_, options);
    if (!s.ok()) return s.status();
    return Lease(this, *std::move(s));
  }

 private:
  void Release(std::unique_ptr<SqliteStore> s) {
    std::lock_guard<std::mutex> lock(mutex_);
    free_.push_back(std::move(s));
  }
  std::string path_;
  std::mutex mutex_;
  std::vector<std::unique_ptr<SqliteStore>> free_;
};

// The current snapshot of the descriptor indexes, rebuilt in the background
// after the store changes and swapped in atomically; calls in flight keep
// the snapshot they started with.
class SearchHolder {
 public:
  SearchHolder(std::string db_path) : db_path_(std::move(db_path)) {}
  ~SearchHolder() { Stop(); }

  // Builds the first snapshot (in the calling thread) and starts the
  // rebuild thread.
  void Start() {
    Rebuild();
    thread_ = std::thread([this] { Loop(); });
  }
  void Stop() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    cv_.notify_all();
    if (thread_.joinable()) thread_.join();
  }
  void MarkStale() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stale_ = true;
    }
    cv_.notify_all();
  }
  // The snapshot, or why there is none.
  absl::StatusOr<std::shared_ptr<const SimilarSearch>> Get() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (current_) return current_;
    return error_;
  }

 private:
  void Rebuild() {
    absl::Status error;
    std::shared_ptr<const SimilarSearch> fresh;
    absl::StatusOr<std::unique_ptr<SqliteStore>> store = SqliteStore::Open(db_path_);
    if (store.ok()) {
      absl::StatusOr<std::unique_ptr<SimilarSearch>> s = OpenSimilarSearch(**store, db_path_);
      if (s.ok())
        fresh = std::shared_ptr<const SimilarSearch>(std::move(*s));
      else
        error = s.status();
    } else {
      error = store.status();
    }
    std::lock_guard<std::mutex> lock(mutex_);
    if (fresh) {
      current_ = std::move(fresh);
    } else {
      error_ = absl::UnavailableError(
          absl::StrCat("the similarity indexes are not available: ", error.message()));
      std::fprintf(stderr, "isodex serve: %s\n", std::string(error_.message()).c_str());
    }
  }
  void Loop() {
    std::unique_lock<std::mutex> lock(mutex_);
    while (true) {
      cv_.wait(lock, [&] { return stop_ || stale_; });
      if (stop_) return;
      stale_ = false;
      lock.unlock();
      Rebuild();
      lock.lock();
    }
  }

  std::string db_path_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::shared_ptr<const SimilarSearch> current_;
  absl::Status error_ = absl::UnavailableError("the similarity indexes are being built");
  bool stale_ = false, stop_ = false;
  std::thread thread_;
};

// Built GetSymmetries responses by part id, each valid for one stored
// version of the part (PartSummary::key, new on every Put): a call reads
// the cheap summary, and only a part not seen in that version is read in
// full (faces, detection, signatures) and converted. Bounded; the oldest
// entries go first.
class DetectionCache {
 public:
  explicit DetectionCache(size_t max_bytes) : max_bytes_(max_bytes) {}
  std::shared_ptr<const v1::GetSymmetriesResponse> Find(const std::string& id, int64_t key) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = entries_.find(id);
    if (it == entries_.end() || it->second.key != key) return nullptr;
    return it->second.response;
  }
  void Add(const std::string& id, int64_t key,
           std::shared_ptr<const v1::GetSymmetriesResponse> response) {
    const size_t bytes = response->ByteSizeLong() + id.size() + 64;
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = entries_.find(id);
    if (it != entries_.end()) {
      bytes_ -= it->second.bytes;
      it->second = Entry{key, bytes, std::move(response)};
      bytes_ += bytes;
    } else {
      entries_.insert({id, Entry{key, bytes, std::move(response)}});
      order_.push_back(id);
      bytes_ += bytes;
    }
    while (bytes_ > max_bytes_ && !order_.empty()) {
      auto old = entries_.find(order_.front());
      if (old != entries_.end()) {
        bytes_ -= old->second.bytes;
        entries_.erase(old);
      }
      order_.pop_front();
    }
  }

 private:
  struct Entry {
    int64_t key = 0;
    size_t bytes = 0;
    std::shared_ptr<const v1::GetSymmetriesResponse> response;
  };
  const size_t max_bytes_;
  std::mutex mutex_;
  std::unordered_map<std::string, Entry> entries_;
  std::deque<std::string> order_;  // insertion order of the ids in entries_
  size_t bytes_ = 0;
};

std::string Trim(std::string s) {
  return std::string(absl::StripAsciiWhitespace(s));
}

bool ConstantTimeEqual(const std::string& a, const std::string& b) {
  if (a.size() != b.size()) return false;
  unsigned char diff = 0;
  for (size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned char>(a[i] ^ b[i]);
  return diff == 0;
}

absl::Status RequirePartId(const std::string& id, const char* field = "part_id") {
  if (id.empty()) return absl::InvalidArgumentError(absl::StrCat(field, ": must not be empty"));
  if (id.size() > 4096)
    return absl::InvalidArgumentError(absl::StrCat(field, ": longer than 4096 bytes"));
  return absl::OkStatus();
}

// --- the handlers' work, over store values (no gRPC type) ---

// FailedPrecondition for a part whose indexing failed.
absl::Status RequireIndexed(const std::string& part_id, PartStatus status,
                            const std::string& error) {
  if (status != PartStatus::kFailed) return absl::OkStatus();
  return absl::FailedPreconditionError(
      absl::StrCat("part '", part_id, "' failed to index: ", error));
}

// The summary of an indexed part: NotFound, or FailedPrecondition when it
// failed to index.
absl::StatusOr<PartSummary> IndexedSummary(PartStore& store, const std::string& part_id) {
  ISODEX_ASSIGN_OR_RETURN(PartSummary summary, store.GetSummary(part_id));
  ISODEX_RETURN_IF_ERROR(RequireIndexed(summary.part_id, summary.status, summary.error));
  return summary;
}

// A page of parts; a bad page token is the request's page_token field.
absl::StatusOr<ListPage> ListPartsPage(PartStore& store, const ListOptions& list) {
  absl::StatusOr<ListPage> page = store.List(list);
  if (absl::IsInvalidArgument(page.status()))
    return absl::InvalidArgumentError(absl::StrCat("page_token: ", page.status().message()));
  return page;
}

// Every face id of the query names a face of the query part.
absl::Status CheckFaceIds(const SimilarQuery& query, int64_t face_count) {
  for (int32_t f : query.faces)
    if (f < 0 || f >= face_count)
      return absl::InvalidArgumentError(absl::StrCat(
          "face_ids: face ", f, " out of range [0, ", face_count, ") of ",
          query.uploaded ? std::string("the uploaded model")
                         : absl::StrCat("part '", query.part_id, "'")));
  return absl::OkStatus();
}

// An IndexPart stream, read whole.
struct Upload {
  std::string part_id;
  v1::ModelFormat format = v1::MODEL_FORMAT_UNSPECIFIED;
  bool reindex = false;
  std::string data;
  int64_t received = 0;   // bytes sent, counted past the limit
  bool too_large = false;  // more than the limit: reading stopped
};

// Reads the chunks of an upload: the first names the part (also set in
// *part_id as soon as it is known, for the log line); later ones may
// repeat its id and format but not change them. Stops at `max_bytes`.
absl::StatusOr<Upload> ReadUpload(grpc::ServerReader<v1::IndexPartChunk>* reader,
                                  int64_t max_bytes, std::string* part_id) {
  Upload up;
  v1::IndexPartChunk chunk;
  bool first = true;
  while (reader->Read(&chunk)) {
    if (first) {
      up.part_id = chunk.part_id();
      up.format = chunk.format();
      up.reindex = chunk.reindex();
      *part_id = up.part_id;
      if (!RequirePartId(up.part_id).ok())
        return absl::InvalidArgumentError("part_id: must be set in the first chunk");
      first = false;
    } else {
      if (!chunk.part_id().empty() && chunk.part_id() != up.part_id)
        return absl::InvalidArgumentError("part_id: differs between chunks");
      if (chunk.format() != v1::MODEL_FORMAT_UNSPECIFIED && chunk.format() != up.format)
        return absl::InvalidArgumentError("format: differs between chunks");
    }
    up.received += static_cast<int64_t>(chunk.data().size());
    if (up.received > max_bytes) {
      // Stop storing, but keep the reason: the client learns the limit.
      up.too_large = true;
      return up;
    }
    up.data += chunk.data();
  }
  if (first) return absl::InvalidArgumentError("part_id: no chunk received");
  return up;
}

class IsodexService final : public v1::Isodex::Service {
 public:
  IsodexService(const ServerOptions& options, std::string token,
                std::unique_ptr<SqliteStore> writer, DetectorProcess* detector)
      : options_(options),
        token_(std::move(token)),
        pool_(options.db_path),
        writer_(std::move(writer)),
        detector_(detector),
        max_upload_bytes_(options.max_upload_mb << 20)
        ,
        search_(options.db_path)
  {
    upload_dir_ = fs::temp_directory_path() / absl::StrCat("isodex-serve-", ::getpid());
  }

  absl::Status Init() {
    std::error_code ec;
    fs::create_directories(upload_dir_, ec);
    if (ec)
      return absl::UnavailableError(
          absl::StrCat("cannot create ", upload_dir_.string(), ": ", ec.message()));
    search_.Start();
    return absl::OkStatus();
  }

  ~IsodexService() override {
    std::error_code ec;
    fs::remove_all(upload_dir_, ec);
  }

  void BeginShutdown() { shutting_down_ = true; }
  void StopBackground() {
    search_.Stop();
  }

  grpc::Status GetPart(grpc::ServerContext* ctx, const v1::GetPartRequest* req,
                       v1::Part* resp) override {
    return Call("GetPart", ctx, req->part_id(), [&]() -> absl::Status {
      if (absl::Status s = RequirePartId(req->part_id()); !s.ok()) return s;
      absl::StatusOr<StorePool::Lease> store = pool_.Acquire();
      if (!store.ok()) return store.status();
      absl::StatusOr<PartSummary> summary = (*store)->GetSummary(req->part_id());
      if (!summary.ok()) return summary.status();
      ToProto(*summary, resp);
      return absl::OkStatus();
    });
  }

  grpc::Status ListParts(grpc::ServerContext* ctx, const v1::ListPartsRequest* req,
                         v1::ListPartsResponse* resp) override {
    return Call("ListParts", ctx, "", [&]() -> absl::Status {
      ISODEX_ASSIGN_OR_RETURN(const ListOptions list, FromProto(*req));
      ISODEX_ASSIGN_OR_RETURN(StorePool::Lease store, pool_.Acquire());
      ISODEX_ASSIGN_OR_RETURN(const ListPage page, ListPartsPage(*store, list));
      ISODEX_ASSIGN_OR_RETURN(const int64_t count, store->Count(list.status));
      for (const PartSummary& s : page.parts) ToProto(s, resp->add_parts());
      resp->set_next_page_token(page.next_page_token);
      resp->set_total_count(count);
      return absl::OkStatus();
    });
  }

  grpc::Status GetSymmetries(grpc::ServerContext* ctx, const v1::GetSymmetriesRequest* req,
                             v1::GetSymmetriesResponse* resp) override {
    return Call("GetSymmetries", ctx, req->part_id(), [&]() -> absl::Status {
      ISODEX_RETURN_IF_ERROR(RequirePartId(req->part_id()));
      ISODEX_ASSIGN_OR_RETURN(StorePool::Lease store, pool_.Acquire());
      ISODEX_ASSIGN_OR_RETURN(const PartSummary summary, IndexedSummary(*store, req->part_id()));
      if (auto cached = cache_.Find(req->part_id(), summary.key)) {
        resp->CopyFrom(*cached);
        return absl::OkStatus();
      }
      absl::StatusOr<PartRecord> record = store->Get(req->part_id());
      if (!record.ok()) return record.status();
      ISODEX_RETURN_IF_ERROR(RequireIndexed(record->part_id, record->status, record->error));
      auto built = std::make_shared<v1::GetSymmetriesResponse>();
      FillRecord(*record, built->mutable_part(), built->mutable_model(),
                 built->mutable_detection());
      resp->CopyFrom(*built);
      cache_.Add(req->part_id(), summary.key, std::move(built));
      return absl::OkStatus();
    });
  }

  grpc::Status FindSimilarParts(grpc::ServerContext* ctx, const v1::FindSimilarPartsRequest* req,
                                v1::FindSimilarPartsResponse* resp) override {
    const std::string id = req->has_model() ? "(uploaded model)" : req->part_id();
    return Call("FindSimilarParts", ctx, id, [&]() -> absl::Status {
      ISODEX_ASSIGN_OR_RETURN(SimilarQuery query, FromProto(*req));
      ISODEX_ASSIGN_OR_RETURN(StorePool::Lease store, pool_.Acquire());
      int64_t face_count = 0;
      PartRecord uploaded;
      if (req->query_case() == v1::FindSimilarPartsRequest::kPartId) {
        ISODEX_RETURN_IF_ERROR(RequirePartId(req->part_id()));
        ISODEX_ASSIGN_OR_RETURN(const PartSummary summary,
                                IndexedSummary(*store, req->part_id()));
        face_count = summary.face_count;
      } else if (req->query_case() == v1::FindSimilarPartsRequest::kModel) {
        ISODEX_ASSIGN_OR_RETURN(uploaded, DetectQueryModel(ctx, req->model()));
        face_count = static_cast<int64_t>(uploaded.model.faces.size());
        query.uploaded = &uploaded;
      } else {
        return absl::InvalidArgumentError("query: give part_id or model");
      }
      ISODEX_RETURN_IF_ERROR(CheckFaceIds(query, face_count));
      ISODEX_ASSIGN_OR_RETURN(const std::shared_ptr<const SimilarSearch> search, search_.Get());
      ISODEX_ASSIGN_OR_RETURN(const SimilarResponse found, search->Find(query, *store));
      if (Expired(ctx)) return absl::DeadlineExceededError("deadline exceeded");
      ToProto(found, resp);
      return absl::OkStatus();
    });
  }

  grpc::Status IndexPart(grpc::ServerContext* ctx, grpc::ServerReader<v1::IndexPartChunk>* reader,
                         v1::IndexPartResponse* resp) override {
    std::string part_id;
    return Call("IndexPart", ctx, &part_id, [&]() -> absl::Status {
      ISODEX_ASSIGN_OR_RETURN(Upload up, ReadUpload(reader, max_upload_bytes_, &part_id));
      if (up.too_large) return UploadTooLarge(up.received);
      if (ctx->IsCancelled()) return absl::CancelledError("call cancelled during the upload");
      if (up.data.empty()) return absl::InvalidArgumentError("data: the upload is empty");
      ISODEX_ASSIGN_OR_RETURN(const std::optional<ModelFormat> format,
                              FromProto(up.format, "format"));
      const std::string sha = Sha256Hex(up.data);
      if (!up.reindex) {
        ISODEX_ASSIGN_OR_RETURN(std::optional<PartRecord> current,
                                CurrentRecord(up.part_id, sha));
        if (current) {
          resp->set_outcome(v1::INDEX_OUTCOME_UNCHANGED);
          FillRecord(*current, resp->mutable_part(), resp->mutable_model(),
                     resp->mutable_detection());
          return absl::OkStatus();
        }
      }
      ISODEX_ASSIGN_OR_RETURN(PartRecord r, DetectUpload(ctx, up.data, format, up.part_id));
      StampUpload(up.part_id, format, sha, &r);
      if (Expired(ctx)) return absl::DeadlineExceededError("deadline exceeded before storing");
      {
        std::lock_guard<std::mutex> lock(writer_mutex_);
        ISODEX_RETURN_IF_ERROR(writer_->Put(r));
      }
      MarkStoreChanged();
      resp->set_outcome(v1::INDEX_OUTCOME_INDEXED);
      FillRecord(r, resp->mutable_part(), resp->mutable_model(), resp->mutable_detection());
      return absl::OkStatus();
    });
  }

  grpc::Status DeletePart(grpc::ServerContext* ctx, const v1::DeletePartRequest* req,
                          v1::DeletePartResponse* resp) override {
    return Call("DeletePart", ctx, req->part_id(), [&]() -> absl::Status {
      if (absl::Status s = RequirePartId(req->part_id()); !s.ok()) return s;
      {
        std::lock_guard<std::mutex> lock(writer_mutex_);
        if (absl::Status s = writer_->Delete(req->part_id()); !s.ok()) return s;
      }
      MarkStoreChanged();
      resp->set_part_id(req->part_id());
      return absl::OkStatus();
    });
  }

 private:
  static bool Expired(grpc::ServerContext* ctx) {
    return std::chrono::system_clock::now() >= ctx->deadline();
  }

  absl::Status UploadTooLarge(int64_t bytes) const {
    return absl::ResourceExhaustedError(
        absl::StrCat("data: the upload exceeds the server's limit of ", options_.max_upload_mb,
                     " MiB (--max-upload-mb); received at least ", bytes, " bytes"));
  }

  void FillRecord(const PartRecord& r, v1::Part* part, v1::ModelInfo* model,
                  v1::Detection* detection) const {
    ToProto(SummaryOf(r), part);
    ToProto(r.model, model);
    ToProto(r.detection, detection);
  }

  // The stored record of `part_id` when it is current for content `sha`
  // (the bulk indexer's rule; a failed result is retried: the upload may
  // be the cure); nullopt when the upload must be detected.
  absl::StatusOr<std::optional<PartRecord>> CurrentRecord(const std::string& part_id,
                                                          const std::string& sha) {
    ISODEX_ASSIGN_OR_RETURN(StorePool::Lease store, pool_.Acquire());
    absl::StatusOr<PartSummary> stored = store->GetSummary(part_id);
    if (absl::IsNotFound(stored.status())) return std::nullopt;
    if (!stored.ok()) return stored.status();
    if (!StoredResultIsCurrent(*stored, sha, options_.detector_version, /*retry_failed=*/true))
      return std::nullopt;
    ISODEX_ASSIGN_OR_RETURN(PartRecord record, store->Get(part_id));
    return std::optional<PartRecord>(std::move(record));
  }

  // The identity of an uploaded part's record.
  void StampUpload(const std::string& part_id, std::optional<ModelFormat> format,
                   const std::string& sha, PartRecord* r) const {
    r->part_id = part_id;
    r->source_path = absl::StrCat("upload:", part_id, ExtensionOf(format));
    r->model.path = r->source_path;
    r->sha256 = sha;
    r->detector_version = options_.detector_version;
    r->status = PartStatus::kIndexed;
    r->error.clear();
    r->indexed_at_unix = static_cast<int64_t>(std::time(nullptr));
  }

  // The model of a FindSimilarParts request, detected like an upload.
  absl::StatusOr<PartRecord> DetectQueryModel(grpc::ServerContext* ctx,
                                              const v1::UploadedModel& m) {
    if (static_cast<int64_t>(m.data().size()) > max_upload_bytes_)
      return UploadTooLarge(static_cast<int64_t>(m.data().size()));
    ISODEX_ASSIGN_OR_RETURN(const std::optional<ModelFormat> format,
                            FromProto(m.format(), "model.format"));
    return DetectUpload(ctx, m.data(), format, "query");
  }

  void MarkStoreChanged() {
    search_.MarkStale();
  }

  // Detects uploaded bytes in the detector process; a model that cannot be
  // read or detected is InvalidArgument with the reason.
  absl::StatusOr<PartRecord> DetectUpload(grpc::ServerContext* ctx, const std::string& data,
                                          std::optional<ModelFormat> format,
                                          const std::string& label) {
    const fs::path file =
        upload_dir_ / absl::StrCat("upload-", upload_counter_.fetch_add(1), ExtensionOf(format));
    {
      std::ofstream out(file, std::ios::binary);
      out.write(data.data(), static_cast<std::streamsize>(data.size()));
      if (!out) return absl::UnavailableError(absl::StrCat("cannot write ", file.string()));
    }
    absl::StatusOr<PartRecord> record =
        detector_->Detect(file.string(), ctx->deadline(), [ctx] { return ctx->IsCancelled(); });
    std::error_code ec;
    fs::remove(file, ec);
    if (record.ok()) return record;
    const absl::Status& s = record.status();
    if (absl::IsDeadlineExceeded(s) && Expired(ctx)) return s;  // the client's deadline
    if (absl::IsCancelled(s) || absl::IsUnavailable(s)) return s;
    // The model's own failure (reader, detector, worker timeout or crash):
    // the temporary file name means nothing to the client.
    std::string reason(s.message());
    const std::string name = file.string();
    for (size_t at; (at = reason.find(name)) != std::string::npos;)
      reason.replace(at, name.size(), "the uploaded model");
    return absl::InvalidArgumentError(absl::StrCat("data: ", reason));
  }

  // The one wrapper of every call: shutdown and token checks, the
  // handler, the status mapping, one log line.
  template <typename Body>
  grpc::Status Call(const char* method, grpc::ServerContext* ctx, const std::string& part_id,
                    Body&& body) {
    std::string id = part_id;
    return Call(method, ctx, &id, std::forward<Body>(body));
  }
  template <typename Body>
  grpc::Status Call(const char* method, grpc::ServerContext* ctx, const std::string* part_id,
                    Body&& body) {
    const auto start = Clock::now();
    absl::Status status = Admit(ctx);
    if (status.ok()) status = body();
    const double ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
    if (options_.log_calls) {
      std::string line = absl::StrFormat(
          "isodex serve: %s part=%s %s %.3f ms", method, part_id->empty() ? "-" : *part_id,
          absl::StatusCodeToString(status.code()), ms);
      if (!status.ok()) absl::StrAppend(&line, ": ", status.message());
      line += "\n";
      std::fwrite(line.data(), 1, line.size(), stderr);
    }
    return ToGrpcStatus(status);
  }

  absl::Status Admit(grpc::ServerContext* ctx) const {
    if (shutting_down_) return absl::UnavailableError("the server is shutting down");
    if (!token_.empty()) {
      const auto& md = ctx->client_metadata();
      auto it = md.find("authorization");
      if (it == md.end())
        return absl::UnauthenticatedError("missing authorization: Bearer token metadata");
      const std::string value(it->second.data(), it->second.size());
      if (!ConstantTimeEqual(value, "Bearer " + token_))
        return absl::UnauthenticatedError("invalid bearer token");
    }
    if (Expired(ctx)) return absl::DeadlineExceededError("deadline exceeded before the call ran");
    return absl::OkStatus();
  }

  const ServerOptions& options_;
  const std::string token_;
  StorePool pool_;
  std::mutex writer_mutex_;
  std::unique_ptr<SqliteStore> writer_;
  DetectorProcess* detector_;
  const int64_t max_upload_bytes_;
  fs::path upload_dir_;
  std::atomic<int64_t> upload_counter_{0};
  std::atomic<bool> shutting_down_{false};
  DetectionCache cache_{size_t{64} << 20};  // serialized bytes
  SearchHolder search_;
};

absl::Status CheckOptions(const ServerOptions& o) {
  if (o.db_path.empty()) return absl::InvalidArgumentError("--db FILE is required");
  if (o.listen.empty()) return absl::InvalidArgumentError("--listen: empty address");
  const bool tls = !o.tls_cert_file.empty() || !o.tls_key_file.empty();
  if (tls && (o.tls_cert_file.empty() || o.tls_key_file.empty()))
    return absl::InvalidArgumentError("--tls-cert and --tls-key must be given together");
  if (!o.tls_client_ca_file.empty() && !tls)
    return absl::InvalidArgumentError("--tls-client-ca needs --tls-cert and --tls-key");
  if (!tls && !o.insecure && !IsLoopbackAddress(o.listen))
    return absl::InvalidArgumentError(absl::StrCat(
        "--listen ", o.listen,
        " is not a loopback address: serving it needs TLS (--tls-cert, --tls-key) or an "
        "explicit --insecure"));
  if (o.max_upload_mb < 1 || o.max_upload_mb > 1024)
    return absl::InvalidArgumentError("--max-upload-mb must be in [1, 1024]");
  if (!(o.grace_s >= 0)) return absl::InvalidArgumentError("--grace must be >= 0");
  if (o.upload_workers < 1) return absl::InvalidArgumentError("--upload-workers must be >= 1");
  if (o.max_threads < 4) return absl::InvalidArgumentError("--max-threads must be >= 4");
  if (!o.work || o.detector_version.empty())
    return absl::InvalidArgumentError("no detection configured for uploads");
  return absl::OkStatus();
}

void WritePortFile(const std::string& path, int port) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp);
    out << port << "\n";
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
}

}  // namespace

bool IsLoopbackAddress(const std::string& listen) {
  if (absl::StartsWith(listen, "unix:")) return true;
  std::string host = listen;
  const size_t colon = listen.rfind(':');
  if (absl::StartsWith(listen, "[")) {
    const size_t close = listen.find(']');
    if (close == std::string::npos) return false;
    host = listen.substr(1, close - 1);
  } else if (colon != std::string::npos) {
    host = listen.substr(0, colon);
  }
  host = absl::AsciiStrToLower(host);
  if (host == "localhost" || host == "::1") return true;
  if (!absl::StartsWith(host, "127.")) return false;
  // A dotted quad 127.a.b.c.
  int parts = 0;
  for (const char c : host) {
    if (c == '.') ++parts;
    else if (c < '0' || c > '9') return false;
  }
  return parts == 3;
}

absl::Status RunServer(const ServerOptions& options) {
  if (absl::Status s = CheckOptions(options); !s.ok()) return s;
  std::string token;
  if (!options.token_file.empty()) {
    absl::StatusOr<std::string> t = ReadSmallFile(options.token_file, "--token-file");
    if (!t.ok()) return t.status();
    token = Trim(*t);
    if (token.empty())
      return absl::InvalidArgumentError(
          absl::StrCat("--token-file ", options.token_file, ": holds no token"));
    if (token.find_first_of(" \t\r\n") != std::string::npos)
      return absl::InvalidArgumentError(
          absl::StrCat("--token-file ", options.token_file, ": the token contains whitespace"));
  }
  std::shared_ptr<grpc::ServerCredentials> credentials;
  if (!options.tls_cert_file.empty()) {
    absl::StatusOr<std::string> cert = ReadSmallFile(options.tls_cert_file, "--tls-cert");
    if (!cert.ok()) return cert.status();
    absl::StatusOr<std::string> key = ReadSmallFile(options.tls_key_file, "--tls-key");
    if (!key.ok()) return key.status();
    grpc::SslServerCredentialsOptions ssl;
    ssl.pem_key_cert_pairs.push_back({*key, *cert});
    if (!options.tls_client_ca_file.empty()) {
      absl::StatusOr<std::string> ca = ReadSmallFile(options.tls_client_ca_file, "--tls-client-ca");
      if (!ca.ok()) return ca.status();
      ssl.pem_root_certs = *ca;
      ssl.client_certificate_request = GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY;
    }
    credentials = grpc::SslServerCredentials(ssl);
  } else {
    credentials = grpc::InsecureServerCredentials();
  }

  // The writer connection; also creates and migrates the store.
  absl::StatusOr<std::unique_ptr<SqliteStore>> writer = SqliteStore::Open(options.db_path);
  if (!writer.ok()) return writer.status();
  absl::StatusOr<int64_t> parts = (*writer)->Count();
  if (!parts.ok()) return parts.status();

  // Signals are taken by sigwait below; block them before any thread
  // exists so that every thread inherits the mask.
  sigset_t signals, old_mask;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, &old_mask);
  struct RestoreMask {
    sigset_t mask;
    ~RestoreMask() { pthread_sigmask(SIG_SETMASK, &mask, nullptr); }
  } restore{old_mask};

  // Forked while this process is still single-threaded.
  absl::StatusOr<std::unique_ptr<DetectorProcess>> detector =
      DetectorProcess::Start(options.work, options.limits, options.upload_workers);
  if (!detector.ok()) return detector.status();

  IsodexService service(options, token, *std::move(writer), detector->get());
  if (absl::Status s = service.Init(); !s.ok()) return s;

  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  int port = 0;
  builder.AddListeningPort(options.listen, credentials, &port);
  builder.RegisterService(&service);
  const int64_t max_message = (options.max_upload_mb << 20) + (1 << 20);
  builder.SetMaxReceiveMessageSize(static_cast<int>(std::min<int64_t>(max_message, INT32_MAX)));
  grpc::ResourceQuota quota("isodex-serve");
  quota.SetMaxThreads(options.max_threads);
  builder.SetResourceQuota(quota);
  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  if (!server || (port == 0 && !absl::StartsWith(options.listen, "unix:")))
    return absl::UnavailableError(absl::StrCat("cannot listen on ", options.listen,
                                               " (address in use or invalid)"));
  server->GetHealthCheckService()->SetServingStatus(v1::Isodex::service_full_name(), true);
  server->GetHealthCheckService()->SetServingStatus(true);
  std::string bound = options.listen;
  if (const size_t colon = bound.rfind(':');
      !absl::StartsWith(bound, "unix:") && colon != std::string::npos)
    bound = absl::StrCat(bound.substr(0, colon + 1), port);
  std::fprintf(stderr, "isodex serve: %lld parts in %s; listening on %s (%s%s)\n",
               static_cast<long long>(*parts), options.db_path.c_str(), bound.c_str(),
               options.tls_cert_file.empty() ? "no TLS" : "TLS",
               options.tls_client_ca_file.empty() ? "" : ", client certificates required");
  if (!options.port_file.empty()) WritePortFile(options.port_file, port);

  int sig = 0;
  while (sigwait(&signals, &sig) != 0) {
  }
  std::fprintf(stderr, "isodex serve: %s: draining (grace %g s)\n",
               sig == SIGINT ? "SIGINT" : "SIGTERM", options.grace_s);
  server->GetHealthCheckService()->SetServingStatus(false);
  service.BeginShutdown();
  const auto deadline = std::chrono::system_clock::now() +
                        std::chrono::duration_cast<std::chrono::system_clock::duration>(
                            std::chrono::duration<double>(options.grace_s));
  server->Shutdown(deadline);
  server->Wait();
  service.StopBackground();
  std::fprintf(stderr, "isodex serve: stopped\n");
  return absl::OkStatus();
}

}  // namespace isodex

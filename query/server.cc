#include "query/server.h"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <pthread.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <deque>
#include <filesystem>
#include <memory>
#include <mutex>
#include <unordered_map>
#include <utility>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_replace.h"
#include "core/status_macros.h"
#include "indexer/indexer.h"
#include "indexer/sha256.h"
#include "isodex/v1/isodex.grpc.pb.h"
#include "query/call_watchdog.h"
#include "query/detector_process.h"
#include "query/proto_convert.h"
#include "query/server_security.h"
#include "query/server_store.h"
#include "query/similar_search.h"
#include "query/upload_dir.h"
#include "storage/file_write.h"
#include "storage/open_store.h"

namespace isodex {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using SystemTime = std::chrono::system_clock::time_point;

template <typename Duration>
Clock::duration Steady(Duration d) {
  return std::chrono::duration_cast<Clock::duration>(d);
}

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

// Uploads in progress (read, queued or detected), at most `limit`: the
// memory they hold is bounded.
class UploadGate {
 public:
  UploadGate(int32_t workers, int32_t queue) : workers_(workers), queue_(queue) {}
  // Holds a place until destroyed.
  class Ticket {
   public:
    explicit Ticket(UploadGate* gate) : gate_(gate) {}
    Ticket(Ticket&& o) noexcept : gate_(std::exchange(o.gate_, nullptr)) {}
    ~Ticket() {
      if (gate_) --gate_->in_progress_;
    }

   private:
    UploadGate* gate_;
  };
  // A place, or ResourceExhausted when all are taken.
  absl::StatusOr<Ticket> Enter() {
    if (++in_progress_ > workers_ + queue_) {
      --in_progress_;
      return absl::ResourceExhaustedError(
          absl::StrCat("the server is busy: ", workers_ + queue_,
                       " uploads are being detected or wait for a worker (--upload-workers ",
                       workers_, ", --upload-queue ", queue_, "); retry later"));
    }
    return Ticket(this);
  }

 private:
  const int32_t workers_, queue_;
  std::atomic<int32_t> in_progress_{0};
};

// Text from clients (part ids, messages naming them) made safe for a log
// line: control characters and backslashes escaped, so no id can end a
// line or forge another.
std::string LogSafe(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (c == '\\')
      out += "\\\\";
    else if (c == '\n')
      out += "\\n";
    else if (c == '\r')
      out += "\\r";
    else if (c == '\t')
      out += "\\t";
    else if (u < 0x20 || u == 0x7f)
      out += absl::StrFormat("\\x%02x", u);
    else
      out += c;
  }
  return out;
}

// A part id in a log line: as it is when it is plain, else quoted and
// escaped (spaces could otherwise imitate the rest of the line).
std::string LogId(const std::string& id) {
  if (id.empty()) return "-";
  const bool plain = std::all_of(
      id.begin(), id.end(), [](char c) { return c > ' ' && c != '"' && c != '\\' && c != 0x7f; });
  return plain ? id : absl::StrCat("\"", absl::StrReplaceAll(LogSafe(id), {{"\"", "\\\""}}), "\"");
}

// One line on stderr for a finished call.
void LogCall(std::string_view method, const std::string& part_id, const absl::Status& status,
             double ms) {
  std::string line = absl::StrFormat("isodex serve: %s part=%s %s %.3f ms", LogSafe(method),
                                     LogId(part_id), absl::StatusCodeToString(status.code()), ms);
  if (!status.ok())
    absl::StrAppend(&line, ": ",
                    LogSafe(std::string_view(status.message().data(), status.message().size())));
  line += "\n";
  std::fwrite(line.data(), 1, line.size(), stderr);
}

// A call the token check refused before its handler: logged like the
// others, by method name, without a part (its message was never read).
void LogRefused(std::string_view path, const absl::Status& status) {
  LogCall(path.substr(path.rfind('/') == std::string_view::npos ? 0 : path.rfind('/') + 1), "",
          status, 0.0);
}

// The database queries read: the replica when one is given.
const std::string& ReadDb(const ServerOptions& o) {
  return o.read_db_path.empty() ? o.db_path : o.read_db_path;
}

// The server's own paths replaced in messages sent to clients: the store's
// folder goes (file names stay), a database URI (as given and redacted)
// becomes "the database", the upload folder is named as such.
class PathRedactor {
 public:
  PathRedactor(const ServerOptions& options, const std::string& upload_dir) {
    Add(upload_dir, "the upload directory");
    for (const std::string& uri : {options.db_path, options.read_db_path})
      if (IsPostgresUri(uri)) {
        Add(uri, "the database");
        Add(StoreDisplayName(uri), "the database");
      }
    const std::string& db_path = options.db_path;
    std::error_code ec;
    const fs::path db(db_path);
    if (!IsPostgresUri(db_path))
      for (const fs::path& dir : {fs::weakly_canonical(db, ec).parent_path(),
                                  fs::absolute(db, ec).parent_path(), db.parent_path()})
        if (!dir.empty()) Add(dir.string() + "/", "");
    // Longest first: a folder inside another is replaced whole.
    std::sort(pairs_.begin(), pairs_.end(),
              [](const auto& a, const auto& b) { return a.first.size() > b.first.size(); });
  }
  absl::Status operator()(const absl::Status& s) const {
    if (s.ok()) return s;
    return absl::Status(s.code(), absl::StrReplaceAll(s.message(), pairs_));
  }

 private:
  void Add(const std::string& path, const std::string& replacement) {
    if (!path.empty() && path != "/") pairs_.emplace_back(path, replacement);
  }
  std::vector<std::pair<std::string, std::string>> pairs_;
};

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
      return absl::InvalidArgumentError(
          absl::StrCat("face_ids: face ", f, " out of range [0, ", face_count, ") of ",
                       query.uploaded ? std::string("the uploaded model")
                                      : absl::StrCat("part '", query.part_id, "'")));
  return absl::OkStatus();
}

// The server's caps on the work of one similarity query.
absl::Status CheckQueryCaps(const SimilarQuery& query, const ServerOptions& o) {
  if (query.top_k > o.max_top_k)
    return absl::InvalidArgumentError(
        absl::StrCat("top_k: at most ", o.max_top_k, " on this server, got ", query.top_k));
  std::vector<int32_t> faces = query.faces;
  std::sort(faces.begin(), faces.end());
  const auto distinct = std::unique(faces.begin(), faces.end()) - faces.begin();
  if (distinct > o.max_query_faces)
    return absl::InvalidArgumentError(absl::StrCat(
        "face_ids: at most ", o.max_query_faces, " distinct faces on this server, got ", distinct));
  return absl::OkStatus();
}

// An IndexPart stream, read whole.
struct Upload {
  std::string part_id;
  v1::ModelFormat format = v1::MODEL_FORMAT_UNSPECIFIED;
  bool reindex = false;
  std::string data;
  int64_t received = 0;    // bytes sent, counted past the limit
  bool too_large = false;  // more than the limit: reading stopped
};

// Reads the chunks of an upload: the first names the part (also set in
// *part_id as soon as it is known, for the log line); later ones may
// repeat its id and format but not change them. Stops at `max_bytes`.
// Each chunk touches `watch` (the idle limit).
absl::StatusOr<Upload> ReadUpload(grpc::ServerReader<v1::IndexPartChunk>* reader, int64_t max_bytes,
                                  std::string* part_id, CallWatchdog::Watch* watch) {
  Upload up;
  v1::IndexPartChunk chunk;
  bool first = true;
  while (reader->Read(&chunk)) {
    watch->Touch();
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
  if (const std::string why = watch->reason(); !why.empty())
    return absl::CancelledError(absl::StrCat("upload stopped: ", why));
  if (first) return absl::InvalidArgumentError("part_id: no chunk received");
  return up;
}

class IsodexService final : public v1::Isodex::Service {
 public:
  IsodexService(const ServerOptions& options, std::string token,
                std::unique_ptr<PartStore> writer, DetectorProcess* detector, UploadDir* uploads)
      : options_(options),
        token_(std::move(token)),
        pool_(ReadDb(options)),
        writer_(std::move(writer)),
        detector_(detector),
        uploads_(uploads),
        gate_(options.upload_workers, options.upload_queue),
        redact_(options, uploads->path()),
        max_upload_bytes_(options.max_upload_mb << 20),
        search_(ReadDb(options), std::chrono::duration<double>(options.refresh_s)) {}

  void Start() { search_.Start(); }
  void BeginShutdown() { shutting_down_ = true; }
  void StopBackground() { search_.Stop(); }

  grpc::Status GetPart(grpc::ServerContext* ctx, const v1::GetPartRequest* req,
                       v1::Part* resp) override {
    return Call("GetPart", ctx, req->part_id(), [&](SystemTime) -> absl::Status {
      ISODEX_RETURN_IF_ERROR(RequirePartId(req->part_id()));
      ISODEX_ASSIGN_OR_RETURN(StorePool::Lease store, pool_.Acquire());
      ISODEX_ASSIGN_OR_RETURN(const PartSummary summary, store->GetSummary(req->part_id()));
      ToProto(summary, resp);
      return absl::OkStatus();
    });
  }

  grpc::Status ListParts(grpc::ServerContext* ctx, const v1::ListPartsRequest* req,
                         v1::ListPartsResponse* resp) override {
    return Call("ListParts", ctx, "", [&](SystemTime) -> absl::Status {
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
    return Call("GetSymmetries", ctx, req->part_id(), [&](SystemTime) -> absl::Status {
      ISODEX_RETURN_IF_ERROR(RequirePartId(req->part_id()));
      ISODEX_ASSIGN_OR_RETURN(StorePool::Lease store, pool_.Acquire());
      ISODEX_ASSIGN_OR_RETURN(const PartSummary summary, IndexedSummary(*store, req->part_id()));
      if (auto cached = cache_.Find(req->part_id(), summary.key)) {
        resp->CopyFrom(*cached);
        return absl::OkStatus();
      }
      ISODEX_ASSIGN_OR_RETURN(const PartRecord record, store->Get(req->part_id()));
      ISODEX_RETURN_IF_ERROR(RequireIndexed(record.part_id, record.status, record.error));
      auto built = std::make_shared<v1::GetSymmetriesResponse>();
      FillRecord(record, built->mutable_part(), built->mutable_model(), built->mutable_detection());
      resp->CopyFrom(*built);
      cache_.Add(req->part_id(), summary.key, std::move(built));
      return absl::OkStatus();
    });
  }

  grpc::Status FindSimilarParts(grpc::ServerContext* ctx, const v1::FindSimilarPartsRequest* req,
                                v1::FindSimilarPartsResponse* resp) override {
    const std::string id = req->has_model() ? "(upload)" : req->part_id();
    return Call("FindSimilarParts", ctx, id, [&](SystemTime deadline) -> absl::Status {
      ISODEX_ASSIGN_OR_RETURN(SimilarQuery query, FromProto(*req));
      ISODEX_RETURN_IF_ERROR(CheckQueryCaps(query, options_));
      query.deadline = deadline;
      ISODEX_ASSIGN_OR_RETURN(StorePool::Lease store, pool_.Acquire());
      int64_t face_count = 0;
      PartRecord uploaded;
      if (req->query_case() == v1::FindSimilarPartsRequest::kPartId) {
        ISODEX_RETURN_IF_ERROR(RequirePartId(req->part_id()));
        ISODEX_ASSIGN_OR_RETURN(const PartSummary summary, IndexedSummary(*store, req->part_id()));
        face_count = summary.face_count;
      } else if (req->query_case() == v1::FindSimilarPartsRequest::kModel) {
        ISODEX_ASSIGN_OR_RETURN(uploaded, DetectQueryModel(ctx, deadline, req->model()));
        face_count = static_cast<int64_t>(uploaded.model.faces.size());
        query.uploaded = &uploaded;
      } else {
        return absl::InvalidArgumentError("query: give part_id or model");
      }
      ISODEX_RETURN_IF_ERROR(CheckFaceIds(query, face_count));
      ISODEX_ASSIGN_OR_RETURN(const std::shared_ptr<const SimilarSearch> search, search_.Get());
      ISODEX_ASSIGN_OR_RETURN(const SimilarResponse found, search->Find(query, *store));
      ToProto(found, resp);
      return absl::OkStatus();
    });
  }

  grpc::Status IndexPart(grpc::ServerContext* ctx, grpc::ServerReader<v1::IndexPartChunk>* reader,
                         v1::IndexPartResponse* resp) override {
    std::string part_id;
    return Call("IndexPart", ctx, &part_id, [&](SystemTime deadline) -> absl::Status {
      // A place before the stream is read: waiting uploads are bounded.
      ISODEX_ASSIGN_OR_RETURN(const UploadGate::Ticket ticket, gate_.Enter());
      ISODEX_ASSIGN_OR_RETURN(Upload up, ReadWatched(ctx, deadline, reader, &part_id));
      if (up.too_large) return UploadTooLarge(up.received);
      if (up.data.empty()) return absl::InvalidArgumentError("data: the upload is empty");
      ISODEX_ASSIGN_OR_RETURN(const std::optional<ModelFormat> format,
                              FromProto(up.format, "format"));
      const std::string sha = Sha256Hex(up.data);
      if (!up.reindex) {
        ISODEX_ASSIGN_OR_RETURN(std::optional<PartRecord> current, CurrentRecord(up.part_id, sha));
        if (current) {
          resp->set_outcome(v1::INDEX_OUTCOME_UNCHANGED);
          FillRecord(*current, resp->mutable_part(), resp->mutable_model(),
                     resp->mutable_detection());
          return absl::OkStatus();
        }
      }
      ISODEX_ASSIGN_OR_RETURN(PartRecord r, DetectUpload(ctx, deadline, up.data, format));
      StampUpload(up.part_id, format, sha, &r);
      if (Expired(deadline)) return absl::DeadlineExceededError("deadline exceeded before storing");
      {
        std::lock_guard<std::mutex> lock(writer_mutex_);
        ISODEX_RETURN_IF_ERROR(writer_->Put(r));
      }
      search_.MarkStale();
      resp->set_outcome(v1::INDEX_OUTCOME_INDEXED);
      FillRecord(r, resp->mutable_part(), resp->mutable_model(), resp->mutable_detection());
      return absl::OkStatus();
    });
  }

  grpc::Status DeletePart(grpc::ServerContext* ctx, const v1::DeletePartRequest* req,
                          v1::DeletePartResponse* resp) override {
    return Call("DeletePart", ctx, req->part_id(), [&](SystemTime) -> absl::Status {
      ISODEX_RETURN_IF_ERROR(RequirePartId(req->part_id()));
      {
        std::lock_guard<std::mutex> lock(writer_mutex_);
        ISODEX_RETURN_IF_ERROR(writer_->Delete(req->part_id()));
      }
      search_.MarkStale();
      resp->set_part_id(req->part_id());
      return absl::OkStatus();
    });
  }

 private:
  static bool Expired(SystemTime deadline) { return std::chrono::system_clock::now() >= deadline; }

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

  // The upload stream, read while the watchdog cancels it when idle for
  // idle_timeout_s or past the call's deadline.
  absl::StatusOr<Upload> ReadWatched(grpc::ServerContext* ctx, SystemTime deadline,
                                     grpc::ServerReader<v1::IndexPartChunk>* reader,
                                     std::string* part_id) {
    const auto left = Steady(deadline - std::chrono::system_clock::now());
    const std::unique_ptr<CallWatchdog::Watch> watch =
        watchdog_.Start(ctx, Clock::now() + std::max(left, Clock::duration::zero()),
                        Steady(std::chrono::duration<double>(options_.idle_timeout_s)));
    absl::StatusOr<Upload> up = ReadUpload(reader, max_upload_bytes_, part_id, watch.get());
    if (up.ok() && ctx->IsCancelled())
      return absl::CancelledError("call cancelled during the upload");
    return up;
  }

  // The stored record of `part_id` when it is current for content `sha`
  // (the bulk indexer's rule; a failed result is retried: the upload may
  // be the cure); nullopt when the upload must be detected.
  // With a replica (--read-db) the primary is asked: the replica may not
  // have replayed the last upload yet.
  absl::StatusOr<std::optional<PartRecord>> CurrentRecord(const std::string& part_id,
                                                          const std::string& sha) {
    if (!options_.read_db_path.empty()) {
      std::lock_guard<std::mutex> lock(writer_mutex_);
      return CurrentRecordIn(*writer_, part_id, sha);
    }
    ISODEX_ASSIGN_OR_RETURN(StorePool::Lease store, pool_.Acquire());
    return CurrentRecordIn(*store, part_id, sha);
  }

  absl::StatusOr<std::optional<PartRecord>> CurrentRecordIn(PartStore& store,
                                                            const std::string& part_id,
                                                            const std::string& sha) {
    absl::StatusOr<PartSummary> stored = store.GetSummary(part_id);
    if (absl::IsNotFound(stored.status())) return std::nullopt;
    if (!stored.ok()) return stored.status();
    if (!StoredResultIsCurrent(*stored, sha, options_.detector_version, /*retry_failed=*/true))
      return std::nullopt;
    ISODEX_ASSIGN_OR_RETURN(PartRecord record, store.Get(part_id));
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
  absl::StatusOr<PartRecord> DetectQueryModel(grpc::ServerContext* ctx, SystemTime deadline,
                                              const v1::UploadedModel& m) {
    if (static_cast<int64_t>(m.data().size()) > max_upload_bytes_)
      return UploadTooLarge(static_cast<int64_t>(m.data().size()));
    ISODEX_ASSIGN_OR_RETURN(const UploadGate::Ticket ticket, gate_.Enter());
    ISODEX_ASSIGN_OR_RETURN(const std::optional<ModelFormat> format,
                            FromProto(m.format(), "model.format"));
    return DetectUpload(ctx, deadline, m.data(), format);
  }

  // Detects uploaded bytes in the detector process; a model that cannot be
  // read or detected is InvalidArgument with the reason. The file is
  // removed when the call ends, and a call given up (deadline,
  // cancellation) has its worker killed.
  absl::StatusOr<PartRecord> DetectUpload(grpc::ServerContext* ctx, SystemTime deadline,
                                          const std::string& data,
                                          std::optional<ModelFormat> format) {
    ISODEX_ASSIGN_OR_RETURN(const UploadFile file, uploads_->Write(data, ExtensionOf(format)));
    absl::StatusOr<PartRecord> record =
        detector_->Detect(file.path(), deadline, [ctx] { return ctx->IsCancelled(); });
    if (record.ok()) return record;
    const absl::Status& s = record.status();
    if (absl::IsDeadlineExceeded(s) && Expired(deadline)) return s;  // the call's deadline
    if (absl::IsCancelled(s)) return s;
    if (absl::IsUnavailable(s))
      return absl::UnavailableError(absl::StrCat("uploads cannot be detected: ", s.message()));
    // The model's own failure (reader, detector, worker timeout or crash):
    // the temporary file name means nothing to the client.
    return absl::InvalidArgumentError(absl::StrCat(
        "data: ", absl::StrReplaceAll(s.message(), {{file.path(), "the uploaded model"}})));
  }

  // The one wrapper of every call: shutdown and token checks, the
  // handler (given the call's deadline: the client's, cut to
  // max_call_s), one log line, the status without server paths.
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
    const SystemTime deadline = std::min(
        ctx->deadline(), std::chrono::system_clock::now() +
                             std::chrono::duration_cast<std::chrono::system_clock::duration>(
                                 std::chrono::duration<double>(options_.max_call_s)));
    absl::Status status = Admit(ctx, deadline);
    if (status.ok()) status = body(deadline);
    if (options_.log_calls)
      LogCall(method, *part_id, status,
              std::chrono::duration<double, std::milli>(Clock::now() - start).count());
    return ToGrpcStatus(redact_(status));
  }

  absl::Status Admit(grpc::ServerContext* ctx, SystemTime deadline) const {
    if (shutting_down_) return absl::UnavailableError("the server is shutting down");
    if (!token_.empty()) {
      // Usually checked already, before the message was read
      // (server_security.h); the only check on plaintext addresses.
      const auto& md = ctx->client_metadata();
      const auto it = md.find("authorization");
      std::optional<std::string_view> value;
      if (it != md.end()) value = std::string_view(it->second.data(), it->second.size());
      ISODEX_RETURN_IF_ERROR(CheckBearerToken(value, token_));
    }
    if (Expired(deadline))
      return absl::DeadlineExceededError("deadline exceeded before the call ran");
    return absl::OkStatus();
  }

  const ServerOptions& options_;
  const std::string token_;
  StorePool pool_;
  std::mutex writer_mutex_;
  std::unique_ptr<PartStore> writer_;
  DetectorProcess* detector_;
  UploadDir* uploads_;
  UploadGate gate_;
  const PathRedactor redact_;
  const int64_t max_upload_bytes_;
  std::atomic<bool> shutting_down_{false};
  DetectionCache cache_{size_t{64} << 20};  // serialized bytes
  CallWatchdog watchdog_;
  SearchHolder search_;
};

absl::Status CheckOptions(const ServerOptions& o) {
  if (o.db_path.empty()) return absl::InvalidArgumentError("--db DB is required");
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
  if (!tls && o.insecure && !o.token_file.empty() && !o.allow_plaintext_token)
    return absl::InvalidArgumentError(
        "--insecure with --token-file sends the token in clear: use TLS (--tls-cert, "
        "--tls-key), or accept it with --allow-plaintext-token");
  if (o.max_upload_mb < 1 || o.max_upload_mb > 1024)
    return absl::InvalidArgumentError("--max-upload-mb must be in [1, 1024]");
  if (!(o.grace_s >= 0)) return absl::InvalidArgumentError("--grace must be >= 0");
  if (o.upload_workers < 1) return absl::InvalidArgumentError("--upload-workers must be >= 1");
  if (o.upload_queue < 0) return absl::InvalidArgumentError("--upload-queue must be >= 0");
  if (!(o.max_call_s > 0)) return absl::InvalidArgumentError("--max-call-time must be > 0");
  if (!(o.idle_timeout_s > 0)) return absl::InvalidArgumentError("--idle-timeout must be > 0");
  if (!(o.refresh_s > 0)) return absl::InvalidArgumentError("refresh period must be > 0");
  if (o.max_top_k < 1 || o.max_query_faces < 1)
    return absl::InvalidArgumentError("the caps on similarity queries must be >= 1");
  if (o.max_threads < 4) return absl::InvalidArgumentError("--max-threads must be >= 4");
  if (!o.work || o.detector_version.empty())
    return absl::InvalidArgumentError("no detection configured for uploads");
  return absl::OkStatus();
}

// The port, for a script that asked for port 0 (a failed write is logged;
// the server serves anyway).
void WritePortFile(const std::string& path, int port) {
  if (absl::Status s = WriteFileWhole(path, absl::StrCat(port, "\n")); !s.ok())
    std::fprintf(stderr, "isodex serve: --port-file %s\n", std::string(s.message()).c_str());
}

// SIGINT and SIGTERM blocked in the calling thread (and so in every thread
// it starts afterwards) while alive; Wait takes the first that arrives.
class StopSignals {
 public:
  StopSignals() {
    sigemptyset(&set_);
    sigaddset(&set_, SIGINT);
    sigaddset(&set_, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &set_, &old_);
  }
  ~StopSignals() { pthread_sigmask(SIG_SETMASK, &old_, nullptr); }
  int Wait() {
    int sig = 0;
    while (sigwait(&set_, &sig) != 0) {
    }
    return sig;
  }

 private:
  sigset_t set_, old_;
};

// The gRPC server over `service`, serving; *port is the bound port.
absl::StatusOr<std::unique_ptr<grpc::Server>> StartGrpc(const ServerOptions& options,
                                                        const ServerSecrets& secrets,
                                                        grpc::Service* service, int* port,
                                                        bool* token_checked_early) {
  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  builder.AddListeningPort(
      options.listen,
      ServerCredentialsFor(options, secrets, options.log_calls ? LogRefused : RefusedCall(),
                           token_checked_early),
      port);
  builder.RegisterService(service);
  const int64_t max_message = (options.max_upload_mb << 20) + (1 << 20);
  builder.SetMaxReceiveMessageSize(static_cast<int>(std::min<int64_t>(max_message, INT32_MAX)));
  grpc::ResourceQuota quota("isodex-serve");
  quota.SetMaxThreads(options.max_threads);
  builder.SetResourceQuota(quota);
  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  if (!server || (*port == 0 && !absl::StartsWith(options.listen, "unix:")))
    return absl::UnavailableError(
        absl::StrCat("cannot listen on ", options.listen, " (address in use or invalid)"));
  server->GetHealthCheckService()->SetServingStatus(v1::Isodex::service_full_name(), true);
  server->GetHealthCheckService()->SetServingStatus(true);
  return server;
}

void LogListening(const ServerOptions& options, int64_t parts, int port, bool token_early) {
  std::string bound = options.listen;
  if (const size_t colon = bound.rfind(':');
      !absl::StartsWith(bound, "unix:") && colon != std::string::npos)
    bound = absl::StrCat(bound.substr(0, colon + 1), port);
  std::fprintf(stderr, "isodex serve: %lld parts in %s; listening on %s (%s%s%s)\n",
               static_cast<long long>(parts), StoreDisplayName(options.db_path).c_str(), bound.c_str(),
               options.tls_cert_file.empty() ? "no TLS" : "TLS",
               options.tls_client_ca_file.empty() ? "" : ", client certificates required",
               options.token_file.empty() ? ""
               : token_early              ? ", bearer token checked before the message"
                                          : ", bearer token checked by the handler");
}

// After a stop signal: NOT_SERVING, new calls refused, calls in flight
// get grace_s.
void Drain(grpc::Server* server, IsodexService* service, const ServerOptions& options, int sig) {
  std::fprintf(stderr, "isodex serve: %s: draining (grace %g s)\n",
               sig == SIGINT ? "SIGINT" : "SIGTERM", options.grace_s);
  server->GetHealthCheckService()->SetServingStatus(false);
  service->BeginShutdown();
  server->Shutdown(std::chrono::system_clock::now() +
                   std::chrono::duration_cast<std::chrono::system_clock::duration>(
                       std::chrono::duration<double>(options.grace_s)));
  server->Wait();
  service->StopBackground();
  std::fprintf(stderr, "isodex serve: stopped\n");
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
    if (c == '.')
      ++parts;
    else if (c < '0' || c > '9')
      return false;
  }
  return parts == 3;
}

absl::Status RunServer(const ServerOptions& options) {
  ISODEX_RETURN_IF_ERROR(CheckOptions(options));
  StopSignals signals;  // before any thread exists
  // Forked first: while this process is single-threaded (gRPC starts
  // threads as soon as it is initialised) and before it holds any secret.
  ISODEX_ASSIGN_OR_RETURN(
      const std::unique_ptr<DetectorProcess> detector,
      DetectorProcess::Start(options.work, options.limits, options.upload_workers));
  ISODEX_ASSIGN_OR_RETURN(const ServerSecrets secrets, ReadServerSecrets(options));
  // The writer connection; also creates and migrates the store.
  ISODEX_ASSIGN_OR_RETURN(std::unique_ptr<PartStore> writer, OpenPartStore(options.db_path));
  ISODEX_ASSIGN_OR_RETURN(const int64_t parts, writer->Count());
  ISODEX_ASSIGN_OR_RETURN(const std::unique_ptr<UploadDir> uploads,
                          UploadDir::Create(options.upload_root));

  IsodexService service(options, secrets.token, std::move(writer), detector.get(), uploads.get());
  service.Start();
  int port = 0;
  bool token_early = false;
  ISODEX_ASSIGN_OR_RETURN(const std::unique_ptr<grpc::Server> server,
                          StartGrpc(options, secrets, &service, &port, &token_early));
  grpc::HealthCheckServiceInterface* health = server->GetHealthCheckService();
  detector->SetEndHandler([health] {
    std::fprintf(stderr,
                 "isodex serve: the detector process has ended: uploads are refused and health "
                 "is NOT_SERVING; restart the server\n");
    health->SetServingStatus(false);
  });
  LogListening(options, parts, port, token_early);
  if (!options.port_file.empty()) WritePortFile(options.port_file, port);

  Drain(server.get(), &service, options, signals.Wait());
  detector->SetEndHandler(nullptr);
  return absl::OkStatus();
}

}  // namespace isodex

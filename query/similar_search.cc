#include "query/similar_search.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <thread>
#include <unordered_map>

#include "absl/strings/str_cat.h"
#include "query/net_cache.h"
#include "query/ranking.h"
#include "query/store_indexes.h"
#include "query/verification.h"

namespace isodex {
namespace {

using Clock = std::chrono::steady_clock;
double Ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

// Runs f(i) for i in [0, n) on up to `threads` threads (the caller's among
// them).
template <typename F>
void ParallelFor(int32_t n, int32_t threads, F f) {
  const int32_t t = std::max(1, std::min(threads, n));
  if (t <= 1) {
    for (int32_t i = 0; i < n; ++i) f(i);
    return;
  }
  std::atomic<int32_t> next{0};
  auto work = [&] {
    for (int32_t i = next++; i < n; i = next++) f(i);
  };
  std::vector<std::thread> pool;
  for (int32_t k = 1; k < t; ++k) pool.emplace_back(work);
  work();
  for (std::thread& th : pool) th.join();
}

// InvalidArgument unless the query has exactly one of a part id and an
// uploaded model, and top_k, min_score and candidates are in range.
absl::Status CheckQuery(const SimilarQuery& query) {
  const bool by_id = !query.part_id.empty();
  if (by_id == (query.uploaded != nullptr))
    return absl::InvalidArgumentError(
        "a similar query needs exactly one of a part id and an uploaded model");
  if (query.top_k < 1 || query.top_k > 1000)
    return absl::InvalidArgumentError(
        absl::StrCat("top_k must be in [1, 1000], got ", query.top_k));
  if (!(query.min_score >= 0.0 && query.min_score <= 1.0))
    return absl::InvalidArgumentError(
        absl::StrCat("min_score must be in [0, 1], got ", query.min_score));
  if (query.candidates != 0 && (query.candidates < query.top_k || query.candidates > 1000))
    return absl::InvalidArgumentError(absl::StrCat(
        "candidates must be 0 or in [top_k, 1000] = [", query.top_k, ", 1000], got ",
        query.candidates));
  return absl::OkStatus();
}

// NotFound naming the part for a missing one; other errors as they are.
absl::Status UnknownPartOr(const absl::Status& status, const std::string& part_id) {
  if (absl::IsNotFound(status))
    return absl::NotFoundError(absl::StrCat("unknown part '", part_id, "'"));
  return status;
}

// The query part. A stored query is read by its summary and the index
// snapshot's descriptors; its full record (signatures) only when its net
// is not cached or its descriptors are not in the snapshot.
struct QueryPart {
  bool by_id = false;
  PartSummary summary;           // by_id only
  PartRecord stored;             // by_id: from the summary and the snapshot
  std::optional<PartRecord> full;  // by_id: read when needed (LoadFull)
  const PartRecord* record = nullptr;  // `stored` or the uploaded model
  std::string name = "the uploaded model";

  // Reads the full record of a stored query, once.
  absl::Status LoadFull(const SimilarQuery& query, PartStore& store) {
    if (!by_id || full) return absl::OkStatus();
    absl::StatusOr<PartRecord> got = store.Get(query.part_id);
    if (!got.ok()) return UnknownPartOr(got.status(), query.part_id);
    full = *std::move(got);
    return absl::OkStatus();
  }
};

bool Expired(std::chrono::system_clock::time_point deadline) {
  return std::chrono::system_clock::now() >= deadline;
}

absl::Status DeadlineError(const char* stage) {
  return absl::DeadlineExceededError(absl::StrCat("deadline exceeded ", stage));
}

// A candidate to verify: its summary's key and hash, and its cached net
// (else its record is read when its verification starts); `result` once
// verified.
struct Task {
  std::string id;
  double distance = 0.0;
  int64_t key = 0;
  std::string sha;
  std::shared_ptr<const PreparedNet> prep;
  std::optional<SimilarResult> result;
};

// Whether the areas allow a score of at least min_score: score <= coverage
// <= what the areas allow (a patch of Q maps onto one of C of the same
// area; 10% slack for the borders).
bool AreaAllows(double min_score, double query_area, double candidate_area,
                bool feature_query) {
  if (!(min_score > 0 && query_area > 0 && candidate_area > 0)) return true;
  const double ratio = 1.1 * candidate_area / query_area;
  const double bound = !feature_query ? std::sqrt(std::min({1.0, ratio, 1.21 / ratio}))
                                      : std::min(1.0, ratio);
  return !(bound < min_score);
}

// The verified results of at least min_score, best first (stable), at most
// top_k, ranked from 1.
void AddResults(std::vector<Task>& tasks, const SimilarQuery& query,
                SimilarResponse* response) {
  for (Task& t : tasks) {
    if (!t.result || t.result->score < query.min_score) continue;
    t.result->descriptor_distance = t.distance;
    response->results.push_back(*std::move(t.result));
  }
  std::stable_sort(response->results.begin(), response->results.end(),
                   [](const SimilarResult& a, const SimilarResult& b) {
                     return a.score > b.score;
                   });
  if (static_cast<int32_t>(response->results.size()) > query.top_k)
    response->results.resize(query.top_k);
  for (size_t i = 0; i < response->results.size(); ++i)
    response->results[i].rank = static_cast<int32_t>(i + 1);
}

class IndexedSearch : public SimilarSearch {
 public:
  IndexedSearch(VectorIndex global, VectorIndex face, std::unordered_map<int64_t, std::string> ids,
                SimilarOptions options)
      : global_(std::move(global)),
        face_(std::move(face)),
        ids_(std::move(ids)),
        options_(options),
        cache_(std::make_unique<NetCache>(options.net_cache_bytes)) {
    for (const auto& [key, id] : ids_) keys_[id] = key;
  }

  absl::StatusOr<SimilarResponse> Find(const SimilarQuery& query,
                                       PartStore& store) const override {
    if (absl::Status s = CheckQuery(query); !s.ok()) return s;
    QueryPart qp;
    if (absl::Status s = ReadQuery(query, store, &qp); !s.ok()) return s;
    if (absl::Status s = CheckFaces(*qp.record, query.faces, qp.name); !s.ok()) return s;
    const std::vector<int32_t> faces = DistinctFaces(query.faces);

    SimilarResponse response;
    response.query_part_id = query.part_id;
    response.faces = faces;
    const auto t0 = Clock::now();
    absl::StatusOr<PartDescriptors> desc = QueryDescriptors(query, store, &qp);
    if (!desc.ok()) return desc.status();
    const int32_t want = query.candidates > 0
                             ? query.candidates
                             : std::max(options_.verify_candidates, query.top_k);
    int64_t self_key = -1;
    if (qp.by_id)
      if (auto it = keys_.find(query.part_id); it != keys_.end()) self_key = it->second;
    RankOptions rank;
    rank.face_neighbours = options_.face_neighbours;
    rank.approximate_above = options_.approximate_above;
    rank.global_eps = options_.approximate_global_eps;
    rank.face_eps = options_.approximate_face_eps;
    absl::StatusOr<RankedParts> ranked =
        RankParts(global_, face_, rank, *desc, faces, self_key, want);
    if (!ranked.ok()) return ranked.status();
    const auto t1 = Clock::now();
    response.rank_ms = Ms(t0, t1);

    if (query.rank_only) {
      AddRankedIds(*ranked, &response);
      return response;
    }
    if (Expired(query.deadline)) return DeadlineError("after ranking the candidates");
    absl::StatusOr<std::shared_ptr<const PreparedNet>> qprep = QueryPrepared(query, store, &qp);
    if (!qprep.ok()) return qprep.status();
    const SampleNet qnet = QueryNet(**qprep, faces, options_.query_pairing_points);
    const ModelInfo qinfo = QueryInfo((*qprep)->info, qnet, faces);
    absl::StatusOr<std::vector<Task>> tasks =
        CandidateTasks(*ranked, query, qinfo.area, !faces.empty(), store, &response);
    if (!tasks.ok()) return tasks.status();
    if (absl::Status s = Verify(qnet, qinfo, (*qprep)->self_maps, query, store, &*tasks);
        !s.ok())
      return s;
    AddResults(*tasks, query, &response);
    response.verify_ms = Ms(t1, Clock::now());
    return response;
  }

  const VectorIndex& global() const { return global_; }
  const std::unordered_map<int64_t, std::string>& ids() const { return ids_; }

 private:
  // The query part: the uploaded model, or a stored part's summary and the
  // snapshot's descriptors of it. NotFound for an unknown part,
  // FailedPrecondition for one that failed indexing.
  absl::Status ReadQuery(const SimilarQuery& query, PartStore& store, QueryPart* qp) const {
    qp->by_id = !query.part_id.empty();
    qp->record = query.uploaded;
    if (!qp->by_id) return absl::OkStatus();
    absl::StatusOr<PartSummary> sum = store.GetSummary(query.part_id);
    if (!sum.ok()) return UnknownPartOr(sum.status(), query.part_id);
    qp->summary = *sum;
    qp->name = absl::StrCat("part '", query.part_id, "'");
    PartRecord& stored = qp->stored;
    stored.part_id = sum->part_id;
    stored.status = sum->status;
    stored.error = sum->error;
    stored.model.faces.resize(sum->face_count);
    for (int32_t f = 0; f < sum->face_count; ++f) stored.model.faces[f].index = f;
    if (absl::StatusOr<VectorChunk> g = global_.GetChunk(sum->key); g.ok())
      stored.descriptors.global = g->values;
    if (absl::StatusOr<VectorChunk> fc = face_.GetChunk(sum->key);
        fc.ok() && fc->rows() == sum->face_count) {
      for (int64_t r = 0; r < fc->rows(); ++r)
        stored.descriptors.per_face.emplace_back(fc->values.begin() + r * fc->dims,
                                                 fc->values.begin() + (r + 1) * fc->dims);
    }
    qp->record = &stored;
    if (stored.status != PartStatus::kIndexed)
      return absl::FailedPreconditionError(
          absl::StrCat(qp->name, " failed indexing: ", stored.error));
    return absl::OkStatus();
  }

  // The query's descriptors: the snapshot's (or the upload's), else the
  // full record's, else computed from its signatures.
  absl::StatusOr<PartDescriptors> QueryDescriptors(const SimilarQuery& query, PartStore& store,
                                                   QueryPart* qp) const {
    const PartRecord* q = qp->record;
    PartDescriptors desc = q->descriptors;
    if (!desc.global.empty() && desc.per_face.size() == q->model.faces.size()) return desc;
    if (qp->by_id) {
      if (absl::Status s = qp->LoadFull(query, store); !s.ok()) return s;
      desc = qp->full->descriptors;
      if ((desc.global.empty() || desc.per_face.size() != qp->full->model.faces.size()) &&
          !qp->full->signatures.empty())
        desc = DescriptorsFromRecord(*qp->full);
    } else if (!q->signatures.empty()) {
      desc = DescriptorsFromRecord(*q);
    }
    return desc;
  }

  // rank_only: the ranked parts of the snapshot, with their distances.
  void AddRankedIds(const RankedParts& ranked, SimilarResponse* response) const {
    for (const auto& [distance, key] : ranked) {
      auto it = ids_.find(key);
      if (it == ids_.end()) continue;
      response->ranked_part_ids.push_back(it->second);
      response->ranked_distances.push_back(distance);
    }
  }

  // The query's net: cached for a stored part (by its key and hash).
  absl::StatusOr<std::shared_ptr<const PreparedNet>> QueryPrepared(const SimilarQuery& query,
                                                                   PartStore& store,
                                                                   QueryPart* qp) const {
    if (!qp->by_id) return PrepareNet(*qp->record, options_.max_verify_points);
    const PartSummary& qsum = qp->summary;
    std::shared_ptr<const PreparedNet> qprep = cache_->Find(qsum.key, qsum.sha256);
    if (qprep) return qprep;
    if (absl::Status s = qp->LoadFull(query, store); !s.ok()) return s;
    qprep = PrepareNet(*qp->full, options_.max_verify_points);
    if (qp->full->sha256 == qsum.sha256) cache_->Insert(qsum.key, qsum.sha256, qprep);
    return qprep;
  }

  // Candidates: summaries (listed in the response as ranked), the area
  // bound and the cached nets. Parts removed since the snapshot are
  // skipped.
  absl::StatusOr<std::vector<Task>> CandidateTasks(const RankedParts& ranked,
                                                   const SimilarQuery& query, double query_area,
                                                   bool feature_query, PartStore& store,
                                                   SimilarResponse* response) const {
    std::vector<Task> tasks;
    for (const auto& [distance, key] : ranked) {
      if (Expired(query.deadline)) return DeadlineError("while reading the candidates");
      absl::StatusOr<PartSummary> s = store.GetSummaryByKey(key);
      if (!s.ok()) continue;  // removed since the snapshot
      response->ranked_part_ids.push_back(s->part_id);
      response->ranked_distances.push_back(distance);
      if (!AreaAllows(query.min_score, query_area, s->area, feature_query)) continue;
      if (s->status != PartStatus::kIndexed) continue;
      Task t;
      t.id = s->part_id;
      t.distance = distance;
      t.key = s->key;
      t.sha = s->sha256;
      t.prep = cache_->Find(s->key, s->sha256);
      tasks.push_back(std::move(t));
    }
    return tasks;
  }

  // Verifies the tasks on the pool. A net not cached is prepared (and
  // cached) from the candidate's record, read then (one read at a time:
  // the store connection is the caller's). Stops at the deadline.
  absl::Status Verify(const SampleNet& qnet, const ModelInfo& qinfo,
                      const std::vector<RigidTransform>& self_maps, const SimilarQuery& query,
                      PartStore& store, std::vector<Task>* tasks) const {
    std::mutex store_mutex;
    absl::Status error;  // the first store error, under store_mutex
    std::atomic<bool> late{false};
    const bool feature_query = !query.faces.empty();
    ParallelFor(static_cast<int32_t>(tasks->size()), options_.verify_threads, [&](int32_t i) {
      Task& t = (*tasks)[i];
      if (late || (late = Expired(query.deadline))) return;
      if (!t.prep) {
        absl::StatusOr<PartRecord> cand;
        {
          std::lock_guard<std::mutex> lock(store_mutex);
          cand = store.Get(t.id);
          if (!cand.ok() && !absl::IsNotFound(cand.status()) && error.ok()) error = cand.status();
        }
        if (!cand.ok() || cand->status != PartStatus::kIndexed) return;
        t.prep = PrepareNet(*cand, options_.max_verify_points);
        if (cand->sha256 == t.sha) cache_->Insert(t.key, t.sha, t.prep);
      }
      if (late || (late = Expired(query.deadline))) return;
      t.result = BestMatch(qnet, qinfo, feature_query, self_maps, t.id, t.prep->net,
                           t.prep->info, query.mirrored);
    });
    if (!error.ok()) return error;
    if (late) return DeadlineError("while verifying the candidates");
    return absl::OkStatus();
  }

  VectorIndex global_, face_;
  std::unordered_map<int64_t, std::string> ids_;
  std::unordered_map<std::string, int64_t> keys_;
  SimilarOptions options_;
  std::unique_ptr<NetCache> cache_;
};

}  // namespace

absl::StatusOr<std::unique_ptr<SimilarSearch>> OpenSimilarSearch(PartStore& store,
                                                                 const std::string& db_path,
                                                                 const SimilarOptions& options) {
  if (options.verify_candidates < 1)
    return absl::InvalidArgumentError("verify_candidates must be >= 1");
  for (float eps : {options.approximate_global_eps, options.approximate_face_eps})
    if (!(eps >= 0.0f) || !std::isfinite(eps))
      return absl::InvalidArgumentError("approximate eps must be finite and >= 0");
  absl::StatusOr<VectorIndex> global =
      OpenIndexOfKind(store, db_path, VectorKind::kGlobalDescriptor);
  if (!global.ok()) return global.status();
  absl::StatusOr<VectorIndex> face = OpenIndexOfKind(store, db_path, VectorKind::kFaceDescriptor);
  if (!face.ok()) return face.status();
  absl::StatusOr<std::unordered_map<int64_t, std::string>> ids = IndexedPartIds(store);
  if (!ids.ok()) return ids.status();
  return std::unique_ptr<SimilarSearch>(new IndexedSearch(
      *std::move(global), *std::move(face), *std::move(ids), options));
}

}  // namespace isodex

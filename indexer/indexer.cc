#include "indexer/indexer.h"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <map>
#include <optional>
#include <set>
#include <thread>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "core/status_macros.h"
#include "indexer/sha256.h"

namespace isodex {
namespace {

// The failure stored for a part id that several files give.
absl::Status CollisionError(const ModelJob& job) {
  return absl::FailedPreconditionError(absl::StrCat(
      "part id '", job.part_id, "' is given by ", job.also_given_by.size() + 1, " files: ",
      job.path, " and ", absl::StrJoin(job.also_given_by, " and "),
      "; none is indexed (give them distinct ids, e.g. --part-id "
      "relative-path-with-extension, or a manifest)"));
}

// The id of a shared batch: a digest of its part ids and detector
// version, so that indexers given the same folder or manifest (under any
// paths) join the same batch.
std::string BatchDigest(const std::vector<ModelJob>& jobs, const IndexOptions& options) {
  std::vector<std::string> ids;
  for (const ModelJob& job : jobs) ids.push_back(job.part_id);
  std::sort(ids.begin(), ids.end());
  std::string text = options.detector_version;
  for (const std::string& id : ids) absl::StrAppend(&text, "\n", id);
  return Sha256Hex(text);
}

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

int64_t FileSize(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0 ? static_cast<int64_t>(st.st_size) : 0;
}

// The batch in flight: its options, counters and the store writes.
class Batch {
 public:
  Batch(int64_t total, PartStore& store, const IndexOptions& options, IndexObserver* observer)
      : store_(store), options_(options), observer_(observer), start_(Clock::now()) {
    progress_.total = total;
  }

  // Whether the stored part makes the job unnecessary.
  absl::StatusOr<bool> Unchanged(const ModelJob& job, const std::string& sha256) {
    if (options_.reindex) return false;
    const auto t0 = Clock::now();
    absl::StatusOr<PartSummary> stored = store_.GetSummary(job.part_id);
    summary_.storage_s += Seconds(t0, Clock::now());
    if (absl::IsNotFound(stored.status())) return false;
    if (!stored.ok()) return stored.status();
    return StoredResultIsCurrent(*stored, sha256, options_.detector_version,
                                 options_.retry_failed);
  }

  absl::Status Skipped(const ModelJob& job) {
    JobReport report;
    report.part_id = job.part_id;
    report.path = job.path;
    report.outcome = JobOutcome::kSkipped;
    return Report(report);
  }

  // Stores the worker's record, or the failure. A record the store refuses
  // as invalid becomes a failure.
  absl::Status Store(const ModelJob& job, const std::string& sha256,
                     absl::StatusOr<PartRecord> result, double worker_s) {
    summary_.worker_s += worker_s;
    JobReport report;
    report.part_id = job.part_id;
    report.path = job.path;
    report.seconds = worker_s;
    if (result.ok()) {
      PartRecord& r = *result;
      Identify(job, sha256, r);
      r.status = PartStatus::kIndexed;
      r.error.clear();
      absl::Status put = Put(r);
      if (put.ok()) {
        report.outcome = JobOutcome::kIndexed;
        report.faces = static_cast<int32_t>(r.model.faces.size());
        report.symmetries = static_cast<int32_t>(r.detection.symmetries.size());
        summary_.faces += report.faces;
        return Report(report);
      }
      if (!absl::IsInvalidArgument(put)) return put;
      result = absl::InvalidArgumentError(absl::StrCat("store refused the result: ", put.message()));
    }
    PartRecord failed;
    Identify(job, sha256, failed);
    failed.status = PartStatus::kFailed;
    failed.error = std::string(result.status().message());
    if (failed.error.empty()) failed.error = result.status().ToString();
    failed.model.path = job.path;
    if (absl::Status put = Put(failed); !put.ok()) return put;
    report.outcome = JobOutcome::kFailed;
    report.reason = failed.error;
    summary_.failures.push_back({job.part_id, failed.error});
    return Report(report);
  }

  // Also renews the shared batch's leases when due and refreshes its state.
  absl::Status Tick(int32_t running) {
    progress_.running = running;
    progress_.elapsed_s = Seconds(start_, Clock::now());
    if (options_.shared != nullptr) {
      if (Seconds(last_beat_, Clock::now()) >= options_.shared->lease_s() / 3) {
        ISODEX_RETURN_IF_ERROR(options_.shared->Heartbeat());
        last_beat_ = Clock::now();
      }
      ISODEX_RETURN_IF_ERROR(Shared().status());
    }
    if (observer_) observer_->OnTick(progress_);
    return absl::OkStatus();
  }

  // The shared batch's state, also copied into the progress.
  absl::StatusOr<IndexBatchState> Shared() {
    ISODEX_ASSIGN_OR_RETURN(IndexBatchState st, options_.shared->State());
    progress_.total = st.total;
    progress_.done = st.done;
    progress_.indexers = std::max(st.indexers, 1);
    return st;
  }

  void set_running(int32_t running) { progress_.running = running; }

  IndexSummary Finish() {
    summary_.indexed = progress_.indexed;
    summary_.skipped = progress_.skipped;
    summary_.failed = progress_.failed;
    summary_.wall_s = Seconds(start_, Clock::now());
    std::sort(summary_.failures.begin(), summary_.failures.end());
    return summary_;
  }

 private:
  void Identify(const ModelJob& job, const std::string& sha256, PartRecord& r) const {
    r.part_id = job.part_id;
    r.source_path = job.path;
    r.sha256 = sha256;
    r.detector_version = options_.detector_version;
    r.indexed_at_unix = static_cast<int64_t>(std::time(nullptr));
  }

  absl::Status Put(const PartRecord& r) {
    const auto t0 = Clock::now();
    absl::Status s = store_.Put(r);
    summary_.storage_s += Seconds(t0, Clock::now());
    return s;
  }

  absl::Status Report(const JobReport& report) {
    ++progress_.done;
    switch (report.outcome) {
      case JobOutcome::kIndexed:
        ++progress_.indexed;
        break;
      case JobOutcome::kSkipped:
        ++progress_.skipped;
        break;
      case JobOutcome::kFailed:
        ++progress_.failed;
        break;
    }
    progress_.elapsed_s = Seconds(start_, Clock::now());
    if (options_.shared != nullptr) {
      ISODEX_RETURN_IF_ERROR(
          options_.shared->Finish(report.part_id, JobOutcomeName(report.outcome)).status());
      ISODEX_RETURN_IF_ERROR(Shared().status());
    }
    if (observer_) observer_->OnJob(report, progress_);
    return absl::OkStatus();
  }

  PartStore& store_;
  const IndexOptions& options_;
  IndexObserver* observer_;
  Clock::time_point start_;
  Clock::time_point last_beat_ = Clock::now();
  IndexProgress progress_;
  IndexSummary summary_;
};

absl::Status CheckIndexArguments(const std::vector<ModelJob>& jobs, const IndexOptions& options) {
  if (options.workers < 0) return absl::InvalidArgumentError("workers must be >= 0");
  if (options.detector_version.empty())
    return absl::InvalidArgumentError("detector_version must not be empty");
  if (options.limits.timeout_s < 0 || options.limits.max_memory_mb < 0)
    return absl::InvalidArgumentError("limits must be >= 0");
  std::set<std::string> ids;
  for (const ModelJob& job : jobs) {
    if (job.part_id.empty()) return absl::InvalidArgumentError("empty part id for " + job.path);
    if (!ids.insert(job.part_id).second)
      return absl::InvalidArgumentError(absl::StrCat("part id '", job.part_id, "' given twice"));
  }
  return absl::OkStatus();
}

// The jobs in the order this process starts them: largest files first (the
// long models start early and the batch ends with short ones on all
// workers), or as claimed from the shared batch, which orders its claims
// the same way.
class JobSource {
 public:
  JobSource(const std::vector<ModelJob>& jobs, IndexJobs* shared) : shared_(shared) {
    for (size_t i = 0; i < jobs.size(); ++i) order_.push_back({-FileSize(jobs[i].path), i});
    std::sort(order_.begin(), order_.end());
    if (shared_ == nullptr) return;
    for (const auto& [minus_size, i] : order_) {
      rows_.push_back({jobs[i].part_id, -minus_size});
      index_of_[jobs[i].part_id] = i;
    }
  }

  // The shared batch's rows (IndexJobs::Join).
  const std::vector<IndexJobRow>& rows() const { return rows_; }

  // The next job to start, nullopt when there is none now; claims up to
  // `free_workers` jobs at a time from a shared batch.
  absl::StatusOr<std::optional<size_t>> Next(int32_t free_workers) {
    if (shared_ == nullptr) {
      if (next_ == order_.size()) return std::optional<size_t>();
      return std::optional<size_t>(order_[next_++].second);
    }
    if (claimed_.empty()) {
      ISODEX_ASSIGN_OR_RETURN(std::vector<std::string> ids, shared_->Claim(free_workers));
      for (auto id = ids.rbegin(); id != ids.rend(); ++id) {
        auto it = index_of_.find(*id);
        if (it == index_of_.end())
          return absl::InternalError(absl::StrCat("claimed job '", *id, "' is not in the batch"));
        claimed_.push_back(it->second);
      }
    }
    if (claimed_.empty()) return std::optional<size_t>();
    const size_t i = claimed_.back();
    claimed_.pop_back();
    return std::optional<size_t>(i);
  }

 private:
  IndexJobs* shared_;
  std::vector<std::pair<int64_t, size_t>> order_;  // (-file size, job)
  size_t next_ = 0;
  std::vector<IndexJobRow> rows_;
  std::map<std::string, size_t> index_of_;  // part id -> job
  std::vector<size_t> claimed_;             // claimed, not started; next at the back
};

// Settles a job that needs no worker (a collision, a file that cannot be
// hashed, an unchanged file) and returns nullopt; else the file's sha256.
absl::StatusOr<std::optional<std::string>> SettleOrHash(const ModelJob& job, Batch& batch) {
  if (!job.also_given_by.empty()) {
    ISODEX_RETURN_IF_ERROR(batch.Store(job, "", CollisionError(job), 0.0));
    return std::optional<std::string>();
  }
  absl::StatusOr<std::string> sha = Sha256OfFile(job.path);
  if (!sha.ok()) {
    ISODEX_RETURN_IF_ERROR(batch.Store(job, "", sha.status(), 0.0));
    return std::optional<std::string>();
  }
  ISODEX_ASSIGN_OR_RETURN(const bool unchanged, batch.Unchanged(job, *sha));
  if (unchanged) {
    ISODEX_RETURN_IF_ERROR(batch.Skipped(job));
    return std::optional<std::string>();
  }
  return std::optional<std::string>(*std::move(sha));
}

}  // namespace

std::string_view JobOutcomeName(JobOutcome outcome) {
  switch (outcome) {
    case JobOutcome::kIndexed:
      return "indexed";
    case JobOutcome::kSkipped:
      return "skipped";
    case JobOutcome::kFailed:
      return "failed";
  }
  return "failed";
}

bool StoredResultIsCurrent(const PartSummary& stored, std::string_view sha256,
                           std::string_view detector_version, bool retry_failed) {
  return stored.sha256 == sha256 && stored.detector_version == detector_version &&
         (stored.status == PartStatus::kIndexed || !retry_failed);
}

int32_t DefaultWorkerCount() {
  const long n = ::sysconf(_SC_NPROCESSORS_ONLN);
  return n > 0 ? static_cast<int32_t>(n) : 1;
}

absl::StatusOr<IndexSummary> IndexModels(const std::vector<ModelJob>& jobs, PartStore& store,
                                         const ModelWork& work, const IndexOptions& options,
                                         IndexObserver* observer) {
  ISODEX_RETURN_IF_ERROR(CheckIndexArguments(jobs, options));
  const int32_t workers = options.workers > 0 ? options.workers : DefaultWorkerCount();
  JobSource source(jobs, options.shared);
  if (options.shared != nullptr)
    ISODEX_RETURN_IF_ERROR(options.shared->Join(BatchDigest(jobs, options), source.rows()));
  Batch batch(static_cast<int64_t>(jobs.size()), store, options, observer);
  WorkerProcesses processes(work, options.limits);
  std::map<int64_t, std::string> sha_of_ticket;  // ticket = job index
  while (true) {
    while (processes.running() < workers) {
      ISODEX_ASSIGN_OR_RETURN(const std::optional<size_t> index,
                              source.Next(workers - processes.running()));
      if (!index) break;
      ISODEX_ASSIGN_OR_RETURN(std::optional<std::string> sha,
                              SettleOrHash(jobs[*index], batch));
      if (!sha) continue;
      ISODEX_RETURN_IF_ERROR(processes.Start(static_cast<int64_t>(*index), jobs[*index].path));
      sha_of_ticket[static_cast<int64_t>(*index)] = *std::move(sha);
    }
    if (processes.running() == 0) {
      if (options.shared == nullptr) break;
      // Nothing to claim now: done when no other process holds a job;
      // else wait for them (or for a lease to expire).
      ISODEX_ASSIGN_OR_RETURN(const IndexBatchState st, batch.Shared());
      if (st.pending + st.running + st.expired == 0) break;
    }
    batch.set_running(processes.running());
    std::vector<WorkerResult> ended = processes.Wait(200);
    if (processes.running() == 0 && ended.empty())
      std::this_thread::sleep_for(std::chrono::milliseconds(200));  // polling the others
    batch.set_running(processes.running());
    for (WorkerResult& r : ended) {
      auto sha = sha_of_ticket.find(r.ticket);
      ISODEX_RETURN_IF_ERROR(batch.Store(jobs[static_cast<size_t>(r.ticket)], sha->second,
                                         std::move(r.record), r.wall_ms / 1000.0));
      sha_of_ticket.erase(sha);
    }
    // Leases stay renewed while results come in back to back.
    if (ended.empty() || options.shared != nullptr)
      ISODEX_RETURN_IF_ERROR(batch.Tick(processes.running()));
  }
  return batch.Finish();
}

}  // namespace isodex

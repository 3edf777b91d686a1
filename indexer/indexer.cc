#include "indexer/indexer.h"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <map>
#include <set>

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

  void Skipped(const ModelJob& job) {
    JobReport report;
    report.part_id = job.part_id;
    report.path = job.path;
    report.outcome = JobOutcome::kSkipped;
    Report(report);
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
        Report(report);
        return absl::OkStatus();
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
    Report(report);
    return absl::OkStatus();
  }

  void Tick(int32_t running) {
    progress_.running = running;
    progress_.elapsed_s = Seconds(start_, Clock::now());
    if (observer_) observer_->OnTick(progress_);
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

  void Report(const JobReport& report) {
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
    if (observer_) observer_->OnJob(report, progress_);
  }

  PartStore& store_;
  const IndexOptions& options_;
  IndexObserver* observer_;
  Clock::time_point start_;
  IndexProgress progress_;
  IndexSummary summary_;
};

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
  const int32_t workers = options.workers > 0 ? options.workers : DefaultWorkerCount();

  // Largest files first: the long models start early and the batch ends
  // with short ones on all workers.
  std::vector<std::pair<int64_t, size_t>> order;
  for (size_t i = 0; i < jobs.size(); ++i) order.push_back({-FileSize(jobs[i].path), i});
  std::sort(order.begin(), order.end());

  Batch batch(static_cast<int64_t>(jobs.size()), store, options, observer);
  WorkerProcesses processes(work, options.limits);
  std::map<int64_t, std::string> sha_of_ticket;  // ticket = job index
  size_t next = 0;
  while (true) {
    while (processes.running() < workers && next < order.size()) {
      const size_t index = order[next++].second;
      const ModelJob& job = jobs[index];
      if (!job.also_given_by.empty()) {
        ISODEX_RETURN_IF_ERROR(batch.Store(job, "", CollisionError(job), 0.0));
        continue;
      }
      absl::StatusOr<std::string> sha = Sha256OfFile(job.path);
      if (!sha.ok()) {
        if (absl::Status s = batch.Store(job, "", sha.status(), 0.0); !s.ok()) return s;
        continue;
      }
      absl::StatusOr<bool> unchanged = batch.Unchanged(job, *sha);
      if (!unchanged.ok()) return unchanged.status();
      if (*unchanged) {
        batch.Skipped(job);
        continue;
      }
      if (absl::Status s = processes.Start(static_cast<int64_t>(index), job.path); !s.ok())
        return s;
      sha_of_ticket[static_cast<int64_t>(index)] = *sha;
    }
    if (processes.running() == 0) break;
    batch.set_running(processes.running());
    std::vector<WorkerResult> ended = processes.Wait(200);
    if (ended.empty()) {
      batch.Tick(processes.running());
      continue;
    }
    batch.set_running(processes.running());
    for (WorkerResult& r : ended) {
      const ModelJob& job = jobs[static_cast<size_t>(r.ticket)];
      auto sha = sha_of_ticket.find(r.ticket);
      absl::Status s = batch.Store(job, sha->second, std::move(r.record), r.wall_ms / 1000.0);
      sha_of_ticket.erase(sha);
      if (!s.ok()) return s;
    }
  }
  return batch.Finish();
}

}  // namespace isodex

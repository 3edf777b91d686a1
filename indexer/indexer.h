// Indexing a batch of models into a PartStore: unchanged files are
// skipped, the others run in isolated worker processes (several at once),
// and each result (or failure, with its reason) is stored as one atomic
// Put. Killed at any moment, the store holds only complete parts, and
// running the same batch again finishes it without redoing them.
#ifndef ISODEX_INDEXER_INDEXER_H_
#define ISODEX_INDEXER_INDEXER_H_

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "indexer/model_files.h"
#include "indexer/worker_process.h"
#include "storage/index_jobs.h"
#include "storage/part_store.h"

namespace isodex {

struct IndexOptions {
  // Worker processes at once, >= 1. 0 (default): the number of cores.
  int32_t workers = 0;
  WorkerLimits limits;
  // Index every model, even unchanged ones. Default false.
  bool reindex = false;
  // Index again the unchanged models whose stored status is failed.
  // Default false: a failure is a result (rerun with a longer timeout and
  // this flag to retry them).
  bool retry_failed = false;
  // Stored with every part; a part stored with another value is stale.
  // Required (see DetectorConfig in indexer/model_work.h).
  std::string detector_version;
  // The batch shared with other indexers (PostgreSQL stores): jobs are
  // claimed from it instead of taken in order, each outcome marks its job
  // done, leases are renewed every lease/3, and the call returns once the
  // whole batch is done, by whichever process (it waits for jobs that
  // others hold, and takes over those whose lease expires). Null: this
  // process runs every job of `jobs`. Not owned.
  IndexJobs* shared = nullptr;
};

enum class JobOutcome { kIndexed, kSkipped, kFailed };
// "indexed", "skipped", "failed".
std::string_view JobOutcomeName(JobOutcome outcome);

// What happened to one model.
struct JobReport {
  std::string part_id;
  std::string path;
  JobOutcome outcome = JobOutcome::kSkipped;
  std::string reason;  // kFailed: why
  int32_t faces = 0;       // kIndexed
  int32_t symmetries = 0;  // kIndexed
  double seconds = 0.0;    // in the worker (0 when none ran)
};

// The state of the batch.
struct IndexProgress {
  int64_t total = 0;  // models in the batch
  int64_t done = 0;   // indexed + skipped + failed
  int64_t indexed = 0, skipped = 0, failed = 0;
  int32_t running = 0;    // workers in flight
  double elapsed_s = 0.0;  // since the batch started
  // Shared batch (IndexOptions::shared): total and done count the jobs of
  // every process, indexed/skipped/failed this process's; indexers is the
  // number of processes holding jobs (0: not shared).
  int32_t indexers = 0;
};

// Sees the batch go by (progress bars, logs). Called from the indexing
// thread.
class IndexObserver {
 public:
  virtual ~IndexObserver() = default;
  // After each model's outcome is stored.
  virtual void OnJob(const JobReport& report, const IndexProgress& progress) = 0;
  // About every `tick` while workers run.
  virtual void OnTick(const IndexProgress& progress) {}
};

struct IndexSummary {
  int64_t indexed = 0, skipped = 0, failed = 0;
  // (part id, reason) of every model that failed, in part id order.
  std::vector<std::pair<std::string, std::string>> failures;
  double wall_s = 0.0;
  // Time in the store (the skip checks and the Puts), in this process.
  double storage_s = 0.0;
  // Sum over models of their worker's wall time (reading, sampling,
  // detection, sending the result).
  double worker_s = 0.0;
  // Faces of the models indexed by this batch.
  int64_t faces = 0;
};

// The one skip rule, of the bulk indexer and of the server's uploads: the
// stored result `stored` of a part is current for a file of content
// `sha256` when it has that sha256 and `detector_version`, and it is
// indexed or (unless `retry_failed`) failed. A current result is kept and
// the file is not detected again.
bool StoredResultIsCurrent(const PartSummary& stored, std::string_view sha256,
                           std::string_view detector_version, bool retry_failed);

// Indexes `jobs` into `store` with `work` running in worker processes
// (indexer/worker_process.h: the caller must be single-threaded and must
// not have run OpenCASCADE). A model is skipped when reindex is off and
// the store holds a current result for its part id (StoredResultIsCurrent). Models go largest
// file first. A model that cannot be hashed (missing, unreadable, not a
// regular file) is stored as failed without a worker; so is one whose
// worker fails, crashes or times out.
// Errors: InvalidArgument for bad options or a part id given twice; the
// store's error when a skip check or a Put fails for another reason than
// an invalid record (the batch stops there; the parts stored so far stay).
// A record the store refuses as invalid is stored as failed instead.
// With options.shared, also the job table's errors; a model is run only
// once claimed, and is skipped by the same rule when another process
// stored it first.
absl::StatusOr<IndexSummary> IndexModels(const std::vector<ModelJob>& jobs, PartStore& store,
                                         const ModelWork& work, const IndexOptions& options,
                                         IndexObserver* observer = nullptr);

// The number of online cores, at least 1.
int32_t DefaultWorkerCount();

}  // namespace isodex

#endif  // ISODEX_INDEXER_INDEXER_H_

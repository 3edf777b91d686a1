// Runs the work of each model in its own child process (fork, no exec),
// under a time and an address-space limit, so that a model that crashes,
// hangs or exhausts memory inside OpenCASCADE becomes a failure with a
// reason and the parent goes on. The child sends its result over a pipe;
// it never touches the parent's files (it closes every inherited
// descriptor) and dies with the parent.
//
// Fork safety: the parent must be single-threaded when it starts a worker
// and must not have run OpenCASCADE code itself (the child would inherit
// its half-initialised state).
#ifndef ISODEX_INDEXER_WORKER_PROCESS_H_
#define ISODEX_INDEXER_WORKER_PROCESS_H_

#include <sys/types.h>

#include <chrono>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "storage/part_record.h"

namespace isodex {

// The work of one model, run in the child: reads the file at `path` and
// returns a record with at least model, detection and signatures filled
// (the parent sets the identity fields). An error is the reason the model
// failed.
using ModelWork = std::function<absl::StatusOr<PartRecord>(const std::string& path)>;

// The work of one model whose result is bytes in the caller's own
// encoding (a record and a mesh, a summary): what RunModelWorker runs.
using ModelBytesWork = std::function<absl::StatusOr<std::string>(const std::string& path)>;

struct WorkerLimits {
  // Wall-clock limit per model; the child is killed (SIGKILL) past it.
  // 0 = none. Default 300 s.
  double timeout_s = 300.0;
  // RLIMIT_AS of the child in MiB; an allocation beyond it fails (and is
  // reported as out of memory). It counts the whole address space,
  // libraries included (~200 MiB for OpenCASCADE). 0 = none. Default 4096.
  int64_t max_memory_mb = 4096;
  // The child is not a security boundary (same user, no namespaces), but
  // these bound what a model that takes over the reader can do with it:
  // RLIMIT_CPU is ceil(timeout_s) + 1 s when timeout_s > 0 (a second line
  // behind the wall-clock timer), and:
  // RLIMIT_FSIZE, bytes: the largest file the child may write (a write
  // beyond it is a crash, SIGXFSZ). -1 = none. Default 0: the work writes
  // no file.
  int64_t max_file_bytes = 0;
  // RLIMIT_NOFILE: descriptors the child may hold. 0 = none. Default 64.
  int64_t max_open_files = 64;
  // RLIMIT_NPROC: the child cannot fork or start a thread while its user
  // runs this many processes (the kernel ignores it for root). 0 = none.
  // Default 1: the work is single-threaded.
  int64_t max_processes = 1;
};

struct WorkerResult {
  int64_t ticket = 0;  // as given to Start
  // The record, or why the model failed: the work's own error, "timed out
  // after S s", "crashed (signal 11: SIGSEGV)", "out of memory (limit M
  // MB)", or "worker exited with code N"; a crash or an exit appends the
  // last line the child wrote to stderr, when there is one.
  absl::StatusOr<PartRecord> record;
  double wall_ms = 0.0;  // from fork to the end of the child
};

// The children in flight. Not thread-safe; one per batch.
class WorkerProcesses {
 public:
  WorkerProcesses(ModelWork work, WorkerLimits limits);
  // Kills (SIGKILL) and reaps the children still running.
  ~WorkerProcesses();
  WorkerProcesses(const WorkerProcesses&) = delete;
  WorkerProcesses& operator=(const WorkerProcesses&) = delete;

  // Forks a child that runs the work on `path`. Unavailable when fork or
  // pipe fails (too many processes or files).
  absl::Status Start(int64_t ticket, const std::string& path);

  // Waits at most `max_wait_ms` for children to end (timing out those past
  // their limit) and returns those that ended, possibly none. Returns at
  // once when none is running.
  std::vector<WorkerResult> Wait(int max_wait_ms);

  // Kills (SIGKILL) the child of `ticket`; a later Wait reports it as
  // Cancelled ("cancelled"). False when no running child has that ticket.
  bool Cancel(int64_t ticket);

  int running() const { return static_cast<int>(children_.size()); }

 private:
  friend absl::StatusOr<std::string> RunModelWorker(const std::string& path,
                                                    ModelBytesWork work,
                                                    const WorkerLimits& limits);
  // A child that ended: its payload (the work's bytes) or why it failed.
  struct Ended {
    int64_t ticket = 0;
    absl::StatusOr<std::string> payload;
    double wall_ms = 0.0;
  };
  struct Child {
    int64_t ticket = 0;
    pid_t pid = -1;
    int result_fd = -1;  // closed (-1) at end of stream
    int error_fd = -1;
    std::string result;  // bytes received
    std::string stderr_tail;
    std::chrono::steady_clock::time_point start, deadline;
    bool has_deadline = false;
    bool timed_out = false;
    bool cancelled = false;
    bool exited = false;
    int wait_status = 0;
  };
  WorkerProcesses(ModelBytesWork work, WorkerLimits limits, bool records);
  [[noreturn]] void RunChild(const std::string& path, int result_fd, int error_fd);
  Ended Finish(Child& child);
  std::vector<Ended> WaitEnded(int max_wait_ms);

  ModelBytesWork work_;
  bool records_ = true;  // the payloads are EncodeRecordWire (ModelWork)
  WorkerLimits limits_;
  std::vector<Child> children_;
};

// Runs `work` on `path` in one worker process under `limits` and waits for
// it: the bytes the work returned, or why it failed (the work's own error,
// or one of those of WorkerResult::record: "timed out after S s", a
// crash, out of memory). For the commands that read one model; the same
// fork safety as WorkerProcesses. Unavailable when fork or pipe fails.
absl::StatusOr<std::string> RunModelWorker(const std::string& path, ModelBytesWork work,
                                           const WorkerLimits& limits);

// "SIGSEGV" for 11 and so on; "signal N" when unnamed.
std::string SignalName(int signal);

}  // namespace isodex

#endif  // ISODEX_INDEXER_WORKER_PROCESS_H_

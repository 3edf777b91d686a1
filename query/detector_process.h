// Detection of uploaded models for a multi-threaded server. Forking a
// worker from a process that runs gRPC threads is unsafe (the child would
// inherit locks held by other threads), so the server forks one launcher
// process at start-up, while it is still single-threaded; the launcher
// runs each model in its own isolated worker process (indexer/
// worker_process.h: time and memory limits, a crash is a failure with a
// reason) and sends the records back over a socket. Thread-safe.
#ifndef ISODEX_QUERY_DETECTOR_PROCESS_H_
#define ISODEX_QUERY_DETECTOR_PROCESS_H_

#include <sys/types.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <future>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "absl/status/statusor.h"
#include "indexer/worker_process.h"
#include "storage/part_record.h"

namespace isodex {

class DetectorProcess {
 public:
  // Forks the launcher. Call while the process is single-threaded and has
  // not run OpenCASCADE: FailedPrecondition naming the thread count when
  // more than one thread runs. `parallel` workers at most run at once
  // (>= 1); more requests wait in the launcher's queue. Unavailable when
  // the fork or the socket fails.
  static absl::StatusOr<std::unique_ptr<DetectorProcess>> Start(ModelWork work,
                                                                WorkerLimits limits,
                                                                int32_t parallel);
  // Closes the socket: the launcher kills its workers and exits; reaps it.
  ~DetectorProcess();
  DetectorProcess(const DetectorProcess&) = delete;
  DetectorProcess& operator=(const DetectorProcess&) = delete;

  // Runs the work on the model file at `path` (readable by the launcher)
  // and returns its record, or the worker's error (the reader's or the
  // detector's message, a timeout, a crash). DeadlineExceeded when
  // `deadline` passes first, Cancelled when `cancelled` returns true
  // (polled about every 50 ms); either way the launcher then kills the
  // model's worker (or drops it from its queue) within about 100 ms.
  // Unavailable when the launcher has died.
  absl::StatusOr<PartRecord> Detect(const std::string& path,
                                    std::chrono::system_clock::time_point deadline,
                                    const std::function<bool()>& cancelled);

  // Models sent and not yet answered.
  int64_t pending() const;

  // Whether the launcher still runs (false once its socket has closed).
  bool alive() const;
  pid_t launcher_pid() const { return pid_; }

  // Called once, when the launcher ends other than through the destructor
  // (killed, crashed): from an internal thread, or from this call when it
  // has ended already. Replacing it waits for a call in progress; set
  // nullptr before what it uses goes away.
  void SetEndHandler(std::function<void()> on_end);

 private:
  DetectorProcess(pid_t pid, int fd);
  void ReadLoop();
  bool Send(uint64_t ticket, uint8_t kind, const std::string& path);

  pid_t pid_;
  int fd_;
  std::mutex write_mutex_;
  mutable std::mutex mutex_;
  std::map<uint64_t, std::promise<absl::StatusOr<PartRecord>>> waiting_;
  uint64_t next_ticket_ = 1;
  bool dead_ = false;
  std::atomic<bool> closing_{false};  // the destructor runs
  std::mutex end_mutex_;
  std::function<void()> on_end_;
  bool end_reported_ = false;  // under end_mutex_
  std::thread reader_;
};

}  // namespace isodex

#endif  // ISODEX_QUERY_DETECTOR_PROCESS_H_

// Cancels calls whose client stalls (internal to query/server). A
// handler blocked in ServerReader::Read has no timeout of its own: while
// it reads, the call is watched, and the watchdog's thread cancels it
// (ServerContext::TryCancel: the pending Read returns false, the client
// sees CANCELLED) when nothing arrived for the idle limit or the call's
// deadline passed. Thread-safe.
#ifndef ISODEX_QUERY_CALL_WATCHDOG_H_
#define ISODEX_QUERY_CALL_WATCHDOG_H_

#include <grpcpp/server_context.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <list>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

namespace isodex {

class CallWatchdog {
 public:
  using Clock = std::chrono::steady_clock;

  // Checks the watched calls every `period`.
  explicit CallWatchdog(Clock::duration period = std::chrono::milliseconds(100));
  ~CallWatchdog();
  CallWatchdog(const CallWatchdog&) = delete;
  CallWatchdog& operator=(const CallWatchdog&) = delete;

 private:
  struct Entry {
    grpc::ServerContext* ctx;
    Clock::time_point deadline;
    Clock::duration idle;
    std::atomic<int64_t> last_ns;  // Clock time of the last Touch
    std::string reason;            // why it was cancelled; under mutex_
  };

 public:
  // One watched call; unwatched on destruction (never cancelled after).
  class Watch {
   public:
    ~Watch();
    // Something arrived from the client.
    void Touch();
    // Why the watchdog cancelled the call ("" when it did not): "no data
    // for S s" or "the call exceeded its time".
    std::string reason() const;

   private:
    friend class CallWatchdog;
    Watch(CallWatchdog* dog, std::list<Entry>::iterator it) : dog_(dog), it_(it) {}
    CallWatchdog* dog_;
    std::list<Entry>::iterator it_;
  };

  // Watches `ctx` until the Watch ends: it is cancelled after `idle`
  // without Touch, or at `deadline`.
  std::unique_ptr<Watch> Start(grpc::ServerContext* ctx, Clock::time_point deadline,
                               Clock::duration idle);

 private:
  void Loop();
  const Clock::duration period_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::list<Entry> entries_;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace isodex

#endif  // ISODEX_QUERY_CALL_WATCHDOG_H_

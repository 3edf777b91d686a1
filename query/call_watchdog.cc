#include "query/call_watchdog.h"

#include "absl/strings/str_format.h"

namespace isodex {
namespace {

int64_t Ns(CallWatchdog::Clock::time_point t) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
}

}  // namespace

CallWatchdog::CallWatchdog(Clock::duration period) : period_(period) {
  thread_ = std::thread([this] { Loop(); });
}

CallWatchdog::~CallWatchdog() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

std::unique_ptr<CallWatchdog::Watch> CallWatchdog::Start(grpc::ServerContext* ctx,
                                                         Clock::time_point deadline,
                                                         Clock::duration idle) {
  std::lock_guard<std::mutex> lock(mutex_);
  entries_.emplace_front();
  Entry& e = entries_.front();
  e.ctx = ctx;
  e.deadline = deadline;
  e.idle = idle;
  e.last_ns = Ns(Clock::now());
  return std::unique_ptr<Watch>(new Watch(this, entries_.begin()));
}

CallWatchdog::Watch::~Watch() {
  std::lock_guard<std::mutex> lock(dog_->mutex_);
  dog_->entries_.erase(it_);
}

void CallWatchdog::Watch::Touch() { it_->last_ns = Ns(Clock::now()); }

std::string CallWatchdog::Watch::reason() const {
  std::lock_guard<std::mutex> lock(dog_->mutex_);
  return it_->reason;
}

void CallWatchdog::Loop() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (!cv_.wait_for(lock, period_, [&] { return stop_; })) {
    const Clock::time_point now = Clock::now();
    for (Entry& e : entries_) {
      if (!e.reason.empty()) continue;
      const auto quiet = std::chrono::nanoseconds(Ns(now) - e.last_ns.load());
      if (quiet > e.idle)
        e.reason = absl::StrFormat("no data from the client for %g s",
                                   std::chrono::duration<double>(e.idle).count());
      else if (now >= e.deadline)
        e.reason = "the call exceeded its time";
      else
        continue;
      e.ctx->TryCancel();
    }
  }
}

}  // namespace isodex

#include "query/detector_process.h"

#include <dirent.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <algorithm>
#include <deque>

#include "absl/strings/str_cat.h"
#include "indexer/record_wire.h"

namespace isodex {
namespace {

// Both ends are this program: host byte order, no version.
// Request:  u64 ticket, u8 kind, u64 length, path bytes (kind kDetect), or
//           nothing (kind kCancel: kill that ticket's worker, or drop it
//           from the queue).
// Response: u64 ticket, u8 ok, u64 length, payload (EncodeRecordWire when
//           ok, else i32 status code and the message).
constexpr size_t kRequestHeader = 17;
constexpr size_t kResponseHeader = 17;
constexpr uint8_t kDetect = 0;
constexpr uint8_t kCancel = 1;

// Threads of this process (/proc/self/task), 0 when unknown.
int ThreadCount() {
  DIR* dir = ::opendir("/proc/self/task");
  if (dir == nullptr) return 0;
  int n = 0;
  while (const dirent* e = ::readdir(dir))
    if (e->d_name[0] != '.') ++n;
  ::closedir(dir);
  return n;
}

bool WriteAll(int fd, const char* data, size_t size) {
  while (size > 0) {
    const ssize_t n = ::send(fd, data, size, MSG_NOSIGNAL);
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    data += n;
    size -= static_cast<size_t>(n);
  }
  return true;
}

template <typename T>
void Append(std::string& out, T v) {
  out.append(reinterpret_cast<const char*>(&v), sizeof(v));
}
template <typename T>
T Read(const std::string& in, size_t at) {
  T v;
  std::memcpy(&v, in.data() + at, sizeof(v));
  return v;
}

std::string Response(uint64_t ticket, const absl::StatusOr<PartRecord>& record) {
  std::string payload;
  if (record.ok()) {
    payload = EncodeRecordWire(*record);
  } else {
    Append(payload, static_cast<int32_t>(record.status().code()));
    payload += std::string(record.status().message());
  }
  std::string out;
  Append(out, ticket);
  Append(out, static_cast<uint8_t>(record.ok() ? 1 : 0));
  Append(out, static_cast<uint64_t>(payload.size()));
  out += payload;
  return out;
}

// The requests complete in `in` (consumed): detections join the queue,
// cancellations kill their worker or leave the queue.
void TakeRequests(std::string& in, std::deque<std::pair<uint64_t, std::string>>& queue,
                  WorkerProcesses& workers) {
  while (in.size() >= kRequestHeader) {
    const uint64_t ticket = Read<uint64_t>(in, 0);
    const uint8_t kind = Read<uint8_t>(in, 8);
    const uint64_t length = Read<uint64_t>(in, 9);
    if (in.size() - kRequestHeader < length) break;
    if (kind == kDetect) {
      queue.emplace_back(ticket, in.substr(kRequestHeader, length));
    } else if (!workers.Cancel(static_cast<int64_t>(ticket))) {
      queue.erase(std::remove_if(queue.begin(), queue.end(),
                                 [&](const auto& q) { return q.first == ticket; }),
                  queue.end());
    }
    in.erase(0, kRequestHeader + length);
  }
}

// The launcher: single-threaded, never returns.
[[noreturn]] void RunLauncher(int fd, ModelWork work, WorkerLimits limits, int32_t parallel) {
  int code = 0;
  {
    WorkerProcesses workers(std::move(work), limits);
    std::deque<std::pair<uint64_t, std::string>> queue;
    std::string in;
    bool open = true;
    while (open || workers.running() > 0 || !queue.empty()) {
      while (workers.running() < parallel && !queue.empty()) {
        auto [ticket, path] = queue.front();
        queue.pop_front();
        if (absl::Status s = workers.Start(static_cast<int64_t>(ticket), path); !s.ok()) {
          const std::string r = Response(ticket, s);
          if (!WriteAll(fd, r.data(), r.size())) open = false;
        }
      }
      if (!open) break;  // the server is gone: nobody reads the results
      pollfd p{fd, POLLIN, 0};
      const int n = ::poll(&p, 1, workers.running() > 0 ? 0 : 1000);
      if (n > 0) {
        char buffer[65536];
        const ssize_t got = ::read(fd, buffer, sizeof(buffer));
        if (got > 0) {
          in.append(buffer, static_cast<size_t>(got));
        } else if (got == 0 || (errno != EINTR && errno != EAGAIN)) {
          open = false;
        }
        TakeRequests(in, queue, workers);
      }
      if (!open) break;
      if (workers.running() > 0) {
        for (WorkerResult& r : workers.Wait(20)) {
          const std::string out = Response(static_cast<uint64_t>(r.ticket), r.record);
          if (!WriteAll(fd, out.data(), out.size())) {
            open = false;
            code = 1;
          }
        }
      }
    }
    // ~WorkerProcesses kills the workers still running.
  }
  ::_exit(code);
}

}  // namespace

absl::StatusOr<std::unique_ptr<DetectorProcess>> DetectorProcess::Start(ModelWork work,
                                                                         WorkerLimits limits,
                                                                         int32_t parallel) {
  if (parallel < 1) return absl::InvalidArgumentError("upload workers must be >= 1");
  // A child forked from a multi-threaded process inherits the locks other
  // threads held (gRPC's among them) and may deadlock on them.
  if (const int threads = ThreadCount(); threads > 1)
    return absl::FailedPreconditionError(absl::StrCat(
        "the detector launcher must be forked from a single-threaded process; ", threads,
        " threads run"));
  int fds[2];
  if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, fds) != 0)
    return absl::UnavailableError(absl::StrCat("socketpair: ", std::strerror(errno)));
  std::fflush(nullptr);
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) {
    const int err = errno;
    ::close(fds[0]);
    ::close(fds[1]);
    return absl::UnavailableError(absl::StrCat("fork: ", std::strerror(err)));
  }
  if (pid == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) ::_exit(125);
    ::close(fds[0]);
    // The server blocks SIGINT/SIGTERM to wait for them; the launcher
    // takes the defaults (the server stops it by closing the socket).
    sigset_t all;
    sigemptyset(&all);
    ::sigprocmask(SIG_SETMASK, &all, nullptr);
    ::signal(SIGINT, SIG_IGN);  // Ctrl-C reaches the whole process group
    ::signal(SIGPIPE, SIG_IGN);
    RunLauncher(fds[1], std::move(work), limits, parallel);
  }
  ::close(fds[1]);
  return std::unique_ptr<DetectorProcess>(new DetectorProcess(pid, fds[0]));
}

DetectorProcess::DetectorProcess(pid_t pid, int fd) : pid_(pid), fd_(fd) {
  reader_ = std::thread([this] { ReadLoop(); });
}

DetectorProcess::~DetectorProcess() {
  closing_ = true;
  ::shutdown(fd_, SHUT_RDWR);
  if (reader_.joinable()) reader_.join();
  ::close(fd_);
  int status = 0;
  while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
  }
}

void DetectorProcess::ReadLoop() {
  std::string in;
  char buffer[65536];
  while (true) {
    const ssize_t got = ::read(fd_, buffer, sizeof(buffer));
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) break;
    in.append(buffer, static_cast<size_t>(got));
    while (in.size() >= kResponseHeader) {
      const uint64_t ticket = Read<uint64_t>(in, 0);
      const bool ok = Read<uint8_t>(in, 8) != 0;
      const uint64_t length = Read<uint64_t>(in, 9);
      if (in.size() < kResponseHeader + length) break;
      const std::string_view payload = std::string_view(in).substr(kResponseHeader, length);
      absl::StatusOr<PartRecord> record;
      if (ok) {
        record = DecodeRecordWire(payload);
      } else if (payload.size() >= sizeof(int32_t)) {
        int32_t code = 0;
        std::memcpy(&code, payload.data(), sizeof(code));
        if (code == 0) code = static_cast<int32_t>(absl::StatusCode::kUnknown);
        record = absl::Status(static_cast<absl::StatusCode>(code),
                              std::string(payload.substr(sizeof(int32_t))));
      } else {
        record = absl::InternalError("the detector sent a damaged result");
      }
      {
        std::lock_guard<std::mutex> lock(mutex_);
        auto it = waiting_.find(ticket);
        if (it != waiting_.end()) {  // else: the caller gave up
          it->second.set_value(std::move(record));
          waiting_.erase(it);
        }
      }
      in.erase(0, kResponseHeader + length);
    }
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    dead_ = true;
    for (auto& [ticket, promise] : waiting_)
      promise.set_value(absl::UnavailableError("the detector process has ended"));
    waiting_.clear();
  }
  std::lock_guard<std::mutex> lock(end_mutex_);
  if (!closing_ && on_end_ && !end_reported_) {
    end_reported_ = true;
    on_end_();
  }
}

bool DetectorProcess::alive() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return !dead_;
}

void DetectorProcess::SetEndHandler(std::function<void()> on_end) {
  std::lock_guard<std::mutex> lock(end_mutex_);
  on_end_ = std::move(on_end);
  if (on_end_ && !end_reported_ && !alive()) {
    end_reported_ = true;
    on_end_();
  }
}

bool DetectorProcess::Send(uint64_t ticket, uint8_t kind, const std::string& path) {
  std::string request;
  Append(request, ticket);
  Append(request, kind);
  Append(request, static_cast<uint64_t>(path.size()));
  request += path;
  std::lock_guard<std::mutex> lock(write_mutex_);
  return WriteAll(fd_, request.data(), request.size());
}

int64_t DetectorProcess::pending() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return static_cast<int64_t>(waiting_.size());
}

absl::StatusOr<PartRecord> DetectorProcess::Detect(const std::string& path,
                                                   std::chrono::system_clock::time_point deadline,
                                                   const std::function<bool()>& cancelled) {
  uint64_t ticket = 0;
  std::future<absl::StatusOr<PartRecord>> result;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (dead_) return absl::UnavailableError("the detector process has ended");
    ticket = next_ticket_++;
    result = waiting_[ticket].get_future();
  }
  if (!Send(ticket, kDetect, path)) {
    std::lock_guard<std::mutex> lock(mutex_);
    waiting_.erase(ticket);
    return absl::UnavailableError("the detector process does not accept work");
  }
  while (true) {
    if (result.wait_for(std::chrono::milliseconds(50)) == std::future_status::ready)
      return result.get();
    absl::Status give_up;
    if (std::chrono::system_clock::now() >= deadline)
      give_up = absl::DeadlineExceededError("deadline exceeded while the model was detected");
    else if (cancelled && cancelled())
      give_up = absl::CancelledError("call cancelled while the model was detected");
    if (give_up.ok()) continue;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (waiting_.erase(ticket) == 0) return result.get();  // answered meanwhile
    }
    Send(ticket, kCancel, "");  // the launcher kills the worker
    return give_up;
  }
}

}  // namespace isodex

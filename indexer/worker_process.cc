#include "indexer/worker_process.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <string.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <new>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "indexer/record_wire.h"

namespace isodex {
namespace {

using Clock = std::chrono::steady_clock;

// The child's message: magic, kind, payload length, payload. A record
// payload is EncodeRecordWire; an error payload is the status code (i32)
// and the message.
constexpr char kMagic[4] = {'I', 'X', 'W', '1'};
constexpr uint8_t kKindRecord = 0;
constexpr uint8_t kKindError = 1;
constexpr size_t kHeaderBytes = 4 + 1 + 8;
constexpr size_t kStderrTailBytes = 4096;
constexpr int kResultFd = 3;

bool WriteAll(int fd, const char* data, size_t size) {
  while (size > 0) {
    const ssize_t n = ::write(fd, data, size);
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    data += n;
    size -= static_cast<size_t>(n);
  }
  return true;
}

std::string Frame(uint8_t kind, std::string_view payload) {
  std::string out(kMagic, sizeof(kMagic));
  out.push_back(static_cast<char>(kind));
  const uint64_t n = payload.size();
  out.append(reinterpret_cast<const char*>(&n), sizeof(n));
  out.append(payload.data(), payload.size());
  return out;
}

std::string ErrorPayload(const absl::Status& s) {
  const int32_t code = static_cast<int32_t>(s.code());
  std::string out(reinterpret_cast<const char*>(&code), sizeof(code));
  out.append(s.message().data(), s.message().size());
  return out;
}

// The last non-empty line of what the child wrote to stderr, shortened.
std::string LastLine(const std::string& text) {
  size_t end = text.size();
  while (true) {
    while (end > 0 && (text[end - 1] == '\n' || text[end - 1] == '\r')) --end;
    if (end == 0) return "";
    size_t begin = text.rfind('\n', end - 1);
    begin = begin == std::string::npos ? 0 : begin + 1;
    std::string line(absl::StripAsciiWhitespace(absl::string_view(text).substr(begin, end - begin)));
    if (!line.empty()) {
      if (line.size() > 300) line = line.substr(0, 297) + "...";
      return line;
    }
    end = begin;
  }
}

void SetLimit(int resource, rlim_t soft, rlim_t hard) {
  const rlimit r = {soft, hard};
  ::setrlimit(resource, &r);
}

void SetChildLimits(const WorkerLimits& limits) {
  SetLimit(RLIMIT_CORE, 0, 0);
  if (limits.max_memory_mb > 0) {
    const rlim_t bytes = static_cast<rlim_t>(limits.max_memory_mb) << 20;
    SetLimit(RLIMIT_AS, bytes, bytes);
  }
  if (limits.timeout_s > 0) {
    const rlim_t cpu = static_cast<rlim_t>(std::ceil(limits.timeout_s)) + 1;
    SetLimit(RLIMIT_CPU, cpu, cpu + 1);  // SIGXCPU, then SIGKILL
  }
  if (limits.max_file_bytes >= 0) {
    const rlim_t bytes = static_cast<rlim_t>(limits.max_file_bytes);
    SetLimit(RLIMIT_FSIZE, bytes, bytes);
  }
  if (limits.max_open_files > 0)
    SetLimit(RLIMIT_NOFILE, static_cast<rlim_t>(limits.max_open_files),
             static_cast<rlim_t>(limits.max_open_files));
  if (limits.max_processes > 0)
    SetLimit(RLIMIT_NPROC, static_cast<rlim_t>(limits.max_processes),
             static_cast<rlim_t>(limits.max_processes));
}

void CloseFd(int& fd) {
  if (fd >= 0) ::close(fd);
  fd = -1;
}

}  // namespace

std::string SignalName(int signal) {
  const char* abbrev = sigabbrev_np(signal);
  if (abbrev == nullptr) return absl::StrCat("signal ", signal);
  return absl::StrCat("SIG", abbrev);
}

WorkerProcesses::WorkerProcesses(ModelWork work, WorkerLimits limits)
    : WorkerProcesses(
          [work = std::move(work)](const std::string& path) -> absl::StatusOr<std::string> {
            absl::StatusOr<PartRecord> record = work(path);
            if (!record.ok()) return record.status();
            return EncodeRecordWire(*record);
          },
          limits, /*records=*/true) {}

WorkerProcesses::WorkerProcesses(ModelBytesWork work, WorkerLimits limits, bool records)
    : work_(std::move(work)), records_(records), limits_(limits) {}

WorkerProcesses::~WorkerProcesses() {
  for (Child& c : children_) {
    if (!c.exited) {
      ::kill(c.pid, SIGKILL);
      int status = 0;
      while (::waitpid(c.pid, &status, 0) < 0 && errno == EINTR) {
      }
    }
    CloseFd(c.result_fd);
    CloseFd(c.error_fd);
  }
}

absl::Status WorkerProcesses::Start(int64_t ticket, const std::string& path) {
  int result_pipe[2], error_pipe[2];
  if (::pipe2(result_pipe, O_CLOEXEC) != 0)
    return absl::UnavailableError(absl::StrCat("pipe: ", std::strerror(errno)));
  if (::pipe2(error_pipe, O_CLOEXEC) != 0) {
    const int err = errno;
    ::close(result_pipe[0]);
    ::close(result_pipe[1]);
    return absl::UnavailableError(absl::StrCat("pipe: ", std::strerror(err)));
  }
  // Buffered output would otherwise be written twice if the child flushed it.
  std::fflush(nullptr);
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) {
    const int err = errno;
    for (int fd : {result_pipe[0], result_pipe[1], error_pipe[0], error_pipe[1]}) ::close(fd);
    return absl::UnavailableError(absl::StrCat("fork: ", std::strerror(err)));
  }
  if (pid == 0) {
    // Die with the parent, even if it is killed with SIGKILL.
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) ::_exit(125);
    RunChild(path, result_pipe[1], error_pipe[1]);
  }
  ::close(result_pipe[1]);
  ::close(error_pipe[1]);
  for (int fd : {result_pipe[0], error_pipe[0]})
    ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) | O_NONBLOCK);
  Child c;
  c.ticket = ticket;
  c.pid = pid;
  c.result_fd = result_pipe[0];
  c.error_fd = error_pipe[0];
  c.start = Clock::now();
  if (limits_.timeout_s > 0) {
    c.has_deadline = true;
    c.deadline = c.start + std::chrono::duration_cast<Clock::duration>(
                               std::chrono::duration<double>(limits_.timeout_s));
  }
  children_.push_back(std::move(c));
  return absl::OkStatus();
}

void WorkerProcesses::RunChild(const std::string& path, int result_fd, int error_fd) {
  for (int sig : {SIGINT, SIGTERM, SIGPIPE, SIGSEGV, SIGABRT, SIGBUS, SIGFPE})
    ::signal(sig, SIG_DFL);
  // stdin and stdout from /dev/null (OpenCASCADE prints), stderr to the
  // parent (its last line explains a crash), the result on fd 3, nothing
  // else: the parent's database and the other children's pipes stay closed.
  // The pipes move above the standard descriptors first: a parent started
  // with 0, 1 or 2 closed may have received them as pipe ends.
  const int result_high = ::fcntl(result_fd, F_DUPFD, 10);
  const int error_high = ::fcntl(error_fd, F_DUPFD, 10);
  const int null_fd = ::open("/dev/null", O_RDWR);
  if (result_high < 0 || error_high < 0 || null_fd < 0 || ::dup2(null_fd, 0) < 0 ||
      ::dup2(null_fd, 1) < 0 || ::dup2(error_high, 2) < 0 || ::dup2(result_high, kResultFd) < 0)
    ::_exit(126);
  if (::close_range(kResultFd + 1, ~0U, 0) != 0)
    for (int fd = kResultFd + 1; fd < 4096; ++fd) ::close(fd);

  SetChildLimits(limits_);

  std::string frame;
  try {
    absl::StatusOr<std::string> bytes = work_(path);
    frame = bytes.ok() ? Frame(kKindRecord, *bytes) : Frame(kKindError, ErrorPayload(bytes.status()));
  } catch (const std::bad_alloc&) {
    frame = Frame(kKindError, ErrorPayload(absl::ResourceExhaustedError(absl::StrCat(
                                  "out of memory (limit ", limits_.max_memory_mb, " MB)"))));
  } catch (const std::exception& e) {
    frame = Frame(kKindError, ErrorPayload(absl::InternalError(
                                  absl::StrCat("uncaught exception: ", e.what()))));
  } catch (...) {
    frame = Frame(kKindError, ErrorPayload(absl::InternalError("uncaught exception")));
  }
  ::_exit(WriteAll(kResultFd, frame.data(), frame.size()) ? 0 : 124);
}

WorkerProcesses::Ended WorkerProcesses::Finish(Child& c) {
  Ended out;
  out.ticket = c.ticket;
  out.wall_ms = std::chrono::duration<double, std::milli>(Clock::now() - c.start).count();
  const std::string tail = LastLine(c.stderr_tail);
  const std::string said = tail.empty() ? "" : absl::StrCat(": ", tail);
  const int status = c.wait_status;
  if (c.cancelled) {
    out.payload = absl::CancelledError("cancelled");
    return out;
  }
  if (c.timed_out) {
    out.payload = absl::DeadlineExceededError(absl::StrFormat("timed out after %g s", limits_.timeout_s));
    return out;
  }
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    out.payload = absl::InternalError(
        absl::StrCat("crashed (signal ", sig, ": ", SignalName(sig), ")", said));
    return out;
  }
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  const std::string& r = c.result;
  if (code != 0 || r.size() < kHeaderBytes || std::memcmp(r.data(), kMagic, 4) != 0) {
    out.payload = absl::InternalError(absl::StrCat("worker exited with code ", code,
                                                  code == 0 ? " without a result" : "", said));
    return out;
  }
  uint64_t size = 0;
  std::memcpy(&size, r.data() + 5, sizeof(size));
  if (r.size() - kHeaderBytes != size) {
    out.payload = absl::InternalError("worker sent an incomplete result");
    return out;
  }
  const std::string_view payload = std::string_view(r).substr(kHeaderBytes);
  if (static_cast<uint8_t>(r[4]) == kKindRecord) {
    out.payload = std::string(payload);
  } else if (payload.size() >= sizeof(int32_t)) {
    int32_t status_code = 0;
    std::memcpy(&status_code, payload.data(), sizeof(status_code));
    std::string message(payload.substr(sizeof(int32_t)));
    if (status_code == 0) status_code = static_cast<int32_t>(absl::StatusCode::kUnknown);
    out.payload = absl::Status(static_cast<absl::StatusCode>(status_code), message);
  } else {
    out.payload = absl::InternalError("worker sent a damaged result");
  }
  return out;
}

bool WorkerProcesses::Cancel(int64_t ticket) {
  for (Child& c : children_) {
    if (c.ticket != ticket || c.exited || c.cancelled) continue;
    ::kill(c.pid, SIGKILL);
    c.cancelled = true;
    return true;
  }
  return false;
}

std::vector<WorkerResult> WorkerProcesses::Wait(int max_wait_ms) {
  std::vector<WorkerResult> results;
  for (Ended& e : WaitEnded(max_wait_ms)) {
    WorkerResult r;
    r.ticket = e.ticket;
    r.wall_ms = e.wall_ms;
    if (!e.payload.ok()) {
      r.record = e.payload.status();
    } else if (records_) {
      r.record = DecodeRecordWire(*e.payload);
    } else {
      r.record = absl::InternalError("worker result is not a record");
    }
    results.push_back(std::move(r));
  }
  return results;
}

absl::StatusOr<std::string> RunModelWorker(const std::string& path, ModelBytesWork work,
                                           const WorkerLimits& limits) {
  WorkerProcesses worker(std::move(work), limits, /*records=*/false);
  absl::Status started = worker.Start(0, path);
  if (!started.ok()) return started;
  while (true) {
    std::vector<WorkerProcesses::Ended> ended = worker.WaitEnded(60'000);
    if (!ended.empty()) return std::move(ended.front().payload);
  }
}

std::vector<WorkerProcesses::Ended> WorkerProcesses::WaitEnded(int max_wait_ms) {
  const Clock::time_point until = Clock::now() + std::chrono::milliseconds(max_wait_ms);
  std::vector<Ended> done;
  while (!children_.empty()) {
    const Clock::time_point now = Clock::now();
    bool awaiting_exit = false;
    for (Child& c : children_) {
      if (c.has_deadline && !c.timed_out && now >= c.deadline) {
        ::kill(c.pid, SIGKILL);
        c.timed_out = true;
      }
      // Both streams ended: the child is exiting (or killed); reap it.
      if (c.result_fd < 0 && c.error_fd < 0 && !c.exited) {
        int status = 0;
        const pid_t r = ::waitpid(c.pid, &status, WNOHANG);
        if (r == c.pid || (r < 0 && errno == ECHILD)) {
          c.exited = true;
          c.wait_status = status;
        } else {
          awaiting_exit = true;
        }
      }
    }
    for (auto it = children_.begin(); it != children_.end();) {
      if (it->exited) {
        done.push_back(Finish(*it));
        it = children_.erase(it);
      } else {
        ++it;
      }
    }
    if (!done.empty() || Clock::now() >= until) break;

    // Wait for output, the nearest deadline or the end of this call.
    Clock::time_point wake = until;
    for (const Child& c : children_)
      if (c.has_deadline && !c.timed_out) wake = std::min(wake, c.deadline);
    int timeout_ms = static_cast<int>(std::max<int64_t>(
        0, std::chrono::duration_cast<std::chrono::milliseconds>(wake - Clock::now()).count() + 1));
    if (awaiting_exit) timeout_ms = std::min(timeout_ms, 5);
    std::vector<pollfd> fds;
    std::vector<std::pair<Child*, bool>> owners;  // (child, is result stream)
    for (Child& c : children_) {
      if (c.result_fd >= 0) {
        fds.push_back({c.result_fd, POLLIN, 0});
        owners.push_back({&c, true});
      }
      if (c.error_fd >= 0) {
        fds.push_back({c.error_fd, POLLIN, 0});
        owners.push_back({&c, false});
      }
    }
    const int n = ::poll(fds.data(), fds.size(), timeout_ms);
    if (n <= 0) continue;  // timeout or EINTR: re-check deadlines
    char buffer[65536];
    for (size_t i = 0; i < fds.size(); ++i) {
      if (fds[i].revents == 0) continue;
      Child& c = *owners[i].first;
      int& fd = owners[i].second ? c.result_fd : c.error_fd;
      while (true) {
        const ssize_t got = ::read(fd, buffer, sizeof(buffer));
        if (got > 0) {
          if (owners[i].second) {
            c.result.append(buffer, static_cast<size_t>(got));
          } else {
            c.stderr_tail.append(buffer, static_cast<size_t>(got));
            if (c.stderr_tail.size() > 2 * kStderrTailBytes)
              c.stderr_tail.erase(0, c.stderr_tail.size() - kStderrTailBytes);
          }
          continue;
        }
        if (got < 0 && errno == EINTR) continue;
        if (got < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) break;
        CloseFd(fd);  // end of stream or error
        break;
      }
    }
  }
  return done;
}

}  // namespace isodex

#include "tests/util/wait.h"

#include <sys/wait.h>

#include <algorithm>
#include <cerrno>
#include <thread>

namespace isodex::testing {

bool WaitUntil(const std::function<bool()>& condition, std::chrono::duration<double> timeout,
               std::chrono::duration<double> poll) {
  using Clock = std::chrono::steady_clock;
  const Clock::time_point deadline =
      Clock::now() + std::chrono::duration_cast<Clock::duration>(timeout);
  while (true) {
    if (condition()) return true;
    const Clock::time_point now = Clock::now();
    if (now >= deadline) return false;
    // Never sleep past the deadline: the last call is at the deadline.
    const auto step = std::chrono::duration_cast<Clock::duration>(poll);
    std::this_thread::sleep_for(std::min(step, deadline - now));
  }
}

int WaitForExit(pid_t pid, std::chrono::duration<double> timeout) {
  int code = kStillRunning;
  WaitUntil(
      [&] {
        int status = 0;
        pid_t r;
        while ((r = ::waitpid(pid, &status, WNOHANG)) < 0 && errno == EINTR) {
        }
        if (r == 0) return false;
        if (r < 0)
          code = -1;
        else if (WIFEXITED(status))
          code = WEXITSTATUS(status);
        else if (WIFSIGNALED(status))
          code = 128 + WTERMSIG(status);
        else
          code = -1;
        return true;
      },
      timeout, std::chrono::milliseconds(5));
  return code;
}

}  // namespace isodex::testing

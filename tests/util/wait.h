// Waiting for a condition in tests: poll it until it holds or a deadline
// passes, instead of sleeping for a guessed time.
#ifndef ISODEX_TESTS_UTIL_WAIT_H_
#define ISODEX_TESTS_UTIL_WAIT_H_

#include <sys/types.h>

#include <chrono>
#include <functional>

namespace isodex::testing {

// Calls `condition` until it returns true (then returns true) or `timeout`
// has passed (then returns false), sleeping `poll` between calls. The
// condition is called at least once, and once more at the deadline.
bool WaitUntil(const std::function<bool()>& condition, std::chrono::duration<double> timeout,
               std::chrono::duration<double> poll = std::chrono::milliseconds(10));

// What WaitForExit saw of a child process.
inline constexpr int kStillRunning = -2;
// Waits up to `timeout` for the child `pid` to end and reaps it. Returns
// its exit code, 128 + signal when a signal ended it, kStillRunning when
// the timeout passed first (it is not killed), or -1 when `pid` is not a
// child of this process.
int WaitForExit(pid_t pid, std::chrono::duration<double> timeout);

}  // namespace isodex::testing

#endif  // ISODEX_TESTS_UTIL_WAIT_H_

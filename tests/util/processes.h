// Other processes seen through /proc, for tests of process trees (the
// server, its detector launcher and the launcher's workers).
#ifndef ISODEX_TESTS_UTIL_PROCESSES_H_
#define ISODEX_TESTS_UTIL_PROCESSES_H_

#include <sys/types.h>

#include <string>
#include <vector>

namespace isodex::testing {

// Whether `pid` exists and has not ended (a zombie has ended).
bool ProcessRuns(pid_t pid);

// The live processes whose parent is `pid`, by increasing pid.
std::vector<pid_t> ChildrenOf(pid_t pid);

// Whether the writable memory of process `pid` (its heap, stack and
// anonymous mappings) contains `needle`. False when it cannot be read.
bool MemoryContains(pid_t pid, const std::string& needle);

// The field `name` of /proc/PID/status in KiB (VmRSS, VmHWM), 0 if unknown.
long StatusKb(pid_t pid, const std::string& name);

}  // namespace isodex::testing

#endif  // ISODEX_TESTS_UTIL_PROCESSES_H_

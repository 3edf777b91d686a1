// Running the `isodex` binary of the build as a child process with its
// stdout and stderr in files (the CLI and gRPC tests run it for real).
#ifndef ISODEX_TESTS_UTIL_CLI_PROCESS_H_
#define ISODEX_TESTS_UTIL_CLI_PROCESS_H_

#include <sys/types.h>

#include <string>
#include <vector>

namespace isodex::testing {

// The binary: ISODEX_BINARY_DIR/bin/isodex.
inline constexpr char kCli[] = ISODEX_BINARY_DIR "/bin/isodex";

// Forks and execs kCli with `args`; the child writes stdout to out_path
// and stderr to err_path (exit 120 when it cannot open them, 127 when exec
// fails). Returns the child's pid (-1: fork failed).
pid_t SpawnCli(const std::vector<std::string>& args, const std::string& out_path,
               const std::string& err_path);

struct CliResult {
  // The exit code, 128 + signal when a signal ended it, -1 when it did not
  // end within RunCli's 600 s (it is then killed).
  int exit_code = -1;
  std::string out, err;
};

// Runs `isodex ARGS...` to completion with stdout and stderr in numbered
// files under `work_dir` (which must exist).
CliResult RunCli(const std::vector<std::string>& args, const std::string& work_dir);

// "isodex ARGS..." and the result's exit code, stdout and stderr: a failure
// message.
std::string Describe(const std::vector<std::string>& args, const CliResult& r);

// Coarse, seeded sampling options: --target-points 400 --pairing-samples
// 150 --seed 7. Each small model detects in well under a second; the gRPC
// fixture store (tests/grpc_store.sh) is indexed with them, so uploads to
// its server must use them too.
const std::vector<std::string>& FastSampling();

// `a` followed by `b`: a command and its common options.
std::vector<std::string> Concat(std::vector<std::string> a, const std::vector<std::string>& b);

}  // namespace isodex::testing

#endif  // ISODEX_TESTS_UTIL_CLI_PROCESS_H_

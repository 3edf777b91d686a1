// Starting the `isodex` binary of the build as a child process with its
// stdout and stderr in files (the CLI and gRPC tests run it for real).
#ifndef ISODEX_TESTS_CLI_PROCESS_H_
#define ISODEX_TESTS_CLI_PROCESS_H_

#include <sys/types.h>

#include <string>
#include <vector>

namespace isodex::testing {

// Forks and execs ISODEX_BINARY_DIR/bin/isodex with `args`; the child
// writes stdout to out_path and stderr to err_path (exit 120 when it cannot
// open them, 127 when exec fails). Returns the child's pid (-1: fork failed).
pid_t SpawnCli(const std::vector<std::string>& args, const std::string& out_path,
               const std::string& err_path);

}  // namespace isodex::testing

#endif  // ISODEX_TESTS_CLI_PROCESS_H_

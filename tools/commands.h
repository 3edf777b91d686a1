// The isodex subcommands. Each returns OK on success (--help included), a
// usage error (IsUsageError, tools/command_status.h) on bad usage, and the
// error itself when the input could not be processed; tools/main.cc prints
// a failure and maps it to the exit code 0, 1 or 2.
#ifndef ISODEX_TOOLS_COMMANDS_H_
#define ISODEX_TOOLS_COMMANDS_H_

#include <string>

#include "absl/status/status.h"
#include "core/detection.h"
#include "tools/command_status.h"

namespace isodex::cli {

// argv[0] is the subcommand name.
using Command = absl::Status (*)(int argc, char** argv);

absl::Status RunInspect(int argc, char** argv);
absl::Status RunVotes(int argc, char** argv);
absl::Status RunDetect(int argc, char** argv);
absl::Status RunIndex(int argc, char** argv);
absl::Status RunParts(int argc, char** argv);
absl::Status RunShow(int argc, char** argv);
absl::Status RunRm(int argc, char** argv);
absl::Status RunCompact(int argc, char** argv);
absl::Status RunServe(int argc, char** argv);
absl::Status RunQuery(int argc, char** argv);
absl::Status RunLoadTest(int argc, char** argv);
absl::Status RunReport(int argc, char** argv);
absl::Status RunExport(int argc, char** argv);
absl::Status RunRender(int argc, char** argv);
absl::Status RunSimilar(int argc, char** argv);
absl::Status RunDuplicates(int argc, char** argv);

// One symmetry in two lines (detect and show print it).
std::string DescribeSymmetry(const Symmetry& s);

}  // namespace isodex::cli

#endif  // ISODEX_TOOLS_COMMANDS_H_

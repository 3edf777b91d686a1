// What a subcommand's absl::Status means to `isodex` (tools/main.cc): OK is
// exit 0; a usage error exit 2; any other error exit 1. main prints a
// non-OK status as "isodex <command>: <message>" on stderr.
#ifndef ISODEX_TOOLS_COMMAND_STATUS_H_
#define ISODEX_TOOLS_COMMAND_STATUS_H_

#include <initializer_list>
#include <string>
#include <string_view>

#include "absl/status/status.h"

namespace isodex::cli {

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;
inline constexpr int kExitUsage = 2;

// Bad usage: InvalidArgument with the "isodex/usage" payload, so that it
// stays apart from an input error that is InvalidArgument too. An empty
// message prints nothing (the command has already shown its help).
absl::Status UsageError(std::string_view message);
// `status` marked as bad usage (its code and message kept); OK stays OK.
absl::Status AsUsageError(absl::Status status);
// True when `status` carries the usage payload.
bool IsUsageError(const absl::Status& status);

// A failure the command has already shown on stdout or stderr (a health
// status other than SERVING, a load report with failed calls, rm's errors
// per part): exit 1, and main prints nothing more.
absl::Status ShownFailure();

// `status` to be printed under `command` instead of the top-level command's
// name ("query part"); OK stays OK.
absl::Status InCommand(std::string_view command, absl::Status status);
// The name set by InCommand, else `fallback`.
std::string CommandName(const absl::Status& status, std::string_view fallback);

// The first non-OK status of `statuses`, else OK.
absl::Status FirstError(std::initializer_list<absl::Status> statuses);

// 0 for OK, 2 for a usage error, 1 for any other error.
int ExitCode(const absl::Status& status);

}  // namespace isodex::cli

#endif  // ISODEX_TOOLS_COMMAND_STATUS_H_

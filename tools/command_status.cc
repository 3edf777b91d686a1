#include "tools/command_status.h"

#include "absl/strings/cord.h"
#include "core/status_macros.h"

namespace isodex::cli {
namespace {

constexpr char kUsagePayload[] = "isodex/usage";
constexpr char kCommandPayload[] = "isodex/command";

}  // namespace

absl::Status UsageError(std::string_view message) {
  return AsUsageError(absl::InvalidArgumentError(Sv(message)));
}

absl::Status AsUsageError(absl::Status status) {
  if (!status.ok()) status.SetPayload(kUsagePayload, absl::Cord("1"));
  return status;
}

bool IsUsageError(const absl::Status& status) {
  return status.GetPayload(kUsagePayload).has_value();
}

absl::Status ShownFailure() { return absl::UnknownError(""); }

absl::Status InCommand(std::string_view command, absl::Status status) {
  if (!status.ok()) status.SetPayload(kCommandPayload, absl::Cord(Sv(command)));
  return status;
}

std::string CommandName(const absl::Status& status, std::string_view fallback) {
  if (auto name = status.GetPayload(kCommandPayload))
    return std::string(*name);
  return std::string(fallback);
}

absl::Status FirstError(std::initializer_list<absl::Status> statuses) {
  for (const absl::Status& s : statuses)
    if (!s.ok()) return s;
  return absl::OkStatus();
}

int ExitCode(const absl::Status& status) {
  if (status.ok()) return kExitOk;
  return IsUsageError(status) ? kExitUsage : kExitFailure;
}

}  // namespace isodex::cli

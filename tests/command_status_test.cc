// What a subcommand's status means to `isodex`: the exit code and the name
// the error is printed under (tools/command_status.h).
#include "tools/command_status.h"

#include <gtest/gtest.h>

#include "absl/status/status.h"

namespace isodex::cli {
namespace {

TEST(CommandStatusTest, ExitCodeIsZeroOneOrTwo) {
  EXPECT_EQ(ExitCode(absl::OkStatus()), kExitOk);
  EXPECT_EQ(ExitCode(absl::NotFoundError("x.step: cannot open")), kExitFailure);
  EXPECT_EQ(ExitCode(UsageError("expects exactly one MODEL argument")), kExitUsage);
  EXPECT_EQ(ExitCode(ShownFailure()), kExitFailure);
}

TEST(CommandStatusTest, UsageErrorIsApartFromAnInputErrorOfTheSameCode) {
  const absl::Status usage = UsageError("--db FILE is required");
  const absl::Status input = absl::InvalidArgumentError("x.step: not a STEP file");
  EXPECT_TRUE(absl::IsInvalidArgument(usage));
  EXPECT_EQ(usage.message(), "--db FILE is required");
  EXPECT_TRUE(IsUsageError(usage));
  EXPECT_FALSE(IsUsageError(input));
}

TEST(CommandStatusTest, AsUsageErrorKeepsCodeAndMessageAndLeavesOkAlone) {
  const absl::Status marked = AsUsageError(absl::UnavailableError("cannot connect"));
  EXPECT_TRUE(IsUsageError(marked));
  EXPECT_TRUE(absl::IsUnavailable(marked));
  EXPECT_EQ(marked.message(), "cannot connect");
  EXPECT_TRUE(AsUsageError(absl::OkStatus()).ok());
}

TEST(CommandStatusTest, ShownFailurePrintsNothing) {
  EXPECT_FALSE(ShownFailure().ok());
  EXPECT_TRUE(ShownFailure().message().empty());
  EXPECT_TRUE(UsageError("").message().empty());
}

TEST(CommandStatusTest, InCommandNamesTheSubcommand) {
  const absl::Status s = InCommand("query part", absl::NotFoundError("NOT_FOUND: no part"));
  EXPECT_EQ(CommandName(s, "query"), "query part");
  EXPECT_EQ(CommandName(absl::NotFoundError("x"), "query"), "query");
  EXPECT_TRUE(InCommand("query part", absl::OkStatus()).ok());
  // Both marks together: a usage error of a subcommand.
  const absl::Status usage = InCommand("query parts", UsageError("--failed and --indexed"));
  EXPECT_TRUE(IsUsageError(usage));
  EXPECT_EQ(CommandName(usage, "query"), "query parts");
}

TEST(CommandStatusTest, FirstErrorIsTheFirstNotOk) {
  EXPECT_TRUE(FirstError({absl::OkStatus(), absl::OkStatus()}).ok());
  const absl::Status s = FirstError(
      {absl::OkStatus(), absl::InvalidArgumentError("--top"), absl::NotFoundError("--db")});
  EXPECT_EQ(s.message(), "--top");
}

}  // namespace
}  // namespace isodex::cli

// Distributed bulk indexing on PostgreSQL (issue 17): three `isodex index`
// processes share one folder's batch through the store's job table; one is
// killed with SIGKILL while it holds a job, the other two take its job over
// once its lease expires, and a rerun changes nothing. Every file is
// stored exactly once: the store's change counter (one per Put) ends at
// the number of files. Also the store commands on a PostgreSQL URI.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <BRepTools.hxx>

#include <chrono>
#include <filesystem>
#include <string>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "eval/models/shapes.h"
#include "tests/util/cli_process.h"
#include "tests/util/files.h"
#include "tests/util/status_matchers.h"
#include "tests/util/store_backends.h"
#include "tests/util/wait.h"

namespace isodex {
namespace {

namespace fs = std::filesystem;
using ::isodex::testing::CliResult;
using ::isodex::testing::Concat;
using ::isodex::testing::FastSampling;
using ::isodex::testing::ReadAll;
using ::isodex::testing::ScratchStore;
using ::isodex::testing::StoreBackend;
using ::isodex::testing::WaitForExit;
using ::isodex::testing::WaitUntil;

constexpr int kModels = 12;

class DistributedIndexTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_OK(scratch_.status());
    models_ = scratch_.dir() + "/models";
    fs::create_directories(models_);
    const CliResult gen =
        isodex::testing::RunCli({"generate", models_, "--family", "demo"}, scratch_.dir());
    ASSERT_EQ(gen.exit_code, 0) << gen.err;
    for (int i = 0; static_cast<int>(Files()) < kModels; ++i) {
      const std::string path = absl::StrCat(models_, "/box-", i, ".brep");
      ASSERT_TRUE(BRepTools::Write(shapes::Box(10 + i, 20, 30 - i), path.c_str()));
    }
  }

  size_t Files() const {
    size_t n = 0;
    for (const auto& e : fs::directory_iterator(models_)) n += e.path().extension() == ".brep";
    return n;
  }

  std::vector<std::string> IndexArgs() const {
    return Concat({"index", models_, "--db", scratch_.db(), "-j", "1", "--lease", "2"},
                  FastSampling());
  }

  int64_t Query(const std::string& sql) {
    absl::StatusOr<int64_t> v = scratch_.QueryInt(sql);
    EXPECT_TRUE(v.ok()) << sql << ": " << v.status();
    return v.value_or(-1);
  }

  ScratchStore scratch_{StoreBackend::kPostgres, "distributed-index"};
  std::string models_;
};

TEST_F(DistributedIndexTest, KilledIndexersJobsAreRedoneAndEveryFileIsStoredOnce) {
  const std::string out = scratch_.dir() + "/indexer";
  std::vector<pid_t> pids;
  for (int i = 0; i < 3; ++i)
    pids.push_back(isodex::testing::SpawnCli(IndexArgs(), absl::StrCat(out, i, ".out"),
                                             absl::StrCat(out, i, ".err")));
  // Kill the first while it holds a job (its lease is live).
  char host[256] = {};
  ASSERT_EQ(::gethostname(host, sizeof host - 1), 0);
  const std::string owner = absl::StrCat(host, ":", pids[0]);
  ASSERT_TRUE(WaitUntil(
      [&] {
        absl::StatusOr<int64_t> n = scratch_.QueryInt(
            "SELECT count(*) FROM index_jobs WHERE state = 'running' AND owner = '" + owner + "'");
        return n.ok() && *n > 0;
      },
      std::chrono::seconds(120)))
      << "indexer " << owner << " never claimed a job: " << ReadAll(out + "0.err");
  ASSERT_EQ(::kill(pids[0], SIGKILL), 0);
  EXPECT_EQ(WaitForExit(pids[0], std::chrono::seconds(30)), 128 + SIGKILL);
  for (int i = 1; i < 3; ++i) {
    const int code = WaitForExit(pids[i], std::chrono::seconds(600));
    EXPECT_EQ(code, 0) << ReadAll(absl::StrCat(out, i, ".err"));
  }

  EXPECT_EQ(Query("SELECT count(*) FROM parts WHERE status = 'indexed'"), kModels);
  EXPECT_EQ(Query("SELECT count(*) FROM index_jobs WHERE state = 'done'"), kModels);
  // One Put per file: the killed indexer's job was stored once, by another.
  EXPECT_EQ(Query("SELECT changes FROM store_state"), kModels);
  EXPECT_GE(Query("SELECT max(attempts) FROM index_jobs"), 2) << "the killed job was redone";
  // Progress counted the whole batch: the last job line says 12/12.
  const std::string tails = ReadAll(out + "1.err") + ReadAll(out + "2.err");
  EXPECT_TRUE(absl::StrContains(tails, absl::StrCat("[", kModels, "/", kModels, "]"))) << tails;

  // The rerun checks every file again and stores nothing.
  const CliResult rerun = isodex::testing::RunCli(IndexArgs(), scratch_.dir());
  ASSERT_EQ(rerun.exit_code, 0) << rerun.err;
  EXPECT_TRUE(absl::StrContains(rerun.out, absl::StrCat("indexed 0, skipped ", kModels)))
      << rerun.out;
  EXPECT_EQ(Query("SELECT changes FROM store_state"), kModels);
  EXPECT_EQ(Query("SELECT count(*) FROM parts"), kModels);
}

TEST_F(DistributedIndexTest, StoreCommandsWorkOnAConnectionUri) {
  const CliResult index = isodex::testing::RunCli(IndexArgs(), scratch_.dir());
  ASSERT_EQ(index.exit_code, 0) << index.err;
  const CliResult parts =
      isodex::testing::RunCli({"parts", "--db", scratch_.db()}, scratch_.dir());
  ASSERT_EQ(parts.exit_code, 0) << parts.err;
  EXPECT_TRUE(absl::StrContains(parts.out, absl::StrCat(kModels, " parts (", kModels, " indexed")))
      << parts.out;
  const CliResult show =
      isodex::testing::RunCli({"show", "torus", "--db", scratch_.db(), "--json"}, scratch_.dir());
  ASSERT_EQ(show.exit_code, 0) << show.err;
  EXPECT_TRUE(absl::StrContains(show.out, "isodex.detect/1")) << show.out;
  const CliResult rm = isodex::testing::RunCli({"rm", "torus", "--db", scratch_.db()}, scratch_.dir());
  ASSERT_EQ(rm.exit_code, 0) << rm.err;
  EXPECT_EQ(Query("SELECT count(*) FROM parts"), kModels - 1);
  // A database that cannot be reached: exit 1, named, without the password.
  const CliResult down = isodex::testing::RunCli(
      {"parts", "--db", "postgresql://isodex:hunter2@/db?host=/nonexistent-dir"}, scratch_.dir());
  EXPECT_EQ(down.exit_code, 1);
  EXPECT_TRUE(absl::StrContains(down.err, "postgresql://isodex:***@/db")) << down.err;
  EXPECT_FALSE(absl::StrContains(down.err, "hunter2")) << down.err;
}

}  // namespace
}  // namespace isodex

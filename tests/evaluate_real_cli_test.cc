// isodex evaluate-real as a user runs it: bad usage and bad inputs are
// named, and a rerun into the same folder reuses the copies, the labels
// and the store (on two small OCCT sample models, coarse sampling).
#include <gtest/gtest.h>

#include <filesystem>

#include <nlohmann/json.hpp>

#include "tests/util/cli_process.h"
#include "tests/util/files.h"

namespace isodex {
namespace {

using ::isodex::testing::Concat;
using ::isodex::testing::Describe;
using ::isodex::testing::FastSampling;
using ::isodex::testing::RunCli;
using ::isodex::testing::TempDir;

namespace fs = std::filesystem;

constexpr char kOcct[] = "/usr/share/opencascade/data";

TEST(EvaluateRealCliTest, BadUsageAndInputsAreNamed) {
  TempDir dir;
  const std::vector<std::string> no_out = {"evaluate-real", std::string(kOcct) + "/step"};
  testing::CliResult r = RunCli(no_out, dir.path());
  EXPECT_EQ(r.exit_code, 2) << Describe(no_out, r);
  EXPECT_NE(r.err.find("--out DIR is required"), std::string::npos) << r.err;

  const std::vector<std::string> missing = {"evaluate-real", dir / "no-such-folder", "--out",
                                            dir / "out"};
  r = RunCli(missing, dir.path());
  EXPECT_EQ(r.exit_code, 1) << Describe(missing, r);
  EXPECT_NE(r.err.find("no-such-folder: no such file or folder"), std::string::npos) << r.err;

  const std::vector<std::string> bad = {"evaluate-real", kOcct,          "--out",
                                        dir / "out",     "--per-family", "-3"};
  r = RunCli(bad, dir.path());
  EXPECT_EQ(r.exit_code, 2) << Describe(bad, r);
  EXPECT_NE(r.err.find("per-family"), std::string::npos) << r.err;

  const std::vector<std::string> help = {"evaluate-real", "--help"};
  r = RunCli(help, dir.path());
  EXPECT_EQ(r.exit_code, 0) << Describe(help, r);
  EXPECT_NE(r.out.find("--per-family N"), std::string::npos);
}

nlohmann::json Stage(const nlohmann::json& j, const char* stage) { return j["times"][stage]; }

TEST(EvaluateRealCliTest, RerunReusesCopiesLabelsAndTheStore) {
  TempDir dir;
  const std::vector<std::string> args =
      Concat({"evaluate-real", std::string(kOcct) + "/occ/wedge_ok.brep",
              std::string(kOcct) + "/step/screw.step", "--out", dir / "out", "-j", "2",
              "--label-points", "3000", "--json", dir / "run.json"},
             FastSampling());
  testing::CliResult first = RunCli(args, dir.path());
  ASSERT_EQ(first.exit_code, 0) << Describe(args, first);
  EXPECT_NE(first.out.find("Copies in the top 3"), std::string::npos) << first.out;
  EXPECT_NE(first.err.find("evaluate-real: copies [2/2]"), std::string::npos) << first.err;
  absl::StatusOr<std::string> text = testing::ReadFile(dir / "run.json");
  ASSERT_TRUE(text.ok());
  nlohmann::json j = nlohmann::json::parse(*text);
  EXPECT_EQ(j["schema"], "isodex.evaluate-real/1");
  ASSERT_EQ(j["models"].size(), 2u);
  EXPECT_EQ(j["models"][0]["part_id"], "screw.step");
  EXPECT_EQ(j["models"][0]["family"], "step");
  EXPECT_EQ(j["models"][0]["copies"].size(), 3u);
  EXPECT_TRUE(j["models"][0].contains("labels"));
  EXPECT_EQ(j["totals"]["copies"]["total"], 6);
  EXPECT_EQ(Stage(j, "copies")["ran"], 2);
  EXPECT_EQ(Stage(j, "index")["ran"], 8);
  EXPECT_EQ(Stage(j, "similar")["ran"], 2);
  EXPECT_EQ(Stage(j, "similar")["cached"], 0);

  testing::CliResult second = RunCli(args, dir.path());
  ASSERT_EQ(second.exit_code, 0) << Describe(args, second);
  j = nlohmann::json::parse(*testing::ReadFile(dir / "run.json"));
  EXPECT_EQ(Stage(j, "copies")["cached"], 2);
  EXPECT_EQ(Stage(j, "copies")["ran"], 0);
  EXPECT_EQ(Stage(j, "index")["cached"], 8);
  EXPECT_EQ(Stage(j, "labels")["cached"], 2);
  EXPECT_EQ(Stage(j, "labels")["ran"], 0);
  // The answers were kept: same store, same binary.
  EXPECT_EQ(Stage(j, "similar")["cached"], 2);
  EXPECT_EQ(Stage(j, "similar")["ran"], 0);
  EXPECT_NE(second.err.find("2 answers kept"), std::string::npos) << second.err;
  // The same scores from the reused files.
  EXPECT_EQ(first.out.substr(0, first.out.find("Times")),
            second.out.substr(0, second.out.find("Times")));
}

// --copies-only --no-reexport: the vault of scripts/bench-vault. Each
// original gets its moved and mirrored copies only, and copies.csv lists
// them as an `isodex index --part-id` manifest; nothing is indexed. A later
// full run writes the re-exported copies it lacks.
TEST(EvaluateRealCliTest, CopiesOnlyWritesTheManifestAndNoStore) {
  TempDir dir;
  const std::vector<std::string> args = {"evaluate-real", std::string(kOcct) + "/occ/wedge_ok.brep",
                                         "--out",         dir / "out",
                                         "--copies-only", "--no-reexport"};
  testing::CliResult r = RunCli(args, dir.path());
  ASSERT_EQ(r.exit_code, 0) << Describe(args, r);
  EXPECT_NE(r.out.find("1 originals, 2 copies, 0 originals without copies"), std::string::npos)
      << r.out;
  const fs::path out = dir / "out";
  EXPECT_FALSE(fs::exists(out / "store.db"));
  absl::StatusOr<std::string> csv = testing::ReadFile(out / "copies.csv");
  ASSERT_TRUE(csv.ok()) << csv.status();
  EXPECT_EQ(csv->rfind("part_id,file_path,kind\n", 0), 0u) << *csv;
  EXPECT_NE(csv->find("\"wedge_ok.brep\","), std::string::npos) << *csv;
  EXPECT_NE(csv->find(".moved.brep\",moved\n"), std::string::npos) << *csv;
  EXPECT_NE(csv->find(".mirrored.brep\",mirrored\n"), std::string::npos) << *csv;
  EXPECT_EQ(csv->find("reexport"), std::string::npos) << *csv;
  // Every copy named in the manifest exists.
  for (const char* kind : {"moved", "mirrored"})
    EXPECT_TRUE(fs::exists(out / "copies" / "wedge_ok.brep.copies" /
                           (std::string("wedge_ok.") + kind + ".brep")));

  // Asked for re-exported copies, the same folder is not current any more.
  const std::vector<std::string> full = {"evaluate-real", std::string(kOcct) + "/occ/wedge_ok.brep",
                                         "--out", dir / "out", "--copies-only"};
  r = RunCli(full, dir.path());
  ASSERT_EQ(r.exit_code, 0) << Describe(full, r);
  EXPECT_NE(r.out.find("1 originals, 3 copies"), std::string::npos) << r.out;
  EXPECT_NE(testing::ReadFile(out / "copies.csv")->find(".reexport.step\",reexported"),
            std::string::npos);
}

}  // namespace
}  // namespace isodex

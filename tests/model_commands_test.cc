// The commands that read a model (inspect, votes, detect, report, export,
// render, similar --file) read it in a worker process under --timeout and
// --max-memory-mb (issue 15 item 12): a model that makes the reader or the
// sampler loop ends the command with "MODEL: timed out after S s", and no
// malformed file (mutants of real STEP, IGES and BREP files) crashes or
// hangs a command.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>

#include <chrono>
#include <ostream>
#include <string>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_replace.h"
#include "eval/models/model_writer.h"
#include "eval/models/shapes.h"
#include "storage/sqlite_store.h"
#include "tests/util/cli_process.h"
#include "tests/util/files.h"
#include "tests/util/model_mutants.h"
#include "tests/util/wait.h"

namespace isodex {
namespace {

using ::isodex::testing::Concat;
using ::isodex::testing::FastSampling;

constexpr char kOcct[] = "/usr/share/opencascade/data/";

struct Finished {
  int exit_code = testing::kStillRunning;  // kStillRunning: killed at the deadline
  double seconds = 0;
  std::string err;
};

// Runs isodex ARGS, killing it when it has not ended within `deadline`.
Finished RunWithin(const std::vector<std::string>& args, const testing::TempDir& dir,
                   double deadline_s) {
  static int n = 0;
  const std::string out = dir / absl::StrCat("run", n, ".out");
  const std::string err = dir / absl::StrCat("run", n++, ".err");
  const auto t0 = std::chrono::steady_clock::now();
  const pid_t pid = testing::SpawnCli(args, out, err);
  Finished f;
  f.exit_code = testing::WaitForExit(pid, std::chrono::duration<double>(deadline_s));
  if (f.exit_code == testing::kStillRunning) {
    ::kill(pid, SIGKILL);
    testing::WaitForExit(pid, std::chrono::seconds(10));
  }
  f.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  f.err = testing::ReadAll(err);
  return f;
}

// Room.brep with one edge 10^8 mm long: reading succeeds, and sampling its
// boundary would take hours.
std::string HangingModel(const testing::TempDir& dir) {
  std::string room = testing::ReadFile(std::string(kOcct) + "occ/Room.brep").value();
  const std::string edge = "1  2 0 0 400";
  EXPECT_NE(room.find(edge), std::string::npos);
  room.replace(room.find(edge), edge.size(), "1  2 0 0 99999999");
  const std::string path = dir / "room-long-edge.brep";
  testing::WriteFile(path, room);
  return path;
}

TEST(ModelCommandsTest, EveryModelCommandGivesUpAtItsTimeout) {
  const testing::TempDir dir("model-commands");
  const std::string model = HangingModel(dir);
  const std::string db = dir / "empty.db";
  ASSERT_TRUE(SqliteStore::Open(db).ok());
  const std::vector<std::vector<std::string>> commands = {
      {"inspect", model},
      {"votes", model},
      {"detect", model},
      {"report", model, "-o", dir / "r.html"},
      {"export", model, "-o", dir / "r.glb"},
      {"render", model, "-o", dir / "r.png"},
      {"similar", "--file", model, "--db", db},
  };
  for (const std::vector<std::string>& c : commands) {
    SCOPED_TRACE(c[0]);
    const Finished f = RunWithin(Concat(c, {"--timeout", "2"}), dir, 60);
    EXPECT_EQ(f.exit_code, 1) << f.err;
    EXPECT_LT(f.seconds, 30);
    EXPECT_NE(f.err.find(model + ": timed out after 2 s"), std::string::npos) << f.err;
  }
}

TEST(ModelCommandsTest, MemoryLimitEndsTheCommandClearly) {
  const testing::TempDir dir("model-commands");
  const std::string model = std::string(kOcct) + "step/screw.step";
  const Finished f = RunWithin({"inspect", model, "--max-memory-mb", "30"}, dir, 120);
  EXPECT_EQ(f.exit_code, 1) << f.err;
  EXPECT_NE(f.err.find(model + ": out of memory (limit 30 MB)"), std::string::npos) << f.err;
}

// Without limits a good model reads as before.
TEST(ModelCommandsTest, GoodModelReadsInTheWorker) {
  const testing::TempDir dir("model-commands");
  const std::string model = std::string(kOcct) + "occ/Room.brep";
  const Finished f =
      RunWithin(Concat({"detect", model, "--json", dir / "d.json"}, FastSampling()), dir, 300);
  EXPECT_EQ(f.exit_code, 0) << f.err;
  EXPECT_NE(testing::ReadAll(dir / "d.json").find("\"schema\": \"isodex.detect/1\""),
            std::string::npos);
}

// --- malformed files ---

struct Source {
  const char* name;
  std::string (*bytes)(const testing::TempDir& dir);
  const char* extension;
};

std::string Occt(const std::string& name) {
  return testing::ReadFile(std::string(kOcct) + name).value();
}
std::string RoomBrep(const testing::TempDir&) { return Occt("occ/Room.brep"); }
std::string NutBrep(const testing::TempDir&) { return Occt("occ/mal_ecrou.brep"); }
std::string ScrewStep(const testing::TempDir&) { return Occt("step/screw.step"); }
std::string PlateIges(const testing::TempDir& dir) {
  const std::string path = dir / "plate.igs";
  EXPECT_TRUE(WriteModelFile(shapes::PlateWithHole(60, 40, 5, 8), ModelFormat::kIges, path).ok());
  return testing::ReadAll(path);
}

void PrintTo(const Source& s, std::ostream* os) { *os << s.name; }

class MalformedModelTest : public ::testing::TestWithParam<Source> {};

// 20 mutants of each source (80 in all): truncations, byte flips, extreme
// numbers, dropped and repeated lines, absurd counts. Each ends within
// its timeout plus start-up with a model or an error naming the file,
// never a signal. Before the worker and the pre-checks, `isodex inspect`
// hung on some (a truncated BREP loops inside BRepTools_ShapeSet; an
// unknown edge representation, 1e308 coordinates in ShapeFix).
TEST_P(MalformedModelTest, NeverCrashesOrHangsTheCommand) {
  const testing::TempDir dir("malformed");
  const Source& source = GetParam();
  const std::vector<testing::Mutant> mutants = testing::MutantsOf(source.bytes(dir), 20, 15);
  ASSERT_EQ(mutants.size(), 20u);
  int refused = 0;
  for (size_t i = 0; i < mutants.size(); ++i) {
    const std::string path =
        dir / absl::StrCat(source.name, ".", i, ".", mutants[i].kind, source.extension);
    testing::WriteFile(path, mutants[i].bytes);
    const Finished f = RunWithin(
        Concat({"inspect", path, "--timeout", "20", "--target-points", "2000"}, {}), dir, 90);
    SCOPED_TRACE(path);
    EXPECT_TRUE(f.exit_code == 0 || f.exit_code == 1) << f.exit_code << " " << f.err;
    if (f.exit_code == 1) {
      ++refused;
      EXPECT_TRUE(absl::StartsWith(f.err, "isodex inspect: " + path + ": ")) << f.err;
    }
  }
  EXPECT_GT(refused, 0);  // the mutants are malformed enough to be noticed
}

INSTANTIATE_TEST_SUITE_P(
    Sources, MalformedModelTest,
    ::testing::Values(Source{"room", RoomBrep, ".brep"}, Source{"nut", NutBrep, ".brep"},
                      Source{"screw", ScrewStep, ".step"}, Source{"plate", PlateIges, ".igs"}),
    [](const ::testing::TestParamInfo<Source>& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace isodex

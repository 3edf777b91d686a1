// isodex index / parts / show / rm, driven as subprocesses: a stored part
// shows exactly what `isodex detect` finds for its file; a directory of
// good and bad files indexes every good model and records each bad one
// with its reason; SIGKILL at 20+ random moments leaves a sound database
// holding only complete parts, and a rerun finishes the job to the same
// result as an uninterrupted run; readers work while an indexer writes.
// Models are small and sampled coarsely to keep the suite fast.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <BRepTools.hxx>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "eval/models/shapes.h"
#include "indexer/record_wire.h"
#include "storage/sqlite_store.h"
#include "tests/util/cli_process.h"
#include "tests/util/files.h"
#include "tests/util/wait.h"

namespace isodex {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

using ::isodex::testing::CliResult;
using ::isodex::testing::Concat;
using ::isodex::testing::Describe;
using ::isodex::testing::FastSampling;
using ::isodex::testing::ReadAll;
using ::isodex::testing::WaitForExit;
using ::isodex::testing::WaitUntil;
using ::isodex::testing::WriteFile;

// A running `isodex` with stdout and stderr in files.
struct Process {
  pid_t pid = -1;
  std::string out_path, err_path;
};

Process Spawn(const std::vector<std::string>& args, const std::string& out_base) {
  Process p;
  p.out_path = out_base + ".out";
  p.err_path = out_base + ".err";
  p.pid = isodex::testing::SpawnCli(args, p.out_path, p.err_path);
  return p;
}

// What two runs must agree on: everything but the time of indexing and
// the timings.
std::string Comparable(PartRecord r) {
  r.indexed_at_unix = 0;
  r.detection.timings = StageTimings();
  return EncodeRecordWire(r);
}

std::map<std::string, std::string> StoredParts(const std::string& db) {
  std::map<std::string, std::string> out;
  SqliteStoreOptions options;
  options.read_only = true;
  auto store = SqliteStore::Open(db, options);
  EXPECT_TRUE(store.ok()) << store.status();
  if (!store.ok()) return out;
  ListOptions list;
  list.page_size = kMaxPageSize;
  auto page = (*store)->List(list);
  EXPECT_TRUE(page.ok()) << page.status();
  if (!page.ok()) return out;
  for (const PartSummary& s : page->parts) {
    auto record = (*store)->Get(s.part_id);
    EXPECT_TRUE(record.ok()) << s.part_id << ": " << record.status();
    if (record.ok()) out[s.part_id] = Comparable(*record);
  }
  return out;
}

// Processes whose command line mentions `text` (the workers of a batch
// share their parent's command line).
int ProcessesMentioning(const std::string& text) {
  int n = 0;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator("/proc", ec)) {
    const std::string name = e.path().filename().string();
    if (name.empty() || !std::isdigit(static_cast<unsigned char>(name[0]))) continue;
    std::string cmdline = ReadAll(e.path().string() + "/cmdline");
    std::replace(cmdline.begin(), cmdline.end(), '\0', ' ');
    // A zombie has an empty command line; it is gone for our purpose.
    if (absl::StrContains(cmdline, text)) ++n;
  }
  return n;
}

class IndexCliTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = isodex::testing::MakeTempDir("index-cli");
    // The demo family: 4 small models with known symmetries.
    const CliResult gen =
        isodex::testing::RunCli({"generate", root_ + "/models", "--family", "demo"}, root_);
    ASSERT_EQ(gen.exit_code, 0) << gen.err;
    // And a few more written here, in a subfolder.
    fs::create_directories(root_ + "/models/solids");
    ASSERT_TRUE(BRepTools::Write(shapes::Box(10, 20, 30), (root_ + "/models/solids/box.brep").c_str()));
    ASSERT_TRUE(BRepTools::Write(shapes::CylinderFace(5, 12),
                                 (root_ + "/models/solids/cylinder.brep").c_str()));
    ASSERT_TRUE(BRepTools::Write(shapes::ConeFace(0.4, 6, 10),
                                 (root_ + "/models/solids/cone.brep").c_str()));
    ASSERT_TRUE(BRepTools::Write(shapes::Box(8, 8, 3), (root_ + "/models/solids/tile.brep").c_str()));
  }
  static void TearDownTestSuite() {
    std::error_code ec;
    fs::remove_all(root_, ec);
  }
  void SetUp() override {
    dir_ = root_ + "/" + ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::create_directories(dir_);
  }

  static std::string models() { return root_ + "/models"; }
  CliResult Isodex(const std::vector<std::string>& args) {
    return isodex::testing::RunCli(args, dir_);
  }

  static std::string root_;
  std::string dir_;
};
std::string IndexCliTest::root_;

// `a` and `b` are the same JSON but for numbers within the store's f32
// precision (docs/schema.md: face areas and boxes, detection reals), which
// `path` names on the first difference.
::testing::AssertionResult SameUpToFloats(const nlohmann::json& a, const nlohmann::json& b,
                                          const std::string& path = "") {
  if (a.is_number_float() || b.is_number_float()) {
    if (!a.is_number() || !b.is_number())
      return ::testing::AssertionFailure() << path << ": " << a << " vs " << b;
    const double x = a.get<double>(), y = b.get<double>();
    if (x == y || std::abs(x - y) <= 2e-7 * std::max(std::abs(x), std::abs(y)) + 1e-12)
      return ::testing::AssertionSuccess();
    return ::testing::AssertionFailure() << path << ": " << x << " vs " << y;
  }
  if (a.type() != b.type() || a.size() != b.size())
    return ::testing::AssertionFailure() << path << ": " << a.dump() << " vs " << b.dump();
  if (a.is_object()) {
    for (auto it = a.begin(); it != a.end(); ++it) {
      if (!b.contains(it.key())) return ::testing::AssertionFailure() << path << "." << it.key();
      auto r = SameUpToFloats(*it, b[it.key()], path + "." + it.key());
      if (!r) return r;
    }
    return ::testing::AssertionSuccess();
  }
  if (a.is_array()) {
    for (size_t i = 0; i < a.size(); ++i) {
      auto r = SameUpToFloats(a[i], b[i], path + "[" + std::to_string(i) + "]");
      if (!r) return r;
    }
    return ::testing::AssertionSuccess();
  }
  if (a != b) return ::testing::AssertionFailure() << path << ": " << a << " vs " << b;
  return ::testing::AssertionSuccess();
}

TEST_F(IndexCliTest, ShowOfAStoredPartEqualsDetectOfItsFile) {
  const std::string db = dir_ + "/parts.db";
  const std::vector<std::string> index =
      Concat({"index", models(), "--db", db, "-j", "2"}, FastSampling());
  const CliResult r = Isodex(index);
  ASSERT_EQ(r.exit_code, 0) << Describe(index, r);
  EXPECT_TRUE(absl::StrContains(r.out, "indexed 8, skipped 0, failed 0")) << r.out;
  // Not a terminal: one log line per model.
  EXPECT_TRUE(absl::StrContains(r.err, "[8/8] ")) << r.err;
  EXPECT_TRUE(absl::StrContains(r.err, "indexed solids/box (6 faces")) << r.err;

  const CliResult parts = Isodex({"parts", "--db", db, "--json"});
  ASSERT_EQ(parts.exit_code, 0) << parts.err;
  const nlohmann::json listed = nlohmann::json::parse(parts.out);
  ASSERT_EQ(listed["parts"].size(), 8u) << parts.out;
  for (const nlohmann::json& p : listed["parts"]) {
    const std::string id = p["part_id"];
    EXPECT_EQ(p["status"], "indexed") << id;
    EXPECT_EQ(p["detector_version"],
              ISODEX_DETECTOR_VERSION " target-points=400 pairing-samples=150 seed=7");
    const std::vector<std::string> show = {"show", id, "--db", db, "--json", "--no-timings"};
    const CliResult shown = Isodex(show);
    ASSERT_EQ(shown.exit_code, 0) << Describe(show, shown);
    const std::vector<std::string> detect =
        Concat({"detect", p["source_path"], "--json", "-", "--no-timings"}, FastSampling());
    const CliResult detected = Isodex(detect);
    ASSERT_EQ(detected.exit_code, 0) << Describe(detect, detected);
    const nlohmann::json a = nlohmann::json::parse(shown.out), b = nlohmann::json::parse(detected.out);
    EXPECT_EQ(a["schema"], "isodex.detect/1");
    EXPECT_TRUE(SameUpToFloats(a, b)) << id << "\nshow:\n" << shown.out << "\ndetect:\n"
                                      << detected.out;
  }
  // The demo models have symmetries, and show says so in text too.
  const CliResult plate = Isodex({"show", "plate-with-hole", "--db", db});
  ASSERT_EQ(plate.exit_code, 0) << plate.err;
  EXPECT_TRUE(absl::StrContains(plate.out, "plate-with-hole: indexed")) << plate.out;
  EXPECT_TRUE(absl::StrContains(plate.out, "7 faces")) << plate.out;
  for (const nlohmann::json& p : listed["parts"])
    if (p["part_id"] == "plate-with-hole") EXPECT_GT(p["symmetries"].get<int>(), 0) << p;

  // Same command again: nothing to do.
  const CliResult again = Isodex(index);
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_TRUE(absl::StrContains(again.out, "indexed 0, skipped 8, failed 0")) << again.out;
  EXPECT_TRUE(absl::StrContains(again.err, "skipped torus (unchanged)")) << again.err;
}

TEST_F(IndexCliTest, MixedDirectoryIndexesGoodModelsAndRecordsEachBadOne) {
  const std::string in = dir_ + "/mixed";
  fs::create_directories(in + "/nested");
  fs::copy_file(models() + "/plate-with-hole.brep", in + "/good1.brep");
  fs::copy_file(models() + "/solids/box.brep", in + "/nested/good2.brep");
  std::mt19937 rng(3);
  std::string garbage(5000, '\0');
  for (char& c : garbage) c = static_cast<char>(rng());
  WriteFile(in + "/garbage.step", garbage);
  WriteFile(in + "/empty.brep", "");
  WriteFile(in + "/nested/notes.igs", "not an IGES file at all\n");
  WriteFile(in + "/readme.txt", "ignored: not a model extension\n");
  fs::create_symlink(in + "/vanished.stp", in + "/dangling.stp");
  ASSERT_EQ(::mkfifo((in + "/fifo.brep").c_str(), 0600), 0);
  fs::copy_file(models() + "/torus.brep", in + "/locked.brep");
  fs::permissions(in + "/locked.brep", fs::perms::none);
  const bool root = ::geteuid() == 0;  // root reads it anyway: then it is a good model

  const std::string db = dir_ + "/parts.db";
  const std::vector<std::string> index = Concat({"index", in, "--db", db}, FastSampling());
  const CliResult r = Isodex(index);
  ASSERT_EQ(r.exit_code, 0) << Describe(index, r);
  const int good = root ? 3 : 2;
  EXPECT_TRUE(absl::StrContains(r.out, absl::StrCat("indexed ", good, ", skipped 0, failed ", 8 - good)))
      << r.out;
  EXPECT_TRUE(absl::StrContains(r.out, "failed:\n")) << r.out;

  const CliResult parts = Isodex({"parts", "--db", db, "--json"});
  ASSERT_EQ(parts.exit_code, 0) << parts.err;
  std::map<std::string, nlohmann::json> by_id;
  const nlohmann::json listed = nlohmann::json::parse(parts.out);
  for (const nlohmann::json& p : listed["parts"]) by_id[p["part_id"].get<std::string>()] = p;
  ASSERT_EQ(by_id.size(), 8u) << parts.out;
  EXPECT_EQ(by_id["good1"]["status"], "indexed");
  EXPECT_EQ(by_id["nested/good2"]["status"], "indexed");
  EXPECT_EQ(by_id["nested/good2"]["faces"], 6);
  auto reason = [&](const std::string& id) -> std::string {
    EXPECT_EQ(by_id[id]["status"], "failed") << id;
    return by_id[id].value("error", "");
  };
  EXPECT_TRUE(absl::StrContains(reason("empty"), "empty")) << reason("empty");
  EXPECT_TRUE(absl::StrContains(reason("garbage"), in + "/garbage.step")) << reason("garbage");
  EXPECT_TRUE(absl::StrContains(reason("nested/notes"), "notes.igs")) << reason("nested/notes");
  EXPECT_TRUE(absl::StrContains(reason("dangling"), "No such file")) << reason("dangling");
  EXPECT_TRUE(absl::StrContains(reason("fifo"), "not a regular file")) << reason("fifo");
  if (root) {
    EXPECT_EQ(by_id["locked"]["status"], "indexed");
  } else {
    EXPECT_TRUE(absl::StrContains(reason("locked"), "Permission denied")) << reason("locked");
  }

  // --failed lists exactly the failures, each with its reason.
  const CliResult failed = Isodex({"parts", "--db", db, "--failed"});
  ASSERT_EQ(failed.exit_code, 0) << failed.err;
  EXPECT_TRUE(absl::StrContains(failed.out, absl::StrCat(8 - good, " parts (0 indexed, ", 8 - good, " failed)")))
      << failed.out;
  EXPECT_FALSE(absl::StrContains(failed.out, "good1")) << failed.out;
  EXPECT_TRUE(absl::StrContains(failed.out, "not a regular file")) << failed.out;
  // A failed part shows its reason; its JSON does not exist.
  const CliResult show = Isodex({"show", "fifo", "--db", db});
  EXPECT_EQ(show.exit_code, 0) << show.err;
  EXPECT_TRUE(absl::StrContains(show.out, "error: ")) << show.out;
  EXPECT_EQ(Isodex({"show", "fifo", "--db", db, "--json"}).exit_code, 1);
}

// The same part as .brep and as .step (issue 14 item 6): one part id, two
// files. The batch stores the id as failed naming both and goes on; with
// the extension in the id both are indexed.
TEST_F(IndexCliTest, TwoFilesOfOnePartIdAreACollisionAndTheBatchGoesOn) {
  const std::string in = dir_ + "/vault";
  fs::create_directories(in);
  fs::copy_file(models() + "/solids/box.brep", in + "/bracket.brep");
  fs::copy_file("/usr/share/opencascade/data/step/screw.step", in + "/bracket.step");
  fs::copy_file(models() + "/torus.brep", in + "/ring.brep");

  const std::string db = dir_ + "/collide.db";
  const std::vector<std::string> index = Concat({"index", in, "--db", db}, FastSampling());
  const CliResult r = Isodex(index);
  ASSERT_EQ(r.exit_code, 0) << Describe(index, r);
  EXPECT_TRUE(absl::StrContains(r.out, "indexed 1, skipped 0, failed 1")) << r.out;
  const CliResult show = Isodex({"show", "bracket", "--db", db});
  ASSERT_EQ(show.exit_code, 0) << show.err;
  EXPECT_TRUE(absl::StrContains(show.out, in + "/bracket.brep")) << show.out;
  EXPECT_TRUE(absl::StrContains(show.out, in + "/bracket.step")) << show.out;
  EXPECT_TRUE(absl::StrContains(show.out, "relative-path-with-extension")) << show.out;

  const std::string db2 = dir_ + "/apart.db";
  const std::vector<std::string> apart =
      Concat({"index", in, "--db", db2, "--part-id", "relative-path-with-extension"}, FastSampling());
  const CliResult r2 = Isodex(apart);
  ASSERT_EQ(r2.exit_code, 0) << Describe(apart, r2);
  EXPECT_TRUE(absl::StrContains(r2.out, "indexed 3, skipped 0, failed 0")) << r2.out;
  for (const char* id : {"bracket.brep", "bracket.step", "ring.brep"})
    EXPECT_EQ(Isodex({"show", id, "--db", db2}).exit_code, 0) << id;
}

TEST_F(IndexCliTest, AModelPastItsTimeOrMemoryLimitFailsAndTheBatchGoesOn) {
  // At a 1 mm spacing the big cube has a net of 2 million points (seconds
  // of sampling, hundreds of MB); the small one has 54.
  const std::string in = dir_ + "/sizes";
  fs::create_directories(in);
  ASSERT_TRUE(BRepTools::Write(shapes::Box(600, 600, 600), (in + "/huge.brep").c_str()));
  ASSERT_TRUE(BRepTools::Write(shapes::Box(3, 3, 3), (in + "/small.brep").c_str()));
  const std::vector<std::string> common = {"index", in, "--spacing", "1", "--pairing-samples", "100"};
  const std::vector<std::string> slow =
      Concat(common, {"--db", dir_ + "/time.db", "--timeout-per-model", "1.5"});
  const CliResult r = Isodex(slow);
  ASSERT_EQ(r.exit_code, 0) << Describe(slow, r);
  EXPECT_TRUE(absl::StrContains(r.out, "huge: timed out after 1.5 s")) << r.out;
  EXPECT_TRUE(absl::StrContains(r.out, "indexed 1, skipped 0, failed 1")) << r.out;

  const std::vector<std::string> big = Concat(common, {"--db", dir_ + "/memory.db", "--max-memory-mb", "400"});
  const CliResult m = Isodex(big);
  ASSERT_EQ(m.exit_code, 0) << Describe(big, m);
  EXPECT_TRUE(absl::StrContains(m.out, "huge: out of memory (limit 400 MB)")) << m.out;
  EXPECT_TRUE(absl::StrContains(m.out, "indexed 1, skipped 0, failed 1")) << m.out;
}

TEST_F(IndexCliTest, ManifestGivesPartIdsAndAMissingFileFails) {
  const std::string plm = dir_ + "/plm";
  fs::create_directories(plm);
  fs::copy_file(models() + "/solids/tile.brep", plm + "/tile v2.brep");
  WriteFile(plm + "/export.csv",
            "Part_ID,Description,File_Path\n"
            "P-100,\"tile, second revision\",tile v2.brep\n"
            "P-200,a cone,\"" + models() + "/solids/cone.brep\"\n"
            "P-300,lost,gone/missing.step\n");
  const std::string db = dir_ + "/parts.db";
  const std::vector<std::string> index =
      Concat({"index", "--db", db, "--part-id", plm + "/export.csv"}, FastSampling());
  const CliResult r = Isodex(index);
  ASSERT_EQ(r.exit_code, 0) << Describe(index, r);
  const CliResult parts = Isodex({"parts", "--db", db, "--json"});
  ASSERT_EQ(parts.exit_code, 0) << parts.err;
  const nlohmann::json j = nlohmann::json::parse(parts.out)["parts"];
  ASSERT_EQ(j.size(), 3u) << parts.out;
  EXPECT_EQ(j[0]["part_id"], "P-100");
  EXPECT_EQ(j[0]["status"], "indexed");
  EXPECT_EQ(j[0]["source_path"], plm + "/tile v2.brep");
  EXPECT_EQ(j[1]["part_id"], "P-200");
  EXPECT_EQ(j[1]["status"], "indexed");
  EXPECT_EQ(j[2]["status"], "failed");
  EXPECT_TRUE(absl::StrContains(j[2]["error"].get<std::string>(), "gone/missing.step: No such file"))
      << j[2];
  // A manifest and PATHs together is a usage error; so is an unknown mode.
  EXPECT_EQ(Isodex({"index", models(), "--db", db, "--part-id", plm + "/export.csv"}).exit_code, 2);
  EXPECT_EQ(Isodex({"index", models(), "--db", db, "--part-id", "uuid"}).exit_code, 2);
  EXPECT_EQ(Isodex({"index", models()}).exit_code, 2);  // no --db
}

TEST_F(IndexCliTest, RmRemovesPartsAndUnknownIdsFail) {
  const std::string db = dir_ + "/parts.db";
  const CliResult r = Isodex(
      Concat({"index", models() + "/solids", "--db", db, "--part-id", "stem"}, FastSampling()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const CliResult rm = Isodex({"rm", "box", "cone", "--db", db});
  EXPECT_EQ(rm.exit_code, 0) << rm.err;
  EXPECT_EQ(rm.out, "removed box\nremoved cone\n");
  const CliResult parts = Isodex({"parts", "--db", db});
  EXPECT_TRUE(absl::StrContains(parts.out, "2 parts (2 indexed, 0 failed)")) << parts.out;
  EXPECT_FALSE(absl::StrContains(parts.out, "box")) << parts.out;
  const CliResult again = Isodex({"rm", "box", "--db", db});
  EXPECT_EQ(again.exit_code, 1);
  EXPECT_TRUE(absl::StrContains(again.err, "box")) << again.err;
  EXPECT_EQ(Isodex({"show", "box", "--db", db}).exit_code, 1);
  EXPECT_EQ(Isodex({"parts", "--db", dir_ + "/none.db"}).exit_code, 1);
  // The removed part comes back on the next run; the others are skipped.
  const CliResult rerun = Isodex(
      Concat({"index", models() + "/solids", "--db", db, "--part-id", "stem"}, FastSampling()));
  EXPECT_TRUE(absl::StrContains(rerun.out, "indexed 2, skipped 2, failed 0")) << rerun.out;
}

TEST_F(IndexCliTest, KilledAtRandomMomentsTheStoreStaysSoundAndARerunFinishes) {
  // Six of the quickest models, sampled coarsely: each kill costs little.
  const std::string in = dir_ + "/models";
  fs::create_directories(in);
  for (const char* m : {"plate-with-hole.brep", "torus.brep", "solids/box.brep", "solids/cylinder.brep",
                        "solids/cone.brep", "solids/tile.brep"})
    fs::copy_file(models() + "/" + m, in + "/" + fs::path(m).filename().string());
  constexpr int kModels = 6;
  const std::vector<std::string> options = {"-j", "2", "--target-points", "250", "--pairing-samples", "80"};

  // The uninterrupted run, how long it takes, and how long starting takes.
  fs::create_directories(dir_ + "/none");
  auto t0 = Clock::now();
  ASSERT_EQ(Isodex({"index", dir_ + "/none", "--db", dir_ + "/empty.db"}).exit_code, 0);
  const double start_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  const std::string reference_db = dir_ + "/reference.db";
  t0 = Clock::now();
  const CliResult ref = Isodex(Concat({"index", in, "--db", reference_db}, options));
  const double run_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  ASSERT_EQ(ref.exit_code, 0) << ref.err;
  const std::map<std::string, std::string> reference = StoredParts(reference_db);
  ASSERT_EQ(reference.size(), static_cast<size_t>(kModels));

  const std::string db = dir_ + "/crash.db";
  const std::vector<std::string> index = Concat({"index", in, "--db", db}, options);
  std::mt19937 rng(20240501);
  size_t stored = 0;  // parts in the crash database
  int kills = 0, completed_rounds = 0, attempts = 0;
  auto check_sound = [&](const std::string& when) {
    stored = 0;
    if (!fs::exists(db)) return;  // killed before it created the file
    SqliteStoreOptions open;
    open.create = false;
    auto store = SqliteStore::Open(db, open);
    ASSERT_TRUE(store.ok()) << when << ": " << store.status();
    const absl::Status integrity = (*store)->CheckIntegrity();
    ASSERT_TRUE(integrity.ok()) << when << ": " << integrity;
    store->reset();
    // Every stored part is complete: exactly what the uninterrupted run stored.
    const std::map<std::string, std::string> parts = StoredParts(db);
    for (const auto& [id, bytes] : parts) {
      ASSERT_TRUE(reference.count(id)) << when << ": unexpected part " << id;
      ASSERT_EQ(bytes, reference.at(id)) << when << ": part " << id << " differs";
    }
    stored = parts.size();
  };
  while (kills < 24 && ++attempts < 200) {
    // A moment within the expected run time of what is left to do.
    const double expected_ms = start_ms + (run_ms - start_ms) * (kModels - stored) / kModels;
    const double moment_ms = std::uniform_real_distribution<double>(0.0, 1.05 * expected_ms)(rng);
    const Process p = Spawn(index, absl::StrCat(dir_, "/crash", attempts));
    // Waiting until the kill moment is the test's subject; the run may end
    // first.
    int code = WaitForExit(p.pid, std::chrono::duration<double, std::milli>(moment_ms));
    bool killed = false;
    if (code == isodex::testing::kStillRunning) {
      ::kill(p.pid, SIGKILL);
      code = WaitForExit(p.pid, std::chrono::seconds(60));
      // Otherwise it ended on its own just before the kill.
      killed = code == 128 + SIGKILL;
    }
    if (killed) {
      ++kills;
      // Its workers die with it.
      ASSERT_TRUE(WaitUntil([&] { return ProcessesMentioning(db) == 0; }, std::chrono::seconds(10)))
          << "workers outlived the killed indexer";
      check_sound(absl::StrCat("after kill ", kills, " at ", moment_ms, " ms"));
    } else {
      // It finished before the kill: the job is complete. Start over.
      ASSERT_EQ(code, 0) << ReadAll(p.err_path);
      ASSERT_EQ(StoredParts(db), reference) << "a completed run differs from the reference";
      ++completed_rounds;
      for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(db + suffix);
      stored = 0;
    }
  }
  ASSERT_GE(kills, 24);
  std::cout << "[crash test] " << kills << " kills, " << completed_rounds
            << " runs completed in between; uninterrupted run " << run_ms << " ms, start "
            << start_ms << " ms\n";

  // The final rerun does only what is missing and ends equal to the reference.
  const CliResult last = Isodex(index);
  ASSERT_EQ(last.exit_code, 0) << last.err;
  EXPECT_TRUE(absl::StrContains(last.out, absl::StrCat("indexed ", kModels - stored, ", skipped ",
                                                       stored, ", failed 0")))
      << last.out;
  EXPECT_EQ(StoredParts(db), reference);
}

TEST_F(IndexCliTest, ReadersWorkWhileAnIndexerWrites) {
  const std::string db = dir_ + "/parts.db";
  // Denser sampling so that the batch lasts a few seconds.
  const std::vector<std::string> index = {"index", models(), "--db", db, "-j", "1",
                                          "--target-points", "1500", "--pairing-samples", "300"};
  const Process writer = Spawn(index, dir_ + "/writer");
  // Wait for the first stored part; the writer ending first is a failure.
  bool writer_ended = false;
  const bool stored_one = WaitUntil(
      [&] {
        if (absl::StrContains(ReadAll(writer.err_path), "[1/8]")) return true;
        writer_ended = ::waitpid(writer.pid, nullptr, WNOHANG) != 0;
        return writer_ended;
      },
      std::chrono::minutes(5), std::chrono::milliseconds(20));
  if (!stored_one) {
    ::kill(writer.pid, SIGKILL);
    WaitForExit(writer.pid, std::chrono::seconds(10));
  }
  ASSERT_TRUE(stored_one && !writer_ended) << "no part stored: " << ReadAll(writer.err_path);
  int reads_during_writes = 0;
  int status = 0;
  while (::waitpid(writer.pid, &status, WNOHANG) == 0) {
    const CliResult parts = Isodex({"parts", "--db", db, "--json"});
    ASSERT_EQ(parts.exit_code, 0) << parts.err;
    const nlohmann::json listed = nlohmann::json::parse(parts.out)["parts"];
    ASSERT_FALSE(listed.empty());
    const std::string id = listed.back()["part_id"];
    const CliResult show = Isodex({"show", id, "--db", db, "--json"});
    ASSERT_EQ(show.exit_code, 0) << show.err;
    EXPECT_EQ(nlohmann::json::parse(show.out)["schema"], "isodex.detect/1");
    ++reads_during_writes;
  }
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << ReadAll(writer.err_path);
  EXPECT_GE(reads_during_writes, 2);
  std::cout << "[readers] " << reads_during_writes << " listings and shows while indexing\n";
}

}  // namespace
}  // namespace isodex

// The indexer: SHA-256 against the FIPS vectors, file discovery and part
// ids, CSV manifests, the worker wire format, worker isolation (crash,
// hang, memory, exit), the batch's skip rule and failure recording, and
// the progress texts. Workers run injected work functions, so crashes and
// hangs are exact; the real detection work has one test on a small shape.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <BRepTools.hxx>

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <thread>

#include "absl/strings/match.h"
#include "eval/models/shapes.h"
#include "indexer/indexer.h"
#include "indexer/model_files.h"
#include "indexer/detect_file.h"
#include "indexer/model_work.h"
#include "indexer/progress.h"
#include "indexer/record_wire.h"
#include "indexer/sha256.h"
#include "indexer/worker_process.h"
#include "storage/sqlite_store.h"
#include "tests/util/files.h"
#include "tests/util/storage_fixtures.h"

namespace isodex {
namespace {

namespace fs = std::filesystem;
using ::isodex::testing::MakeRecord;
using ::isodex::testing::Shape;
using ::isodex::testing::TempDir;
using ::isodex::testing::WriteFile;

constexpr char kVersion[] = "test-detector-1";

// ---------------------------------------------------------------- SHA-256

TEST(Sha256Test, FipsVectors) {
  EXPECT_EQ(Sha256Hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(Sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(Sha256Hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(Sha256Hex("abcdefghbcdefghicdefghijdefghijkefghijklfghijklmghijklmnhijklmnoijklmnopjklmnopqklm"
                      "nopqrlmnopqrsmnopqrstnopqrstu"),
            "cf5b16a778af8380036ce59e7b0492370b249b11e8f07a51afac45037afee9d1");
  EXPECT_EQ(Sha256Hex(std::string(1000000, 'a')),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(Sha256Test, IncrementalEqualsOneShotAtEverySplit) {
  std::string text;
  for (int i = 0; i < 200; ++i) text.push_back(static_cast<char>(i * 37 + 11));
  for (size_t len : {0, 1, 55, 56, 63, 64, 65, 119, 120, 128, 200}) {
    const std::string part = text.substr(0, len);
    const std::string expected = Sha256Hex(part);
    for (size_t split = 0; split <= len; ++split) {
      Sha256 h;
      h.Update(part.substr(0, split));
      h.Update(part.substr(split));
      ASSERT_EQ(h.Hex(), expected) << "length " << len << " split " << split;
    }
  }
}

TEST(Sha256Test, FilesAndTheirErrors) {
  TempDir dir;
  const std::string content(3 << 20, 'x');  // larger than the read buffer
  WriteFile(dir / "a.bin", content);
  absl::StatusOr<std::string> h = Sha256OfFile(dir / "a.bin");
  ASSERT_TRUE(h.ok()) << h.status();
  EXPECT_EQ(*h, Sha256Hex(content));
  EXPECT_TRUE(absl::IsNotFound(Sha256OfFile(dir / "missing").status()));
  EXPECT_TRUE(absl::IsInvalidArgument(Sha256OfFile(dir.path()).status()));
  ASSERT_EQ(::mkfifo((dir / "fifo").c_str(), 0600), 0);
  const absl::Status fifo = Sha256OfFile(dir / "fifo").status();  // must not block
  EXPECT_TRUE(absl::IsInvalidArgument(fifo)) << fifo;
  EXPECT_TRUE(absl::StrContains(fifo.message(), "not a regular file")) << fifo;
}

// ------------------------------------------------------- files, part ids

std::vector<std::string> Ids(const std::vector<ModelJob>& jobs) {
  std::vector<std::string> out;
  for (const ModelJob& j : jobs) out.push_back(j.part_id);
  return out;
}

TEST(ModelFilesTest, RecognisesModelExtensionsInAnyCase) {
  for (const char* name : {"a.step", "a.STP", "b.iges", "b.IGS", "c.brep", "c.Brp", "x.y.step"})
    EXPECT_TRUE(IsModelFileName(name)) << name;
  for (const char* name : {"a.stl", "step", ".step", "a.step.bak", "a", "a.txt"})
    EXPECT_FALSE(IsModelFileName(name)) << name;
}

TEST(ModelFilesTest, WalksRecursivelyWithRelativePathAndStemIds) {
  TempDir dir;
  const std::string root = dir / "root";
  WriteFile(root + "/top.step", "x");
  WriteFile(root + "/sub/b.BREP", "x");
  WriteFile(root + "/sub/notes.txt", "x");
  WriteFile(root + "/sub/deeper/c.igs", "x");
  WriteFile(dir / "elsewhere/linked.stp", "x");
  fs::create_directory_symlink(dir / "elsewhere", root + "/dirlink");  // not followed
  fs::create_symlink(dir / "nothing.step", root + "/dangling.step");   // listed

  absl::StatusOr<std::vector<ModelJob>> rel = FindModelFiles({root}, PartIdMode::kRelativePath);
  ASSERT_TRUE(rel.ok()) << rel.status();
  EXPECT_EQ(Ids(*rel), (std::vector<std::string>{"dangling", "sub/b", "sub/deeper/c", "top"}));
  EXPECT_EQ((*rel)[2].path, fs::path(root + "/sub/deeper/c.igs").lexically_normal().string());

  absl::StatusOr<std::vector<ModelJob>> stem = FindModelFiles({root}, PartIdMode::kStem);
  ASSERT_TRUE(stem.ok()) << stem.status();
  EXPECT_EQ(Ids(*stem), (std::vector<std::string>{"b", "c", "dangling", "top"}));

  // A root with a trailing slash or "..": same ids, normal absolute paths.
  absl::StatusOr<std::vector<ModelJob>> again =
      FindModelFiles({root + "/sub/../"}, PartIdMode::kRelativePath);
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_EQ(Ids(*again), Ids(*rel));
  for (size_t i = 0; i < rel->size(); ++i) EXPECT_EQ((*again)[i].path, (*rel)[i].path);

  // A file given as a root gets its stem.
  absl::StatusOr<std::vector<ModelJob>> file =
      FindModelFiles({root + "/sub/b.BREP"}, PartIdMode::kRelativePath);
  ASSERT_TRUE(file.ok()) << file.status();
  EXPECT_EQ(Ids(*file), (std::vector<std::string>{"b"}));
}

TEST(ModelFilesTest, CollidingIdsMakeOneJobNamingEveryFile) {
  TempDir dir;
  WriteFile(dir / "r/a.step", "x");
  WriteFile(dir / "r/a.brep", "x");
  WriteFile(dir / "r/c.igs", "x");
  WriteFile(dir / "s/x/b.step", "x");
  WriteFile(dir / "s/y/b.step", "x");
  absl::StatusOr<std::vector<ModelJob>> rel = FindModelFiles({dir / "r"}, PartIdMode::kRelativePath);
  ASSERT_TRUE(rel.ok()) << rel.status();
  ASSERT_EQ(Ids(*rel), (std::vector<std::string>{"a", "c"}));
  EXPECT_EQ((*rel)[0].path, dir / "r/a.brep");
  EXPECT_EQ((*rel)[0].also_given_by, (std::vector<std::string>{dir / "r/a.step"}));
  EXPECT_TRUE((*rel)[1].also_given_by.empty());
  absl::StatusOr<std::vector<ModelJob>> stem = FindModelFiles({dir / "s"}, PartIdMode::kStem);
  ASSERT_TRUE(stem.ok()) << stem.status();
  ASSERT_EQ(stem->size(), 1u);
  EXPECT_EQ((*stem)[0].path, dir / "s/x/b.step");
  EXPECT_EQ((*stem)[0].also_given_by, (std::vector<std::string>{dir / "s/y/b.step"}));
  // Ids with the extension keep the two files apart.
  absl::StatusOr<std::vector<ModelJob>> ext =
      FindModelFiles({dir / "r"}, PartIdMode::kRelativePathWithExtension);
  ASSERT_TRUE(ext.ok()) << ext.status();
  EXPECT_EQ(Ids(*ext), (std::vector<std::string>{"a.brep", "a.step", "c.igs"}));
  for (const ModelJob& j : *ext) EXPECT_TRUE(j.also_given_by.empty()) << j.part_id;
  absl::StatusOr<std::vector<ModelJob>> one =
      FindModelFiles({dir / "s/x/b.step"}, PartIdMode::kRelativePathWithExtension);
  ASSERT_TRUE(one.ok()) << one.status();
  EXPECT_EQ(Ids(*one), (std::vector<std::string>{"b.step"}));
  EXPECT_TRUE(FindModelFiles({dir / "s"}, PartIdMode::kRelativePath).ok());
  EXPECT_TRUE(absl::IsNotFound(FindModelFiles({dir / "nope"}, PartIdMode::kStem).status()));
  WriteFile(dir / "notes.txt", "x");
  EXPECT_TRUE(absl::IsInvalidArgument(FindModelFiles({dir / "notes.txt"}, PartIdMode::kStem).status()));
}

// --------------------------------------------------------------- manifest

TEST(ManifestTest, HeaderQuotesCrlfBomAndRelativePaths) {
  const std::string text =
      "\xEF\xBB\xBF"
      "Revision,FILE_PATH,Part_ID\r\n"
      "A,models/a.step,P-100\r\n"
      "\r\n"
      "B, \"/abs/with, comma.stp\" ,\"P \"\"quoted\"\"\"\r\n"
      "C,\"multi\nline.igs\",P-300\n";
  absl::StatusOr<std::vector<ModelJob>> jobs = ParseManifest(text, "/data/plm", "m.csv");
  ASSERT_TRUE(jobs.ok()) << jobs.status();
  ASSERT_EQ(jobs->size(), 3u);
  EXPECT_EQ((*jobs)[0].part_id, "P \"quoted\"");
  EXPECT_EQ((*jobs)[0].path, "/abs/with, comma.stp");
  EXPECT_EQ((*jobs)[1].part_id, "P-100");
  EXPECT_EQ((*jobs)[1].path, "/data/plm/models/a.step");
  EXPECT_EQ((*jobs)[2].part_id, "P-300");
  EXPECT_EQ((*jobs)[2].path, "/data/plm/multi\nline.igs");
}

TEST(ManifestTest, WithoutHeaderTheFirstTwoColumnsAreIdAndPath) {
  absl::StatusOr<std::vector<ModelJob>> jobs =
      ParseManifest("b,../x/b.brep\na , a.step \n", "/m/dir", "m.csv");
  ASSERT_TRUE(jobs.ok()) << jobs.status();
  ASSERT_EQ(jobs->size(), 2u);
  EXPECT_EQ((*jobs)[0].part_id, "a");
  EXPECT_EQ((*jobs)[0].path, "/m/dir/a.step");
  EXPECT_EQ((*jobs)[1].path, "/m/x/b.brep");
  absl::StatusOr<std::vector<ModelJob>> empty = ParseManifest("\n\n", "/m", "m.csv");
  ASSERT_TRUE(empty.ok());
  EXPECT_TRUE(empty->empty());
}

TEST(ManifestTest, ErrorsNameTheLine) {
  struct Case {
    std::string text, expected;
  };
  for (const Case& c : std::vector<Case>{
           {"part_id,file_path\na,a.step\nb\n", "m.csv:3"},
           {"a,a.step\n,b.step\n", "m.csv:2: empty part_id"},
           {"a,\"a.step\nb,b.step\n", "m.csv:1: unterminated"},
           {"a,\"a\"x.step\n", "text after a closing quote"},
       }) {
    const absl::Status s = ParseManifest(c.text, "/m", "m.csv").status();
    EXPECT_TRUE(absl::IsInvalidArgument(s)) << c.text;
    EXPECT_TRUE(absl::StrContains(s.message(), c.expected)) << s << " for " << c.text;
  }
  EXPECT_TRUE(absl::IsNotFound(ReadManifest("/no/such/manifest.csv").status()));
}

TEST(ManifestTest, AnIdOnTwoRowsWithOtherFilesIsACollision) {
  absl::StatusOr<std::vector<ModelJob>> jobs =
      ParseManifest("a,a.step\nb,b.step\na,c.step\nb,b.step\n", "/m", "m.csv");
  ASSERT_TRUE(jobs.ok()) << jobs.status();
  ASSERT_EQ(jobs->size(), 2u);
  EXPECT_EQ((*jobs)[0].part_id, "a");
  EXPECT_EQ((*jobs)[0].path, "/m/a.step");
  EXPECT_EQ((*jobs)[0].also_given_by, (std::vector<std::string>{"/m/c.step"}));
  EXPECT_TRUE((*jobs)[1].also_given_by.empty());  // the same row twice counts once
}

TEST(ManifestTest, ReadsAFileAndResolvesAgainstItsFolder) {
  TempDir dir;
  WriteFile(dir / "plm/export.csv", "part_id,file_path\nq,cad/q.step\n");
  absl::StatusOr<std::vector<ModelJob>> jobs = ReadManifest(dir / "plm/export.csv");
  ASSERT_TRUE(jobs.ok()) << jobs.status();
  ASSERT_EQ(jobs->size(), 1u);
  EXPECT_EQ((*jobs)[0].path, dir / "plm/cad/q.step");
}

// ------------------------------------------------------------ wire format

TEST(RecordWireTest, RoundTripsEveryField) {
  const PartRecord r = MakeRecord("part/7", 7, Shape(5, 13, 3));
  const std::string bytes = EncodeRecordWire(r);
  absl::StatusOr<PartRecord> back = DecodeRecordWire(bytes);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(EncodeRecordWire(*back), bytes);
  EXPECT_EQ(back->part_id, r.part_id);
  EXPECT_EQ(back->model.faces.size(), 5u);
  EXPECT_EQ(back->model.faces[3].bbox.max, r.model.faces[3].bbox.max);
  EXPECT_EQ(back->detection.symmetries[2].transform.rotation, r.detection.symmetries[2].transform.rotation);
  EXPECT_EQ(back->detection.seed, r.detection.seed);
  EXPECT_EQ(back->detection.groups[0].members, r.detection.groups[0].members);
  ASSERT_EQ(back->detection.groups.size(), 3u);
  EXPECT_FALSE(r.detection.groups[2].faces.empty());
  EXPECT_EQ(back->detection.groups[2].faces, r.detection.groups[2].faces);
  EXPECT_EQ(back->detection.groups[2].coverage, r.detection.groups[2].coverage);
  ASSERT_EQ(back->signatures.size(), r.signatures.size());
  EXPECT_EQ(back->signatures[1].points[4].position, r.signatures[1].points[4].position);
  EXPECT_EQ(back->signatures[1].points[3].umbilic, r.signatures[1].points[3].umbilic);
  EXPECT_EQ(back->descriptors.per_face, r.descriptors.per_face);
  // An empty box (infinite bounds) survives too.
  PartRecord empty;
  absl::StatusOr<PartRecord> e = DecodeRecordWire(EncodeRecordWire(empty));
  ASSERT_TRUE(e.ok()) << e.status();
  EXPECT_TRUE(e->model.bbox.IsEmpty());
}

TEST(RecordWireTest, EveryTruncationAndTrailingBytesAreDataLoss) {
  const std::string bytes = EncodeRecordWire(MakeRecord("p", 3, Shape(2, 3, 1, 2, 2)));
  for (size_t n = 0; n < bytes.size(); ++n)
    ASSERT_TRUE(absl::IsDataLoss(DecodeRecordWire(std::string_view(bytes).substr(0, n)).status()))
        << "length " << n;
  EXPECT_TRUE(absl::IsDataLoss(DecodeRecordWire(bytes + "x").status()));
  // A count far beyond the bytes left is refused before allocating.
  std::string huge = bytes;
  const uint64_t count = ~uint64_t{0} >> 4;
  std::memcpy(huge.data(), &count, sizeof(count));
  EXPECT_TRUE(absl::IsDataLoss(DecodeRecordWire(huge).status()));
}

// A subverted worker can send any record: its references are checked as a
// stored record's are (issue 15 item 9).
TEST(RecordWireTest, RecordsOutOfRangeAreDataLoss) {
  PartRecord r = MakeRecord("p", 3, Shape(4, 3, 2));
  r.detection.symmetries[1].patch_b.faces.push_back(4);  // faces 0..3
  absl::Status s = DecodeRecordWire(EncodeRecordWire(r)).status();
  EXPECT_TRUE(absl::IsDataLoss(s)) << s;
  EXPECT_NE(s.message().find("patch face 4"), absl::string_view::npos) << s;
  r = MakeRecord("p", 3, Shape(4, 3, 2));
  r.signatures.back().face = -2;
  EXPECT_TRUE(absl::IsDataLoss(DecodeRecordWire(EncodeRecordWire(r)).status()));
  r = MakeRecord("p", 3, Shape(4, 3, 2));
  r.detection.validation_truncated = true;  // carried, though not stored
  absl::StatusOr<PartRecord> back = DecodeRecordWire(EncodeRecordWire(r));
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_TRUE(back->detection.validation_truncated);
}

// ------------------------------------------------------- worker processes

// Runs one work function in a worker and returns its result.
WorkerResult RunOne(ModelWork work, WorkerLimits limits = {}, const std::string& path = "m") {
  WorkerProcesses workers(std::move(work), limits);
  EXPECT_TRUE(workers.Start(42, path).ok());
  std::vector<WorkerResult> done;
  while (done.empty()) done = workers.Wait(1000);
  EXPECT_EQ(done.size(), 1u);
  EXPECT_EQ(workers.running(), 0);
  return std::move(done.front());
}

TEST(WorkerProcessTest, ReturnsTheRecordAndTheErrorOfTheWork) {
  const PartRecord big = MakeRecord("big", 1, Shape(20, 5000, 2));  // ~4.5 MB, > a pipe buffer
  WorkerResult ok = RunOne([&](const std::string& path) -> absl::StatusOr<PartRecord> {
    PartRecord r = big;
    r.source_path = path;
    return r;
  }, {}, "the/path");
  EXPECT_EQ(ok.ticket, 42);
  ASSERT_TRUE(ok.record.ok()) << ok.record.status();
  EXPECT_EQ(ok.record->source_path, "the/path");
  PartRecord expected = big;
  expected.source_path = "the/path";
  EXPECT_EQ(EncodeRecordWire(*ok.record), EncodeRecordWire(expected));

  WorkerResult err = RunOne([](const std::string&) -> absl::StatusOr<PartRecord> {
    return absl::NotFoundError("m.step: no faces");
  });
  EXPECT_TRUE(absl::IsNotFound(err.record.status()));
  EXPECT_EQ(err.record.status().message(), "m.step: no faces");
}

TEST(WorkerProcessTest, CrashesBecomeReasonsWithTheLastStderrLine) {
  WorkerResult segv = RunOne([](const std::string&) -> absl::StatusOr<PartRecord> {
    std::raise(SIGSEGV);
    return PartRecord();
  });
  ASSERT_FALSE(segv.record.ok());
  EXPECT_EQ(segv.record.status().message(), "crashed (signal 11: SIGSEGV)");

  WorkerResult abort = RunOne([](const std::string&) -> absl::StatusOr<PartRecord> {
    std::fprintf(stderr, "first line\nStandard_Failure: the kernel gave up\n\n");
    std::fflush(stderr);
    std::abort();
  });
  ASSERT_FALSE(abort.record.ok());
  EXPECT_EQ(abort.record.status().message(),
            "crashed (signal 6: SIGABRT): Standard_Failure: the kernel gave up");

  WorkerResult exit7 = RunOne([](const std::string&) -> absl::StatusOr<PartRecord> { ::_exit(7); });
  ASSERT_FALSE(exit7.record.ok());
  EXPECT_EQ(exit7.record.status().message(), "worker exited with code 7");

  WorkerResult thrown = RunOne([](const std::string&) -> absl::StatusOr<PartRecord> {
    throw std::runtime_error("surprise");
  });
  ASSERT_FALSE(thrown.record.ok());
  EXPECT_EQ(thrown.record.status().message(), "uncaught exception: surprise");
}

TEST(WorkerProcessTest, HangIsKilledAtTheTimeout) {
  WorkerLimits limits;
  limits.timeout_s = 0.3;
  WorkerResult hang = RunOne([](const std::string&) -> absl::StatusOr<PartRecord> {
    while (true) ::pause();
  }, limits);
  ASSERT_FALSE(hang.record.ok());
  EXPECT_TRUE(absl::IsDeadlineExceeded(hang.record.status()));
  EXPECT_EQ(hang.record.status().message(), "timed out after 0.3 s");
  EXPECT_GE(hang.wall_ms, 300.0);
}

TEST(WorkerProcessTest, MemoryBeyondTheLimitIsOutOfMemory) {
  WorkerLimits limits;
  limits.max_memory_mb = 1024;
  WorkerResult big = RunOne([](const std::string&) -> absl::StatusOr<PartRecord> {
    std::vector<char> block(size_t{4} << 30, 1);  // 4 GiB
    PartRecord r;
    r.error = std::string(1, block[12345]);
    return r;
  }, limits);
  ASSERT_FALSE(big.record.ok());
  EXPECT_TRUE(absl::IsResourceExhausted(big.record.status()));
  EXPECT_EQ(big.record.status().message(), "out of memory (limit 1024 MB)");
  // Within the limit the same work succeeds.
  WorkerResult small = RunOne([](const std::string&) -> absl::StatusOr<PartRecord> {
    std::vector<char> block(size_t{64} << 20, 1);
    PartRecord r;
    r.error = std::to_string(block.size());
    return r;
  }, limits);
  ASSERT_TRUE(small.record.ok()) << small.record.status();
  EXPECT_EQ(small.record->error, std::to_string(size_t{64} << 20));
}

TEST(WorkerProcessTest, RunsSeveralAtOnceAndKillsTheRestOnDestruction) {
  WorkerProcesses workers([](const std::string& path) -> absl::StatusOr<PartRecord> {
    if (path == "slow") while (true) ::pause();
    PartRecord r;
    r.part_id = path;
    return r;
  }, WorkerLimits{});
  for (int i = 0; i < 4; ++i) ASSERT_TRUE(workers.Start(i, std::to_string(i)).ok());
  ASSERT_TRUE(workers.Start(99, "slow").ok());
  EXPECT_EQ(workers.running(), 5);
  std::set<int64_t> tickets;
  for (int rounds = 0; tickets.size() < 4 && rounds < 100; ++rounds)
    for (WorkerResult& r : workers.Wait(100)) {
      ASSERT_TRUE(r.record.ok());
      EXPECT_EQ(r.record->part_id, std::to_string(r.ticket));
      tickets.insert(r.ticket);
    }
  EXPECT_EQ(tickets, (std::set<int64_t>{0, 1, 2, 3}));
  EXPECT_EQ(workers.running(), 1);
  EXPECT_TRUE(workers.Wait(50).empty());  // the slow one is still running
}

// The child's limits as the work sees them (issue 15): CPU time behind
// the wall-clock timeout, no file written, few descriptors, no process or
// thread started.
TEST(WorkerProcessTest, LimitsCpuFilesDescriptorsAndProcesses) {
  WorkerLimits limits;
  limits.timeout_s = 7.5;
  WorkerResult seen = RunOne([](const std::string&) -> absl::StatusOr<PartRecord> {
    PartRecord r;
    for (int resource : {RLIMIT_CPU, RLIMIT_FSIZE, RLIMIT_NOFILE, RLIMIT_NPROC}) {
      rlimit l{};
      ::getrlimit(resource, &l);
      r.error += std::to_string(l.rlim_cur == RLIM_INFINITY ? -1 : static_cast<long>(l.rlim_cur)) +
                 " ";
    }
    return r;
  }, limits);
  ASSERT_TRUE(seen.record.ok()) << seen.record.status();
  EXPECT_EQ(seen.record->error, "9 0 64 1 ");

  // A file written by the work is a crash, and nothing reaches the disk.
  const TempDir dir("worker-limits");
  const std::string file = dir / "written";
  WorkerResult wrote = RunOne([&](const std::string&) -> absl::StatusOr<PartRecord> {
    std::FILE* f = std::fopen(file.c_str(), "w");
    if (f != nullptr) {
      std::fputs("data", f);
      std::fflush(f);
    }
    return absl::InternalError("the write went through");
  });
  ASSERT_FALSE(wrote.record.ok());
  EXPECT_EQ(wrote.record.status().message(), "crashed (signal 25: SIGXFSZ)");
  EXPECT_EQ(::isodex::testing::ReadAll(file), "");

  // Descriptors beyond 64 are refused.
  WorkerResult opened = RunOne([](const std::string&) -> absl::StatusOr<PartRecord> {
    int n = 0;
    while (n < 1000 && ::open("/dev/null", O_RDONLY) >= 0) ++n;
    PartRecord r;
    r.error = std::to_string(n);
    return r;
  });
  ASSERT_TRUE(opened.record.ok()) << opened.record.status();
  EXPECT_LT(std::stoi(opened.record->error), 64);

  // Limits can be lifted.
  limits.timeout_s = 0;
  limits.max_file_bytes = -1;
  limits.max_open_files = 0;
  limits.max_processes = 0;
  WorkerResult lifted = RunOne([](const std::string&) -> absl::StatusOr<PartRecord> {
    rlimit l{};
    ::getrlimit(RLIMIT_FSIZE, &l);
    PartRecord r;
    r.error = l.rlim_cur == RLIM_INFINITY ? "none" : "limited";
    return r;
  }, limits);
  ASSERT_TRUE(lifted.record.ok()) << lifted.record.status();
  EXPECT_EQ(lifted.record->error, "none");
}

TEST(WorkerProcessTest, CancelKillsTheChildAtOnce) {
  WorkerProcesses workers([](const std::string&) -> absl::StatusOr<PartRecord> {
    while (true) ::pause();
  }, WorkerLimits{});
  ASSERT_TRUE(workers.Start(7, "hang").ok());
  EXPECT_FALSE(workers.Cancel(8));
  const auto start = std::chrono::steady_clock::now();
  EXPECT_TRUE(workers.Cancel(7));
  std::vector<WorkerResult> done;
  while (done.empty() && std::chrono::steady_clock::now() - start < std::chrono::seconds(10))
    done = workers.Wait(100);
  ASSERT_EQ(done.size(), 1u);
  EXPECT_TRUE(absl::IsCancelled(done[0].record.status())) << done[0].record.status();
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(1));
  EXPECT_EQ(workers.running(), 0);
  EXPECT_FALSE(workers.Cancel(7));
}

TEST(WorkerProcessTest, NamesSignals) {
  EXPECT_EQ(SignalName(SIGSEGV), "SIGSEGV");
  EXPECT_EQ(SignalName(SIGKILL), "SIGKILL");
  EXPECT_EQ(SignalName(SIGBUS), "SIGBUS");
}

// ------------------------------------------------------------------ batch

// Work that reads the file: "faces N" gives a record with N faces,
// "crash" crashes, "hang" hangs, "bad" returns a record out of range (the
// parent refuses its message, as the store would refuse the record),
// anything else fails with its text.
absl::StatusOr<PartRecord> FakeWork(const std::string& path) {
  std::ifstream in(path);
  std::string word;
  int faces = 0;
  in >> word >> faces;
  if (word == "crash") std::raise(SIGSEGV);
  if (word == "hang") while (true) ::pause();
  if (word == "bad") {
    PartRecord r = MakeRecord("x", 1, Shape(2, 1, 0, 0, 0));
    r.model.faces[1].index = 7;
    return r;
  }
  if (word != "faces") return absl::InvalidArgumentError(path + ": not a model: " + word);
  PartRecord r = MakeRecord("ignored", faces, Shape(faces, 3, faces % 3, 0, 0));
  r.model.path = path;
  return r;
}

class Recorder : public IndexObserver {
 public:
  void OnJob(const JobReport& report, const IndexProgress& progress) override {
    reports.push_back(report);
    last = progress;
  }
  std::map<std::string, JobReport> ByPart() const {
    std::map<std::string, JobReport> out;
    for (const JobReport& r : reports) out[r.part_id] = r;
    return out;
  }
  std::vector<JobReport> reports;
  IndexProgress last;
};

class BatchTest : public ::testing::Test {
 protected:
  void SetUp() override {
    WriteFile(dir_ / "m/a.step", "faces 3");
    WriteFile(dir_ / "m/b.step", "faces 5");
    WriteFile(dir_ / "m/sub/c.brep", "faces 4 and some more text");
    WriteFile(dir_ / "m/crash.step", "crash");
    WriteFile(dir_ / "m/text.igs", "hello");
    WriteFile(dir_ / "m/bad.step", "bad");
    auto store = SqliteStore::Open(dir_ / "parts.db");
    ASSERT_TRUE(store.ok()) << store.status();
    store_ = *std::move(store);
    options_.workers = 2;
    options_.detector_version = kVersion;
  }

  std::vector<ModelJob> Jobs() {
    auto jobs = FindModelFiles({dir_ / "m"}, PartIdMode::kRelativePath);
    EXPECT_TRUE(jobs.ok()) << jobs.status();
    return *jobs;
  }

  IndexSummary Index(Recorder* recorder = nullptr, std::vector<ModelJob> jobs = {}) {
    if (jobs.empty()) jobs = Jobs();
    absl::StatusOr<IndexSummary> s = IndexModels(jobs, *store_, FakeWork, options_, recorder);
    EXPECT_TRUE(s.ok()) << s.status();
    return s.ok() ? *s : IndexSummary();
  }

  TempDir dir_;
  std::unique_ptr<SqliteStore> store_;
  IndexOptions options_;
};

// The skip rule of the indexer and of the server's uploads, over every
// combination of its inputs: a stored result is current only for the same
// content and detector version, and a failed one only when failures are
// not retried.
TEST(StoredResultIsCurrentTest, EveryCombination) {
  struct Case {
    const char* name;
    bool same_sha, same_version;
    PartStatus status;
    bool retry_failed;
    bool current;
  };
  constexpr PartStatus kIndexed = PartStatus::kIndexed, kFailed = PartStatus::kFailed;
  const Case cases[] = {
      {"unchanged indexed", true, true, kIndexed, false, true},
      {"unchanged indexed, retrying failures", true, true, kIndexed, true, true},
      {"unchanged failed", true, true, kFailed, false, true},
      {"unchanged failed, retrying failures", true, true, kFailed, true, false},
      {"new detector, indexed", true, false, kIndexed, false, false},
      {"new detector, indexed, retrying failures", true, false, kIndexed, true, false},
      {"new detector, failed", true, false, kFailed, false, false},
      {"new detector, failed, retrying failures", true, false, kFailed, true, false},
      {"new content, indexed", false, true, kIndexed, false, false},
      {"new content, indexed, retrying failures", false, true, kIndexed, true, false},
      {"new content, failed", false, true, kFailed, false, false},
      {"new content, failed, retrying failures", false, true, kFailed, true, false},
      {"new content and detector, indexed", false, false, kIndexed, false, false},
      {"new content and detector, indexed, retrying failures", false, false, kIndexed, true, false},
      {"new content and detector, failed", false, false, kFailed, false, false},
      {"new content and detector, failed, retrying failures", false, false, kFailed, true, false},
  };
  const std::string sha = Sha256Hex("faces 3");
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    PartSummary stored;
    stored.part_id = "a";
    stored.sha256 = c.same_sha ? sha : Sha256Hex("faces 4");
    stored.detector_version = c.same_version ? kVersion : "test-detector-0";
    stored.status = c.status;
    EXPECT_EQ(StoredResultIsCurrent(stored, sha, kVersion, c.retry_failed), c.current);
  }
}

TEST_F(BatchTest, StoresResultsAndFailuresWithReasons) {
  Recorder recorder;
  const IndexSummary s = Index(&recorder);
  EXPECT_EQ(s.indexed, 3);
  EXPECT_EQ(s.failed, 3);
  EXPECT_EQ(s.skipped, 0);
  EXPECT_EQ(s.faces, 12);
  EXPECT_EQ(recorder.last.total, 6);
  EXPECT_EQ(recorder.last.done, 6);
  ASSERT_EQ(recorder.reports.size(), 6u);

  absl::StatusOr<PartRecord> b = store_->Get("b");
  ASSERT_TRUE(b.ok()) << b.status();
  EXPECT_EQ(b->status, PartStatus::kIndexed);
  EXPECT_EQ(b->model.faces.size(), 5u);
  EXPECT_EQ(b->source_path, dir_ / "m/b.step");
  EXPECT_EQ(b->sha256, Sha256Hex("faces 5"));
  EXPECT_EQ(b->detector_version, kVersion);
  EXPECT_GT(b->indexed_at_unix, 1600000000);
  EXPECT_TRUE(store_->Get("sub/c").ok());

  std::map<std::string, std::string> reasons;
  for (const auto& [id, reason] : s.failures) reasons[id] = reason;
  EXPECT_EQ(reasons["crash"], "crashed (signal 11: SIGSEGV)");
  EXPECT_EQ(reasons["text"], dir_ / "m/text.igs" + ": not a model: hello");
  EXPECT_EQ(reasons["bad"], "worker message: part 'x': face 1 says it is face 7");
  for (const auto& [id, reason] : reasons) {
    absl::StatusOr<PartSummary> stored = store_->GetSummary(id);
    ASSERT_TRUE(stored.ok()) << id;
    EXPECT_EQ(stored->status, PartStatus::kFailed);
    EXPECT_EQ(stored->error, reason);
    EXPECT_FALSE(stored->sha256.empty());
  }
  EXPECT_EQ(recorder.ByPart()["crash"].reason, "crashed (signal 11: SIGSEGV)");
  EXPECT_EQ(recorder.ByPart()["b"].faces, 5);
}

TEST_F(BatchTest, UnchangedFilesAreSkippedChangedOnesRedone) {
  Index();
  const int64_t key_a = store_->GetSummary("a")->key;
  Recorder second;
  IndexSummary s = Index(&second);
  EXPECT_EQ(s.skipped, 6);  // failures are results too
  EXPECT_EQ(s.indexed + s.failed, 0);
  EXPECT_EQ(store_->GetSummary("a")->key, key_a);  // not rewritten

  WriteFile(dir_ / "m/a.step", "faces 6");
  WriteFile(dir_ / "m/text.igs", "faces 2");
  Recorder third;
  s = Index(&third);
  EXPECT_EQ(s.indexed, 2);
  EXPECT_EQ(s.skipped, 4);
  EXPECT_EQ(third.ByPart()["a"].outcome, JobOutcome::kIndexed);
  EXPECT_EQ(store_->Get("a")->model.faces.size(), 6u);
  EXPECT_EQ(store_->GetSummary("text")->status, PartStatus::kIndexed);

  options_.retry_failed = true;
  s = Index();
  EXPECT_EQ(s.failed, 2);  // crash and bad, again
  EXPECT_EQ(s.skipped, 4);

  options_.retry_failed = false;
  options_.reindex = true;
  s = Index();
  EXPECT_EQ(s.skipped, 0);
  EXPECT_EQ(s.indexed + s.failed, 6);

  options_.reindex = false;
  options_.detector_version = "test-detector-2";
  s = Index();
  EXPECT_EQ(s.skipped, 0);
  EXPECT_EQ(store_->GetSummary("b")->detector_version, "test-detector-2");
}

TEST_F(BatchTest, FilesThatCannotBeReadAreFailedWithoutAWorker) {
  fs::create_symlink(dir_ / "m/gone.step", dir_ / "m/dangling.step");
  ASSERT_EQ(::mkfifo((dir_ / "m/fifo.brep").c_str(), 0600), 0);
  std::vector<ModelJob> jobs = Jobs();
  jobs.push_back({"missing", dir_ / "nowhere/x.step"});
  const IndexSummary s = Index(nullptr, jobs);
  std::map<std::string, std::string> reasons(s.failures.begin(), s.failures.end());
  EXPECT_TRUE(absl::StrContains(reasons["dangling"], "No such file")) << reasons["dangling"];
  EXPECT_TRUE(absl::StrContains(reasons["fifo"], "not a regular file")) << reasons["fifo"];
  EXPECT_TRUE(absl::StrContains(reasons["missing"], "nowhere/x.step")) << reasons["missing"];
  EXPECT_EQ(store_->GetSummary("missing")->sha256, "");
  EXPECT_EQ(s.indexed, 3);
}

TEST_F(BatchTest, TimeoutFailsTheModelAndTheBatchGoesOn) {
  WriteFile(dir_ / "m/hang.step", "hang");
  options_.limits.timeout_s = 0.5;
  const IndexSummary s = Index();
  std::map<std::string, std::string> reasons(s.failures.begin(), s.failures.end());
  EXPECT_EQ(reasons["hang"], "timed out after 0.5 s");
  EXPECT_EQ(s.indexed, 3);
  EXPECT_EQ(s.failed, 4);
}

TEST_F(BatchTest, RefusesDuplicateIdsAndMissingVersion) {
  std::vector<ModelJob> jobs = {{"a", dir_ / "m/a.step"}, {"a", dir_ / "m/b.step"}};
  EXPECT_TRUE(absl::IsInvalidArgument(IndexModels(jobs, *store_, FakeWork, options_).status()));
  options_.detector_version.clear();
  EXPECT_TRUE(absl::IsInvalidArgument(IndexModels(Jobs(), *store_, FakeWork, options_).status()));
  EXPECT_EQ(*store_->Count(), 0);
}

TEST_F(BatchTest, ACollisionIsStoredAsFailedAndTheBatchGoesOn) {
  const std::vector<ModelJob> alone = Jobs();
  std::vector<ModelJob> jobs = alone;
  jobs.push_back({"clash", dir_ / "m/clash.step", {dir_ / "m/clash.igs"}});
  absl::StatusOr<IndexSummary> s = IndexModels(jobs, *store_, FakeWork, options_);
  ASSERT_TRUE(s.ok()) << s.status();
  options_.reindex = true;
  const IndexSummary without = Index(nullptr, alone);
  EXPECT_EQ(s->failed, without.failed + 1);
  EXPECT_EQ(s->indexed, without.indexed);
  absl::StatusOr<PartSummary> stored = store_->GetSummary("clash");
  ASSERT_TRUE(stored.ok()) << stored.status();
  EXPECT_EQ(stored->status, PartStatus::kFailed);
  EXPECT_TRUE(absl::StrContains(stored->error, "clash.step")) << stored->error;
  EXPECT_TRUE(absl::StrContains(stored->error, "clash.igs")) << stored->error;
  EXPECT_TRUE(absl::StrContains(stored->error, "relative-path-with-extension")) << stored->error;
  // Every other job was stored as it would have been alone.
  EXPECT_EQ(*store_->Count(), static_cast<int64_t>(jobs.size()));
}

TEST_F(BatchTest, StopsOnAStoreThatCannotBeWritten) {
  store_.reset();
  SqliteStoreOptions read_only;
  read_only.read_only = true;
  auto store = SqliteStore::Open(dir_ / "parts.db", read_only);
  ASSERT_TRUE(store.ok()) << store.status();
  const absl::Status s = IndexModels(Jobs(), **store, FakeWork, options_).status();
  EXPECT_TRUE(absl::IsFailedPrecondition(s)) << s;
}

// ------------------------------------------------------------- real work

TEST(ModelWorkTest, DetectsARealModelInAWorker) {
  TempDir dir;
  const std::string path = dir / "plate.brep";
  ASSERT_TRUE(BRepTools::Write(shapes::PlateWithHole(60, 40, 5, 8), path.c_str()));
  SamplingOptions sampling;
  sampling.target_points = 1500;
  sampling.pairing_samples = 300;
  sampling.seed = 5;
  DetectOptions detect;
  detect.seed = sampling.seed;
  WorkerResult r = RunOne(DetectionWork(sampling, detect), {}, path);
  ASSERT_TRUE(r.record.ok()) << r.record.status();
  const PartRecord& record = *r.record;
  EXPECT_EQ(record.model.path, path);
  EXPECT_EQ(record.model.faces.size(), 7u);  // 6 box faces + the hole
  int64_t points = 0;
  for (const FaceSignatures& f : record.signatures) points += f.points.size();
  EXPECT_EQ(points, record.detection.net_points);
  EXPECT_EQ(record.detection.seed, 5u);
  EXPECT_FALSE(record.detection.symmetries.empty());  // a plate with a centred hole is symmetric
  EXPECT_GT(record.detection.timings.read_ms, 0.0);
  // The same in this process: identical detection (timings aside).
  absl::StatusOr<PartRecord> here = DetectFile(path, sampling, detect);
  ASSERT_TRUE(here.ok()) << here.status();
  here->detection.timings = record.detection.timings;
  EXPECT_EQ(EncodeRecordWire(*here), EncodeRecordWire(record));

  WorkerResult missing = RunOne(DetectionWork(sampling, detect), {}, dir / "nope.brep");
  ASSERT_FALSE(missing.record.ok());
  EXPECT_TRUE(absl::StrContains(missing.record.status().message(), "nope.brep"));
}

TEST(ModelWorkTest, DetectorConfigNamesNonDefaultSettings) {
  SamplingOptions s;
  EXPECT_EQ(DetectorConfig("v1", s), "v1");
  s.target_points = 2000;
  s.seed = 3;
  EXPECT_EQ(DetectorConfig("v1", s), "v1 target-points=2000 seed=3");
  s.spacing = 0.5;  // target points no longer matter
  EXPECT_EQ(DetectorConfig("v1", s), "v1 spacing=0.5 seed=3");
}

// --------------------------------------------------------------- progress

TEST(ProgressTest, JobLines) {
  IndexProgress p;
  p.done = 12;
  p.total = 41;
  JobReport r;
  r.part_id = "occ/bottle";
  r.outcome = JobOutcome::kIndexed;
  r.faces = 71;
  r.symmetries = 3;
  r.seconds = 2.13;
  EXPECT_EQ(FormatJobLine(r, p), "[12/41] indexed occ/bottle (71 faces, 3 symmetries, 2.1 s)");
  r.outcome = JobOutcome::kFailed;
  r.reason = "timed out after 300 s";
  EXPECT_EQ(FormatJobLine(r, p), "[12/41] failed occ/bottle: timed out after 300 s");
  r.outcome = JobOutcome::kSkipped;
  EXPECT_EQ(FormatJobLine(r, p), "[12/41] skipped occ/bottle (unchanged)");
}

TEST(ProgressTest, BarShowsCountsRateEtaAndFailuresWithinItsWidth) {
  IndexProgress p;
  p.total = 40;
  p.done = 10;
  p.indexed = 8;
  p.failed = 2;
  p.elapsed_s = 60;  // 10 run per minute: 30 left = 3 min
  for (int width : {120, 80, 50, 20}) {
    const std::string bar = FormatProgressBar(p, width);
    EXPECT_LE(static_cast<int>(bar.size()), width) << bar;
    if (width >= 50) {
      EXPECT_TRUE(absl::StrContains(bar, "10/40")) << bar;
      EXPECT_TRUE(absl::StrContains(bar, "10.0/min")) << bar;
      EXPECT_TRUE(absl::StrContains(bar, "ETA 3m00s")) << bar;
      EXPECT_TRUE(absl::StrContains(bar, "failed 2")) << bar;
    }
  }
  EXPECT_TRUE(absl::StartsWith(FormatProgressBar(p, 80), "[##########..............................]"));
  IndexProgress start;
  start.total = 5;
  EXPECT_TRUE(absl::StrContains(FormatProgressBar(start, 80), "ETA ?"));
}

TEST(ProgressTest, DurationsAndSummary) {
  EXPECT_EQ(FormatDuration(0.42), "0.4s");
  EXPECT_EQ(FormatDuration(12.4), "12s");
  EXPECT_EQ(FormatDuration(250), "4m10s");
  EXPECT_EQ(FormatDuration(3720), "1h02m");
  IndexSummary s;
  s.indexed = 3;
  s.skipped = 1;
  s.failed = 1;
  s.wall_s = 30;
  s.worker_s = 50;
  s.storage_s = 0.5;
  s.faces = 120;
  s.failures = {{"occ/edge", "occ/edge.brep: no faces"}};
  EXPECT_EQ(FormatSummary(s),
            "indexed 3, skipped 1, failed 1 in 30s (8.0 models/min)\n"
            "time: workers 50.0 s (read, sample, detect), store 0.50 s (1.00% of the workers' "
            "time); 120 faces indexed\n"
            "failed:\n"
            "  occ/edge: occ/edge.brep: no faces\n");
}

}  // namespace
}  // namespace isodex

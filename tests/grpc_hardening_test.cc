// `isodex serve` attacked from the same machine (issue 15), each test the
// attack and the defence: the upload directory, uploads given up or piling
// up, slow senders, unauthenticated bodies, secrets in the detector
// processes, a dead launcher, stale rankings, costly queries, leaks into
// errors and logs, secret files and plaintext tokens. The server runs as a
// subprocess over a copy of the fixture store, with its own $TMPDIR.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <stdlib.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <filesystem>
#include <thread>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "isodex/v1/isodex.grpc.pb.h"
#include "query/client.h"
#include "tests/util/cli_process.h"
#include "tests/util/files.h"
#include "tests/util/grpc_server.h"
#include "tests/util/processes.h"
#include "tests/util/wait.h"

namespace isodex {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using testing::ChildrenOf;
using testing::CliResult;
using testing::FastSampling;
using testing::kFixtureDir;
using testing::ProcessRuns;
using testing::RunCli;
using testing::ServerProcess;
using testing::TestDir;
using testing::WaitUntil;

std::string Model(const std::string& name) { return std::string(kFixtureDir) + "/models/" + name; }

// Sampling that keeps a worker busy for seconds (about 10 s for
// freeform-mirror-pair.brep on an idle 2-core machine).
const std::vector<std::string>& SlowSampling() {
  static const std::vector<std::string> v = {
      "--target-points", "60000", "--pairing-samples", "6000", "--seed", "7"};
  return v;
}

std::unique_ptr<QueryClient> Client(const std::string& address, ClientOptions o = {}) {
  o.server = address;
  auto c = QueryClient::Connect(o);
  EXPECT_TRUE(c.ok()) << c.status();
  return c.ok() ? *std::move(c) : nullptr;
}

void MakePrivate(const std::string& path) {
  fs::permissions(path, fs::perms::owner_read | fs::perms::owner_write);
}

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

class HardeningTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    dir_ = TestDir("hardening-" + name);
    db_ = dir_ + "/store.db";
    tmp_ = dir_ + "/tmp";
    fs::create_directories(tmp_);
    // The server's $TMPDIR (inherited by the subprocess).
    const char* old = std::getenv("TMPDIR");
    if (old != nullptr) old_tmpdir_ = old;
    ::setenv("TMPDIR", tmp_.c_str(), 1);
    ASSERT_TRUE(fs::exists(std::string(kFixtureDir) + "/store.db"))
        << "run the grpc_store fixture first (ctest -R grpc)";
    ASSERT_TRUE(testing::CopyFixtureStore(db_));
  }
  void TearDown() override {
    if (old_tmpdir_.empty())
      ::unsetenv("TMPDIR");
    else
      ::setenv("TMPDIR", old_tmpdir_.c_str(), 1);
  }
  void StartServer(std::vector<std::string> extra = {},
                   const std::vector<std::string>& sampling = FastSampling()) {
    extra.insert(extra.begin(), sampling.begin(), sampling.end());
    ASSERT_TRUE(server_.Start(db_, extra, dir_)) << server_.log();
  }
  // The server's detector launcher (its only child process).
  pid_t Launcher() const {
    const std::vector<pid_t> children = ChildrenOf(server_.pid());
    return children.size() == 1 ? children[0] : 0;
  }
  // Polls until the launcher runs a worker; its pid, 0 after 30 s.
  pid_t WaitForWorker() const {
    pid_t worker = 0;
    WaitUntil(
        [&] {
          const pid_t launcher = Launcher();
          const std::vector<pid_t> w = launcher > 0 ? ChildrenOf(launcher) : std::vector<pid_t>{};
          if (!w.empty()) worker = w[0];
          return worker > 0;
        },
        std::chrono::seconds(30), std::chrono::milliseconds(5));
    return worker;
  }
  std::string dir_, db_, tmp_, old_tmpdir_;
  ServerProcess server_;
};

// --- 1. The upload temporary directory ---

TEST_F(HardeningTest, UploadsGoToAPrivateDirectoryAndPlantedLinksAreNotFollowed) {
  // Left by a server that died: cleaned at start.
  const std::string dead = tmp_ + "/isodex-serve-" + std::to_string(4194000) + "-zz9zz9";
  ASSERT_NE(::kill(4194000, 0), 0);
  fs::create_directories(dead);
  testing::WriteFile(dead + "/upload-3.step", "left over");
  StartServer();
  EXPECT_FALSE(fs::exists(dead));
  std::vector<std::string> dirs;
  for (const auto& e : fs::directory_iterator(tmp_)) dirs.push_back(e.path().string());
  ASSERT_EQ(dirs.size(), 1u);
  const std::string upload_dir = dirs[0];
  const std::string name = fs::path(upload_dir).filename().string();
  EXPECT_EQ(name.rfind(absl::StrCat("isodex-serve-", server_.pid(), "-"), 0), 0u)
      << name << ": not the predictable isodex-serve-PID";
  struct stat st;
  ASSERT_EQ(::lstat(upload_dir.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0700u);

  // A local attacker plants links where the next uploads would be written
  // (root in this test can; the 0700 mode stops other users).
  const std::string victim = dir_ + "/victim.txt";
  testing::WriteFile(victim, "precious\n");
  for (int i = 0; i < 4; ++i)
    for (const char* ext : {".brep", ".step", ""})
      fs::create_symlink(victim, absl::StrCat(upload_dir, "/upload-", i, ext));
  auto client = Client(server_.address());
  auto up = client->IndexFile("uploaded/torus", Model("torus.brep"), true);
  ASSERT_TRUE(up.ok()) << up.status();
  EXPECT_EQ(testing::ReadAll(victim), "precious\n");
  // Nothing of the upload is left behind.
  for (const auto& e : fs::directory_iterator(upload_dir))
    EXPECT_TRUE(fs::is_symlink(e.symlink_status())) << e.path() << " left after the call";
  EXPECT_EQ(server_.Stop(), 0) << server_.log();
  EXPECT_FALSE(fs::exists(upload_dir));
}

// --- 2. Cancellation and exhaustion ---

TEST_F(HardeningTest, AnUploadGivenUpHasItsWorkerKilledWithinASecond) {
  StartServer({"--timeout-per-model", "300"}, SlowSampling());
  ClientOptions hurried;
  hurried.deadline_s = 0.5;
  auto client = Client(server_.address(), hurried);
  for (const bool as_query : {false, true}) {
    SCOPED_TRACE(as_query ? "FindSimilarParts with a model" : "IndexPart");
    pid_t worker = 0;
    std::thread watch([&] { worker = WaitForWorker(); });
    absl::Status s;
    if (as_query) {
      RemoteSimilarQuery q;
      q.model_path = Model("freeform-mirror-pair.brep");
      s = client->FindSimilarParts(q).status();
    } else {
      s = client->IndexFile("slow", Model("freeform-mirror-pair.brep"), true).status();
    }
    const auto gave_up = Clock::now();
    watch.join();
    EXPECT_TRUE(absl::IsDeadlineExceeded(s)) << s;
    ASSERT_GT(worker, 0) << "no worker seen";
    // Waits past the bound, to report how long the worker lived.
    EXPECT_TRUE(WaitUntil([&] { return !ProcessRuns(worker); }, std::chrono::seconds(30),
                          std::chrono::milliseconds(5)));
    const double kill_s = Seconds(Clock::now() - gave_up);
    std::printf("worker %d gone %.3f s after the client's deadline\n", worker, kill_s);
    EXPECT_LT(kill_s, 1.0);
  }
  EXPECT_EQ(server_.Stop(), 0) << server_.log();
}

TEST_F(HardeningTest, UploadsBeyondTheQueueAreRefusedAsBusy) {
  StartServer({"--upload-workers", "1", "--upload-queue", "1"}, SlowSampling());
  ClientOptions o;
  o.deadline_s = 4;
  auto client = Client(server_.address(), o);
  std::vector<absl::Status> got(3);
  std::vector<std::thread> uploads;
  for (int i = 0; i < 3; ++i)
    uploads.emplace_back([&, i] {
      got[i] =
          client->IndexFile(absl::StrCat("queued/", i), Model("freeform-mirror-pair.brep"), true)
              .status();
    });
  for (std::thread& t : uploads) t.join();
  int busy = 0, expired = 0;
  for (const absl::Status& s : got) {
    if (absl::IsResourceExhausted(s)) {
      ++busy;
      EXPECT_TRUE(absl::StrContains(s.message(), "--upload-queue")) << s;
    }
    if (absl::IsDeadlineExceeded(s)) ++expired;
  }
  EXPECT_EQ(busy, 1) << got[0] << " / " << got[1] << " / " << got[2];
  EXPECT_EQ(expired, 2);
  // The places are given back.
  auto fast = Client(server_.address());
  EXPECT_EQ(fast->Health().value_or("?"), "SERVING");
  EXPECT_EQ(server_.Stop(), 0) << server_.log();
}

TEST_F(HardeningTest, TheServerCutsLongCallsAndSilentStreams) {
  StartServer({"--max-call-time", "2", "--idle-timeout", "1"}, SlowSampling());
  // A client deadline of a minute is cut to the server's 2 s; the worker
  // goes with the call.
  ClientOptions patient;
  patient.deadline_s = 60;
  auto client = Client(server_.address(), patient);
  pid_t worker = 0;
  std::thread watch([&] { worker = WaitForWorker(); });
  const auto t0 = Clock::now();
  const absl::Status s =
      client->IndexFile("long", Model("freeform-mirror-pair.brep"), true).status();
  const double took = Seconds(Clock::now() - t0);
  watch.join();
  EXPECT_TRUE(absl::IsDeadlineExceeded(s)) << s;
  EXPECT_LT(took, 10) << "cut to --max-call-time";
  ASSERT_GT(worker, 0);
  EXPECT_TRUE(WaitUntil([&] { return !ProcessRuns(worker); }, std::chrono::seconds(1)));

  // A sender that names the part and then goes silent.
  auto channel = grpc::CreateChannel(server_.address(), grpc::InsecureChannelCredentials());
  auto stub = v1::Isodex::NewStub(channel);
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
  v1::IndexPartResponse resp;
  auto writer = stub->IndexPart(&ctx, &resp);
  v1::IndexPartChunk chunk;
  chunk.set_part_id("silent");
  chunk.set_format(v1::MODEL_FORMAT_STEP);
  chunk.set_data("ISO-10303-21;\n");
  ASSERT_TRUE(writer->Write(chunk));
  const auto t1 = Clock::now();
  const grpc::Status ended = writer->Finish();  // waits for the server's answer
  const double silent = Seconds(Clock::now() - t1);
  EXPECT_EQ(ended.error_code(), grpc::StatusCode::CANCELLED) << ended.error_message();
  EXPECT_LT(silent, 10) << "cut after --idle-timeout 1";
  EXPECT_EQ(server_.Stop(), 0) << server_.log();
  EXPECT_TRUE(absl::StrContains(server_.log(), "IndexPart part=silent CANCELLED")) << server_.log();
  EXPECT_TRUE(absl::StrContains(server_.log(), "no data from the client for 1 s")) << server_.log();
}

// --- 3. Authentication before the body ---

TEST_F(HardeningTest, UnauthenticatedBodiesAreRefusedBeforeTheyAreRead) {
  testing::WriteFile(dir_ + "/token", "a-long-enough-bearer-token-0123456789abcdef\n");
  MakePrivate(dir_ + "/token");
  StartServer({"--token-file", dir_ + "/token", "--max-upload-mb", "64"});
  EXPECT_TRUE(absl::StrContains(server_.log(), "bearer token checked before the message"))
      << server_.log();
  // 40 MB that is not a model: the server must not buffer it.
  const std::string junk = dir_ + "/junk.step";
  testing::WriteFile(junk, std::string(40 << 20, 'x'));
  const long before = testing::StatusKb(server_.pid(), "VmHWM");
  auto anonymous = Client(server_.address());
  std::vector<std::thread> calls;
  std::atomic<int> refused{0};
  for (int i = 0; i < 8; ++i)
    calls.emplace_back([&] {
      RemoteSimilarQuery q;
      q.model_path = junk;
      if (absl::IsUnauthenticated(anonymous->FindSimilarParts(q).status())) ++refused;
    });
  for (std::thread& t : calls) t.join();
  const long after = testing::StatusKb(server_.pid(), "VmHWM");
  std::printf("server peak RSS %ld KiB before, %ld KiB after 8 unauthenticated 40 MB calls\n",
              before, after);
  EXPECT_EQ(refused.load(), 8);
  EXPECT_GT(before, 0);
  EXPECT_LT(after - before, 32 * 1024) << "peak RSS rose by " << (after - before) << " KiB";
  // Health stays open; the right token is served.
  EXPECT_EQ(anonymous->Health().value_or("?"), "SERVING");
  ClientOptions right;
  right.token = "a-long-enough-bearer-token-0123456789abcdef";
  EXPECT_TRUE(Client(server_.address(), right)->GetPart("torus").ok());
  EXPECT_EQ(server_.Stop(), 0) << server_.log();
  // Refused calls are logged, without a part: their message was never read.
  EXPECT_TRUE(absl::StrContains(server_.log(),
                                "FindSimilarParts part=- UNAUTHENTICATED 0.000 ms: missing"))
      << server_.log();
}

// --- 6. Workers are not a boundary: they hold no secret ---

TEST_F(HardeningTest, TheDetectorProcessesHoldNoSecret) {
  const std::string token = "tok-" + std::string(48, 'q') + "-only-in-the-server";
  testing::WriteFile(dir_ + "/token", token + "\n");
  MakePrivate(dir_ + "/token");
  StartServer({"--token-file", dir_ + "/token"}, SlowSampling());
  EXPECT_TRUE(testing::MemoryContains(server_.pid(), token)) << "the probe reads memory";
  const pid_t launcher = Launcher();
  ASSERT_GT(launcher, 0);
  EXPECT_FALSE(testing::MemoryContains(launcher, token));
  // Nor does a worker, read while it detects an upload.
  ClientOptions o;
  o.token = token;
  o.deadline_s = 5;
  auto client = Client(server_.address(), o);
  pid_t worker = 0;
  bool worker_holds = true;
  std::thread watch([&] {
    worker = WaitForWorker();
    if (worker > 0) worker_holds = testing::MemoryContains(worker, token);
  });
  client->IndexFile("w", Model("freeform-mirror-pair.brep"), true).IgnoreError();
  watch.join();
  ASSERT_GT(worker, 0);
  EXPECT_FALSE(worker_holds);
  EXPECT_EQ(server_.Stop(), 0) << server_.log();
}

// --- 7. A dead launcher ---

TEST_F(HardeningTest, ADeadLauncherTurnsHealthNotServing) {
  StartServer();
  auto client = Client(server_.address());
  EXPECT_EQ(client->Health().value_or("?"), "SERVING");
  const pid_t launcher = Launcher();
  ASSERT_GT(launcher, 0);
  ASSERT_EQ(::kill(launcher, SIGKILL), 0);
  EXPECT_TRUE(WaitUntil([&] { return client->Health().value_or("?") == "NOT_SERVING"; },
                        std::chrono::seconds(10)));
  EXPECT_EQ(client->Health("isodex.v1.Isodex").value_or("?"), "NOT_SERVING");
  const absl::Status up = client->IndexFile("after", Model("torus.brep"), true).status();
  EXPECT_TRUE(absl::IsUnavailable(up)) << up;
  EXPECT_TRUE(absl::StrContains(up.message(), "detector process has ended")) << up;
  // Reads still work.
  EXPECT_TRUE(client->GetPart("torus").ok());
  EXPECT_EQ(server_.Stop(), 0) << server_.log();
  EXPECT_TRUE(absl::StrContains(server_.log(), "restart the server")) << server_.log();
}

// --- 8. Costly queries ---

TEST_F(HardeningTest, SimilarityQueriesAreCapped) {
  StartServer();
  auto client = Client(server_.address());
  RemoteSimilarQuery q;
  q.part_id = "freeform-c4";
  q.top_k = 1000;
  const absl::Status many = client->FindSimilarParts(q).status();
  EXPECT_TRUE(absl::IsInvalidArgument(many)) << many;
  EXPECT_TRUE(absl::StrContains(many.message(), "top_k: at most 100")) << many;
  q.top_k = 100;
  EXPECT_TRUE(client->FindSimilarParts(q).ok());
  // More than 64 distinct faces (repeats count once).
  auto part = client->GetPart("freeform-c4");
  ASSERT_TRUE(part.ok());
  q.top_k = 5;
  for (int i = 0; i < 100; ++i) q.faces.push_back(i % part->face_count);
  EXPECT_TRUE(client->FindSimilarParts(q).ok()) << part->face_count << " faces";
  q.faces.clear();
  for (int i = 0; i < 65; ++i) q.faces.push_back(i);
  const absl::Status faces = client->FindSimilarParts(q).status();
  EXPECT_TRUE(absl::IsInvalidArgument(faces)) << faces;
  EXPECT_TRUE(absl::StrContains(faces.message(), "face_ids: at most 64")) << faces;
  EXPECT_EQ(server_.Stop(), 0) << server_.log();
}

// --- 10. Leaks into errors and logs ---

TEST_F(HardeningTest, ErrorsCarryNoServerPathAndIdsCannotForgeLogLines) {
  StartServer();
  // The store is moved away while the server runs: the next read
  // connection cannot open it, and the error reaches the client.
  fs::rename(db_, db_ + ".moved");
  auto client = Client(server_.address());
  const absl::Status s = client->GetPart("torus").status();
  EXPECT_FALSE(s.ok());
  EXPECT_TRUE(absl::StrContains(s.message(), "store.db")) << s;
  EXPECT_FALSE(absl::StrContains(s.message(), dir_)) << s;
  EXPECT_FALSE(absl::StrContains(s.message(), fs::absolute(dir_).string())) << s;
  fs::rename(db_ + ".moved", db_);

  const std::string forged = "x\nisodex serve: DeletePart part=torus OK 0.1 ms";
  EXPECT_TRUE(absl::IsNotFound(client->GetPart(forged).status()));
  EXPECT_EQ(server_.Stop(), 0) << server_.log();
  const std::string log = server_.log();
  for (const absl::string_view line : absl::StrSplit(log, '\n'))
    EXPECT_FALSE(absl::StartsWith(line, "isodex serve: DeletePart")) << "forged line: " << line;
  EXPECT_TRUE(absl::StrContains(
      log, "GetPart part=\"x\\nisodex serve: DeletePart part=torus OK 0.1 ms\" NOT_FOUND"))
      << log;
}

// --- 11. Stale rankings ---

TEST_F(HardeningTest, PartsIndexedByAnotherProcessAreRanked) {
  StartServer();
  auto client = Client(server_.address());
  RemoteSimilarQuery q;
  q.part_id = "freeform-c4";
  q.top_k = 10;
  auto ids = [&] {
    std::vector<std::string> out;
    auto r = client->FindSimilarParts(q);
    if (r.ok())
      for (const SimilarResult& s : r->results) out.push_back(s.part_id);
    return out;
  };
  const std::vector<std::string> first = ids();
  ASSERT_FALSE(first.empty());
  // `isodex index` adds another copy to the same file while the server runs.
  fs::create_directories(dir_ + "/more");
  fs::copy_file(Model("freeform-c4.brep"), dir_ + "/more/fresh-copy.brep");
  std::vector<std::string> args = {"index", dir_ + "/more", "--db", db_, "--part-id", "stem"};
  args.insert(args.end(), FastSampling().begin(), FastSampling().end());
  CliResult indexed = RunCli(args, dir_);
  ASSERT_EQ(indexed.exit_code, 0) << indexed.err;
  EXPECT_TRUE(WaitUntil(
      [&] {
        const std::vector<std::string> now = ids();
        return std::find(now.begin(), now.end(), "fresh-copy") != now.end();
      },
      std::chrono::seconds(20), std::chrono::milliseconds(200)))
      << "the new part is not ranked";
  EXPECT_EQ(server_.Stop(), 0) << server_.log();
}

// --- 13. Secret files and plaintext tokens ---

TEST_F(HardeningTest, SecretFilesOthersCanReadAndPlaintextTokensAreRefused) {
  testing::WriteFile(dir_ + "/token", "s3cret-token-0123456789\n");
  fs::permissions(dir_ + "/token",
                  fs::perms::owner_read | fs::perms::owner_write | fs::perms::others_read);
  ServerProcess open;
  EXPECT_FALSE(open.Start(db_, {"--token-file", dir_ + "/token"}, dir_));
  EXPECT_EQ(open.exit_code(), 2);
  EXPECT_TRUE(absl::StrContains(open.log(), "other users can read or write it (mode 0604)"))
      << open.log();
  EXPECT_TRUE(absl::StrContains(open.log(), "chmod 600")) << open.log();
  MakePrivate(dir_ + "/token");

  ServerProcess plaintext;
  EXPECT_FALSE(
      plaintext.Start(db_, {"--insecure", "--token-file", dir_ + "/token"}, dir_, "0.0.0.0:0"));
  EXPECT_EQ(plaintext.exit_code(), 2);
  EXPECT_TRUE(absl::StrContains(plaintext.log(), "--allow-plaintext-token")) << plaintext.log();

  ServerProcess accepted;
  ASSERT_TRUE(accepted.Start(
      db_, {"--insecure", "--allow-plaintext-token", "--token-file", dir_ + "/token"}, dir_,
      "0.0.0.0:0"))
      << accepted.log();
  EXPECT_TRUE(absl::StrContains(accepted.log(), "bearer token checked by the handler"))
      << accepted.log();
  ClientOptions right;
  right.token = "s3cret-token-0123456789";
  EXPECT_TRUE(Client(accepted.address(), right)->GetPart("torus").ok());
  EXPECT_TRUE(absl::IsUnauthenticated(Client(accepted.address())->GetPart("torus").status()));
  EXPECT_EQ(accepted.Stop(), 0);
}

}  // namespace
}  // namespace isodex

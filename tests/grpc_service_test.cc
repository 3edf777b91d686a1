// The gRPC service end to end: `isodex serve` runs as a subprocess on a
// real loopback socket, over a copy of the fixture store (tests/
// grpc_store.sh), and is called through query/client.h and `isodex
// query`. Results must equal what the local CLI computes on the same
// store; bad requests get their documented status codes and the server
// keeps serving; tokens and mutual TLS refuse the clients they should;
// 32 clients mixing queries and uploads for 30 s see no unexpected
// failure, leave a sound store and bounded memory; SIGTERM under load
// drains and exits 0.
#include <gtest/gtest.h>
#include <signal.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "query/client.h"
#include "query/loadtest.h"
#include "query/server.h"
#include "storage/sqlite_store.h"
#include "tests/util/cli_process.h"
#include "tests/util/files.h"
#include "tests/util/grpc_server.h"
#include "tests/util/wait.h"

namespace isodex {
namespace {

namespace fs = std::filesystem;
using testing::CliResult;
using testing::FastSampling;
using testing::kFixtureDir;
using testing::RunCli;
using testing::ServerProcess;
using testing::TestDir;
using testing::WaitUntil;

std::string Model(const std::string& name) {
  return std::string(kFixtureDir) + "/models/" + name;
}

std::vector<std::string> ServeArgs(std::vector<std::string> extra = {}) {
  std::vector<std::string> a = FastSampling();
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}

std::unique_ptr<QueryClient> Client(const std::string& address, ClientOptions o = {}) {
  o.server = address;
  auto c = QueryClient::Connect(o);
  EXPECT_TRUE(c.ok()) << c.status();
  return c.ok() ? *std::move(c) : nullptr;
}

// The server's log lines of calls to `method` (one per finished call).
int LogLines(const std::string& log, const std::string& method) {
  const std::string line = "isodex serve: " + method + " ";
  int n = 0;
  for (size_t at = log.find(line); at != std::string::npos; at = log.find(line, at + 1)) ++n;
  return n;
}

// The fixture holds the store; every test starts its own server on a copy.
class GrpcTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    dir_ = TestDir(name);
    db_ = dir_ + "/store.db";
    ASSERT_TRUE(fs::exists(std::string(kFixtureDir) + "/store.db"))
        << "run the grpc_store fixture first (ctest -R grpc)";
    ASSERT_TRUE(testing::CopyFixtureStore(db_));
  }
  void StartServer(std::vector<std::string> extra = {}) {
    ASSERT_TRUE(server_.Start(db_, ServeArgs(std::move(extra)), dir_)) << server_.log();
  }
  std::vector<std::string> QueryArgs(std::vector<std::string> a) const {
    a.insert(a.begin(), "query");
    a.push_back("--server");
    a.push_back(server_.address());
    return a;
  }
  std::string dir_, db_;
  ServerProcess server_;
};

TEST(LoopbackAddress, Recognised) {
  for (const char* a : {"127.0.0.1:50051", "127.1.2.3:0", "localhost:1", "[::1]:50051",
                        "unix:/tmp/isodex.sock"})
    EXPECT_TRUE(IsLoopbackAddress(a)) << a;
  for (const char* a : {"0.0.0.0:50051", "[::]:1", "10.0.0.1:1", "127.0.0.1.evil.com:1",
                        "example.com:50051", "127.0.0:1"})
    EXPECT_FALSE(IsLoopbackAddress(a)) << a;
}

TEST_F(GrpcTest, EndToEndMatchesTheCli) {
  StartServer();
  auto client = Client(server_.address());
  ASSERT_TRUE(client);
  EXPECT_EQ(client->Health().value_or("?"), "SERVING");
  EXPECT_EQ(client->Health("isodex.v1.Isodex").value_or("?"), "SERVING");

  // Upload: detected in a worker and stored; the same content again is
  // unchanged (the bulk indexer's rule), --reindex detects again.
  auto first = client->IndexFile("uploaded/torus", Model("torus.brep"), false);
  ASSERT_TRUE(first.ok()) << first.status();
  EXPECT_FALSE(first->unchanged);
  EXPECT_EQ(first->stored.part.part_id, "uploaded/torus");
  EXPECT_EQ(first->stored.part.status, PartStatus::kIndexed);
  EXPECT_GT(first->stored.part.face_count, 0);
  auto again = client->IndexFile("uploaded/torus", Model("torus.brep"), false);
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_TRUE(again->unchanged);
  EXPECT_EQ(again->stored.part.indexed_at_unix, first->stored.part.indexed_at_unix);
  // The same model indexed by `isodex index` with the same sampling is
  // stored as "torus" in the fixture: same content hash and detector version.
  auto bulk = client->GetPart("torus");
  ASSERT_TRUE(bulk.ok()) << bulk.status();
  EXPECT_EQ(bulk->sha256, first->stored.part.sha256);
  EXPECT_EQ(bulk->detector_version, first->stored.part.detector_version);
  EXPECT_EQ(bulk->symmetry_count, first->stored.part.symmetry_count);

  // GetSymmetries through `isodex query` is byte for byte `isodex show --json`.
  for (const std::string id : {"uploaded/torus", "freeform-c4", "plate-with-hole"}) {
    CliResult remote = RunCli(QueryArgs({"symmetries", id, "--no-timings"}), dir_);
    ASSERT_EQ(remote.exit_code, 0) << remote.err;
    CliResult local = RunCli({"show", id, "--db", db_, "--json", "--no-timings"}, dir_);
    ASSERT_EQ(local.exit_code, 0) << local.err;
    EXPECT_EQ(remote.out, local.out) << id;
    const nlohmann::json j = nlohmann::json::parse(remote.out);
    EXPECT_EQ(j["schema"], "isodex.detect/1");
  }
  auto sym = client->GetSymmetries("freeform-c4");
  ASSERT_TRUE(sym.ok()) << sym.status();
  EXPECT_GT(sym->detection.symmetries.size(), 0u) << "freeform-c4 has a 4-fold symmetry";

  // FindSimilarParts equals `isodex similar --json` (timings aside); the
  // identical copy ranks first.
  CliResult remote = RunCli(QueryArgs({"similar", "freeform-c4", "--top", "5"}), dir_);
  ASSERT_EQ(remote.exit_code, 0) << remote.err;
  CliResult local =
      RunCli({"similar", "freeform-c4", "--db", db_, "--top", "5", "--json"}, dir_);
  ASSERT_EQ(local.exit_code, 0) << local.err;
  const nlohmann::json rj = nlohmann::json::parse(remote.out);
  const nlohmann::json lj = nlohmann::json::parse(local.out);
  EXPECT_EQ(rj["results"], lj["results"]);
  ASSERT_FALSE(rj["results"].empty());
  EXPECT_EQ(rj["results"][0]["part_id"], "freeform-c4-copy");
  EXPECT_GT(rj["results"][0]["score"].get<double>(), 0.9);

  // Paging through every page equals `isodex parts --json`.
  CliResult parts = RunCli({"parts", "--db", db_, "--json"}, dir_);
  ASSERT_EQ(parts.exit_code, 0) << parts.err;
  const nlohmann::json pj = nlohmann::json::parse(parts.out);
  std::vector<std::string> expected;
  for (const auto& p : pj["parts"]) expected.push_back(p["part_id"]);
  ASSERT_GE(expected.size(), 6u);
  std::vector<std::string> paged;
  ListOptions list;
  list.page_size = 2;
  int pages = 0;
  do {
    auto page = client->ListParts(list);
    ASSERT_TRUE(page.ok()) << page.status();
    EXPECT_EQ(page->total_count, static_cast<int64_t>(expected.size()));
    EXPECT_LE(page->page.parts.size(), 2u);
    for (const PartSummary& s : page->page.parts) paged.push_back(s.part_id);
    list.page_token = page->page.next_page_token;
    ++pages;
  } while (!list.page_token.empty() && pages < 100);
  EXPECT_EQ(paged, expected);
  EXPECT_EQ(pages, static_cast<int>((expected.size() + 1) / 2));
  CliResult all = RunCli(QueryArgs({"parts", "--all", "--page-size", "3"}), dir_);
  ASSERT_EQ(all.exit_code, 0) << all.err;
  EXPECT_EQ(nlohmann::json::parse(all.out)["parts"], pj["parts"]);
  // The status filter: exactly the garbage file failed.
  list = {};
  list.status = PartStatus::kFailed;
  auto failed = client->ListParts(list);
  ASSERT_TRUE(failed.ok()) << failed.status();
  ASSERT_EQ(failed->page.parts.size(), 1u);
  EXPECT_EQ(failed->page.parts[0].part_id, "garbage");

  // Delete: gone for the server and for the CLI.
  ASSERT_TRUE(client->DeletePart("uploaded/torus").ok());
  EXPECT_TRUE(absl::IsNotFound(client->GetPart("uploaded/torus").status()));
  EXPECT_TRUE(absl::IsNotFound(client->DeletePart("uploaded/torus")));
  CliResult show = RunCli({"show", "uploaded/torus", "--db", db_}, dir_);
  EXPECT_EQ(show.exit_code, 1);

  EXPECT_EQ(server_.Stop(), 0) << server_.log();
  const std::string log = server_.log();
  EXPECT_TRUE(absl::StrContains(log, "IndexPart part=uploaded/torus OK")) << log;
  EXPECT_TRUE(absl::StrContains(log, "DeletePart part=uploaded/torus NOT_FOUND")) << log;
}

TEST_F(GrpcTest, BadRequestsGetTheirStatusAndTheServerKeepsServing) {
  StartServer({"--max-upload-mb", "1"});
  auto client = Client(server_.address());
  ASSERT_TRUE(client);
  auto expect = [](const absl::Status& s, absl::StatusCode code, const std::string& text) {
    EXPECT_EQ(s.code(), code) << s;
    EXPECT_TRUE(absl::StrContains(s.message(), text)) << s;
  };
  expect(client->GetPart("").status(), absl::StatusCode::kInvalidArgument, "part_id");
  expect(client->GetSymmetries("").status(), absl::StatusCode::kInvalidArgument, "part_id");
  expect(client->GetPart("no/such/part").status(), absl::StatusCode::kNotFound, "no/such/part");
  expect(client->GetSymmetries("no/such/part").status(), absl::StatusCode::kNotFound,
         "no/such/part");
  expect(client->DeletePart(""), absl::StatusCode::kInvalidArgument, "part_id");
  // A failed part has no detection.
  expect(client->GetSymmetries("garbage").status(), absl::StatusCode::kFailedPrecondition,
         "failed to index");

  RemoteSimilarQuery q;
  q.part_id = "no/such/part";
  expect(client->FindSimilarParts(q).status(), absl::StatusCode::kNotFound, "no/such/part");
  q.part_id = "freeform-c4";
  q.faces = {0, 999};
  expect(client->FindSimilarParts(q).status(), absl::StatusCode::kInvalidArgument, "face_ids");
  q.faces = {-1};
  expect(client->FindSimilarParts(q).status(), absl::StatusCode::kInvalidArgument, "face_ids");
  q.faces = {};
  q.min_score = 2;
  expect(client->FindSimilarParts(q).status(), absl::StatusCode::kInvalidArgument, "min_score");
  q.min_score = 0;
  q.top_k = -1;
  expect(client->FindSimilarParts(q).status(), absl::StatusCode::kInvalidArgument, "top_k");

  ListOptions list;
  list.page_token = "not-a-token";
  expect(client->ListParts(list).status(), absl::StatusCode::kInvalidArgument, "page_token");
  list = {};
  list.page_size = 5000;
  expect(client->ListParts(list).status(), absl::StatusCode::kInvalidArgument, "page_size");

  // Uploads: garbage, empty, without a part id, too large.
  expect(client->IndexPart("junk", "this is not a model at all", std::nullopt, false).status(),
         absl::StatusCode::kInvalidArgument, "data:");
  expect(client->IndexPart("junk", std::string(5000, '\0'), ModelFormat::kStep, false).status(),
         absl::StatusCode::kInvalidArgument, "data:");
  expect(client->IndexPart("junk", "", ModelFormat::kStep, false).status(),
         absl::StatusCode::kInvalidArgument, "empty");
  expect(client->IndexPart("", "abc", ModelFormat::kStep, false).status(),
         absl::StatusCode::kInvalidArgument, "part_id");
  expect(client->IndexPart("big", std::string(3 << 20, 'x'), ModelFormat::kStep, false,
                           256 << 10)
             .status(),
         absl::StatusCode::kResourceExhausted, "max-upload-mb");
  EXPECT_TRUE(absl::IsNotFound(client->GetPart("junk").status()));
  EXPECT_TRUE(absl::IsNotFound(client->GetPart("big").status()));
  // The same through the CLI: exit 1 and the status code named.
  testing::WriteFile(dir_ + "/junk.step", "ISO-10303-21;\nnot really\n");
  CliResult cli = RunCli(QueryArgs({"index", dir_ + "/junk.step", "--part-id", "junk"}), dir_);
  EXPECT_EQ(cli.exit_code, 1);
  EXPECT_TRUE(absl::StrContains(cli.err, "INVALID_ARGUMENT")) << cli.err;

  // Expired deadlines: an upload that cannot be detected in 50 ms.
  const int index_calls = LogLines(server_.log(), "IndexPart");
  ClientOptions fast;
  fast.deadline_s = 0.05;
  auto hurried = Client(server_.address(), fast);
  ASSERT_TRUE(hurried);
  expect(hurried->IndexFile("slow", Model("freeform-mirror-pair.brep"), true).status(),
         absl::StatusCode::kDeadlineExceeded, "");
  // gRPC rounds deadlines up to whole milliseconds, so a cached
  // GetSymmetries can beat a 1 us deadline on an idle machine: the expired
  // call is a similarity query, whose verification takes far longer.
  fast.deadline_s = 1e-6;
  auto expired = Client(server_.address(), fast);
  RemoteSimilarQuery torus;
  torus.part_id = "torus";
  expect(expired->FindSimilarParts(torus).status(), absl::StatusCode::kDeadlineExceeded, "");

  // Still serving, and nothing was stored by the failed calls.
  EXPECT_EQ(client->Health().value_or("?"), "SERVING");
  auto ok = client->GetSymmetries("torus");
  EXPECT_TRUE(ok.ok()) << ok.status();
  // The slow upload's handler may go on after the client's deadline; once
  // it has logged its end it can no longer store the part. (A call that
  // expired before reaching a handler logs nothing: the wait then just
  // ends at its deadline.)
  WaitUntil([&] { return LogLines(server_.log(), "IndexPart") > index_calls; },
            std::chrono::seconds(30));
  EXPECT_TRUE(absl::IsNotFound(client->GetPart("slow").status()));
  EXPECT_EQ(server_.Stop(), 0) << server_.log();
}

TEST_F(GrpcTest, RefusesNonLoopbackWithoutTls) {
  ServerProcess open;
  EXPECT_FALSE(open.Start(db_, ServeArgs(), dir_, "0.0.0.0:0"));
  EXPECT_EQ(open.exit_code(), 2);
  EXPECT_TRUE(absl::StrContains(open.log(), "not a loopback address")) << open.log();
  EXPECT_TRUE(absl::StrContains(open.log(), "--insecure")) << open.log();
  // Explicitly insecure: it serves.
  ServerProcess insecure;
  ASSERT_TRUE(insecure.Start(db_, ServeArgs({"--insecure"}), dir_, "0.0.0.0:0"))
      << insecure.log();
  auto client = Client(insecure.address());
  EXPECT_TRUE(client->GetPart("torus").ok());
  EXPECT_EQ(insecure.Stop(), 0);
}

TEST_F(GrpcTest, BearerTokens) {
  testing::WriteFile(dir_ + "/token", "s3cret-token-0123456789\n");
  fs::permissions(dir_ + "/token", fs::perms::owner_read | fs::perms::owner_write);
  StartServer({"--token-file", dir_ + "/token"});
  auto none = Client(server_.address());
  EXPECT_TRUE(absl::IsUnauthenticated(none->GetPart("torus").status()));
  EXPECT_TRUE(absl::IsUnauthenticated(none->GetSymmetries("torus").status()));
  EXPECT_TRUE(absl::IsUnauthenticated(none->DeletePart("torus")));
  EXPECT_TRUE(absl::IsUnauthenticated(
      none->IndexFile("x", Model("torus.brep"), false).status()));
  ClientOptions wrong;
  wrong.token = "s3cret-token-0123456788";
  auto bad = Client(server_.address(), wrong);
  EXPECT_TRUE(absl::IsUnauthenticated(bad->GetPart("torus").status()));
  ClientOptions right;
  right.token = "s3cret-token-0123456789";
  auto good = Client(server_.address(), right);
  EXPECT_TRUE(good->GetPart("torus").ok());
  // Health stays open to load balancers.
  EXPECT_EQ(none->Health().value_or("?"), "SERVING");
  // The part was not deleted by the unauthenticated call.
  EXPECT_TRUE(good->GetPart("torus").ok());
  CliResult cli = RunCli(QueryArgs({"part", "torus", "--token-file", dir_ + "/token"}), dir_);
  EXPECT_EQ(cli.exit_code, 0) << cli.err;
  cli = RunCli(QueryArgs({"part", "torus"}), dir_);
  EXPECT_EQ(cli.exit_code, 1);
  EXPECT_TRUE(absl::StrContains(cli.err, "UNAUTHENTICATED")) << cli.err;
  EXPECT_EQ(server_.Stop(), 0);
}

// openssl req/x509: a CA, a server certificate for localhost/127.0.0.1 and
// a client certificate, all signed by the CA.
bool MakeCertificates(const std::string& d) {
  const std::string script = absl::StrCat(
      "set -e; cd '", d, "';",
      "openssl req -x509 -newkey rsa:2048 -nodes -keyout ca.key -out ca.pem -days 2 "
      "-subj /CN=isodex-test-ca 2>/dev/null;",
      "openssl req -newkey rsa:2048 -nodes -keyout server.key -out server.csr "
      "-subj /CN=localhost 2>/dev/null;",
      "printf 'subjectAltName=DNS:localhost,IP:127.0.0.1\\n' > san.ext;",
      "openssl x509 -req -in server.csr -CA ca.pem -CAkey ca.key -CAcreateserial "
      "-out server.pem -days 2 -extfile san.ext 2>/dev/null;",
      "openssl req -newkey rsa:2048 -nodes -keyout client.key -out client.csr "
      "-subj /CN=isodex-test-client 2>/dev/null;",
      "openssl x509 -req -in client.csr -CA ca.pem -CAkey ca.key -CAcreateserial "
      "-out client.pem -days 2 2>/dev/null;",
      // A second CA whose client certificate the server must refuse.
      "openssl req -x509 -newkey rsa:2048 -nodes -keyout other.key -out other.pem -days 2 "
      "-subj /CN=intruder 2>/dev/null;",
      "chmod 600 *.key");
  return std::system(script.c_str()) == 0;
}

TEST_F(GrpcTest, MutualTlsRejectsClientsWithoutCertificate) {
  ASSERT_TRUE(MakeCertificates(dir_));
  StartServer({"--tls-cert", dir_ + "/server.pem", "--tls-key", dir_ + "/server.key",
               "--tls-client-ca", dir_ + "/ca.pem"});
  ClientOptions o;
  o.deadline_s = 5;
  // Plaintext to a TLS server: no answer.
  auto plain = Client(server_.address(), o);
  EXPECT_TRUE(absl::IsUnavailable(plain->GetPart("torus").status()));
  // TLS without a client certificate: refused in the handshake.
  o.tls_ca_file = dir_ + "/ca.pem";
  auto anonymous = Client(server_.address(), o);
  const absl::Status refused = anonymous->GetPart("torus").status();
  EXPECT_TRUE(absl::IsUnavailable(refused)) << refused;
  // A self-signed certificate of another CA: refused too.
  ClientOptions intruder = o;
  intruder.tls_cert_file = dir_ + "/other.pem";
  intruder.tls_key_file = dir_ + "/other.key";
  EXPECT_FALSE(Client(server_.address(), intruder)->GetPart("torus").ok());
  // With the CA's client certificate: served.
  o.tls_cert_file = dir_ + "/client.pem";
  o.tls_key_file = dir_ + "/client.key";
  auto trusted = Client(server_.address(), o);
  auto part = trusted->GetPart("torus");
  EXPECT_TRUE(part.ok()) << part.status();
  CliResult cli = RunCli(QueryArgs({"symmetries", "torus", "--tls-ca", dir_ + "/ca.pem",
                                    "--tls-cert", dir_ + "/client.pem", "--tls-key",
                                    dir_ + "/client.key"}),
                         dir_);
  EXPECT_EQ(cli.exit_code, 0) << cli.err;
  EXPECT_EQ(server_.Stop(), 0);
}

TEST_F(GrpcTest, ThirtyTwoClientsForThirtySeconds) {
  // Every client may have an upload queued: none is refused as busy.
  StartServer({"--quiet", "--upload-workers", "1", "--upload-queue", "32"});
  std::atomic<bool> done{false};
  long rss_early = 0, rss_max_late = 0;
  std::thread watcher([&] {
    const auto start = std::chrono::steady_clock::now();
    while (!done) {
      const double t =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const long rss = server_.RssKb();
      if (t > 5 && t < 6 && rss_early == 0) rss_early = rss;
      if (t > 15) rss_max_late = std::max(rss_max_late, rss);
      // The sampling period of the memory watch (not a wait for an event).
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
  });
  LoadOptions o;
  o.client.server = server_.address();
  o.clients = 32;
  o.duration_s = 30;
  o.w_symmetries = 4;
  o.w_get_part = 2;
  o.w_list = 1;
  o.w_similar = 0.3;
  o.w_unknown = 1;
  o.w_index = 0.05;
  o.upload_files = {Model("plate-with-hole.brep"), Model("torus.brep")};
  o.client.deadline_s = 120;  // uploads queue for the one upload worker
  o.pause_ms = 20;  // bounded CPU
  auto report = RunLoad(o);
  done = true;
  watcher.join();
  ASSERT_TRUE(report.ok()) << report.status();
  const std::string text = FormatLoadReport(*report);
  std::cout << text;
  EXPECT_EQ(report->failed, 0) << text;
  std::set<std::string> methods;
  for (const MethodStats& m : report->methods) {
    methods.insert(m.method);
    EXPECT_GT(m.ok, 0) << m.method;
  }
  EXPECT_EQ(methods.size(), 6u) << text;
  EXPECT_GT(report->calls, 500) << text;
  // Memory: bounded, and not growing through the second half.
  EXPECT_GT(rss_early, 0);
  EXPECT_LT(rss_max_late, 1024 * 1024) << "server RSS over 1 GiB";
  EXPECT_LT(rss_max_late, rss_early * 2 + 64 * 1024)
      << "RSS " << rss_early << " KiB at 5 s, " << rss_max_late << " KiB later";
  EXPECT_EQ(server_.Stop(), 0) << server_.log();
  auto store = SqliteStore::Open(db_);
  ASSERT_TRUE(store.ok()) << store.status();
  EXPECT_TRUE((*store)->CheckIntegrity().ok());
  // The uploads are stored and whole.
  auto up = (*store)->Get("loadtest/0/torus");
  if (up.ok()) {
    EXPECT_EQ(up->status, PartStatus::kIndexed);
  }
}

TEST_F(GrpcTest, ShutdownUnderLoadDrainsAndExitsCleanly) {
  StartServer({"--quiet", "--grace", "20", "--upload-queue", "16"});
  LoadOptions o;
  o.client.server = server_.address();
  o.client.deadline_s = 20;
  o.clients = 16;
  o.duration_s = 4;
  o.w_symmetries = 4;
  o.w_list = 1;
  o.w_index = 0.2;
  o.upload_files = {Model("torus.brep")};
  absl::StatusOr<LoadReport> report;
  std::thread load([&] { report = RunLoad(o); });
  // The load runs 1.5 s before the signal: the scenario under test is a
  // shutdown in the middle of a load (RunLoad reports nothing before it
  // ends, so there is no event to wait for).
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  const auto t0 = std::chrono::steady_clock::now();
  const int code = server_.Stop(30);
  const double stop_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  load.join();
  EXPECT_EQ(code, 0) << server_.log();
  EXPECT_LT(stop_s, 21) << "drained within the grace period";
  ASSERT_TRUE(report.ok()) << report.status();
  // Calls before the signal succeeded; after it, the only failures are
  // refusals: UNAVAILABLE (shutting down, or no server any more), or
  // CANCELLED for a call the transport took as it closed, before any
  // handler ran. Calls whose handler ran all finished (grace 20 s).
  int64_t ok = 0;
  for (const MethodStats& m : report->methods) {
    ok += m.ok;
    for (const auto& [c, n] : m.errors)
      EXPECT_TRUE(c == "UNAVAILABLE" || c == "CANCELLED")
          << m.method << ": " << n << " x " << c << " " << m.first_error;
  }
  EXPECT_GT(ok, 100);
  const std::string log = server_.log();
  EXPECT_TRUE(absl::StrContains(log, "SIGTERM: draining")) << log;
  EXPECT_TRUE(absl::StrContains(log, "stopped")) << log;
  auto store = SqliteStore::Open(db_);
  ASSERT_TRUE(store.ok());
  EXPECT_TRUE((*store)->CheckIntegrity().ok());
}

TEST_F(GrpcTest, LoadQueriesASampleOfThePartsWhenAsked) {
  StartServer({"--quiet"});
  LoadOptions o;
  o.client.server = server_.address();
  o.clients = 1;
  o.duration_s = 0.5;
  auto all = RunLoad(o);
  ASSERT_TRUE(all.ok()) << all.status();
  ASSERT_GT(all->parts, 2) << "the fixture store holds more than two parts";
  o.sample_parts = 2;
  auto sample = RunLoad(o);
  ASSERT_TRUE(sample.ok()) << sample.status();
  EXPECT_EQ(sample->parts, 2);
  EXPECT_EQ(sample->failed, 0);
  o.sample_parts = static_cast<int32_t>(all->parts) + 5;  // more than there are: all of them
  auto more = RunLoad(o);
  ASSERT_TRUE(more.ok()) << more.status();
  EXPECT_EQ(more->parts, all->parts);
  EXPECT_EQ(server_.Stop(), 0) << server_.log();
}

}  // namespace
}  // namespace isodex

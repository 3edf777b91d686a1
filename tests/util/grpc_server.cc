#include "tests/util/grpc_server.h"

#include <signal.h>

#include <chrono>
#include <filesystem>
#include <fstream>

#include "storage/sqlite_store.h"
#include "tests/util/cli_process.h"
#include "tests/util/wait.h"

namespace isodex::testing {
namespace {
namespace fs = std::filesystem;
using Seconds = std::chrono::duration<double>;
}  // namespace

std::string TestDir(const std::string& name) {
  const std::string dir = std::string(ISODEX_BINARY_DIR) + "/grpc-tests/" + name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

bool CopyFixtureStore(const std::string& path) {
  SqliteStoreOptions ro;
  ro.read_only = true;
  ro.create = false;
  auto src = SqliteStore::Open(std::string(kFixtureDir) + "/store.db", ro);
  if (!src.ok()) return false;
  fs::remove(path);
  auto dst = SqliteStore::Open(path);
  if (!dst.ok()) return false;
  ListOptions list;
  list.page_size = kMaxPageSize;
  do {
    auto page = (*src)->List(list);
    if (!page.ok()) return false;
    for (const PartSummary& s : page->parts) {
      auto r = (*src)->Get(s.part_id);
      if (!r.ok() || !(*dst)->Put(*r).ok()) return false;
    }
    list.page_token = page->next_page_token;
  } while (!list.page_token.empty());
  return true;
}

ServerProcess::~ServerProcess() {
  if (pid_ > 0) {
    ::kill(pid_, SIGKILL);
    WaitForExit(pid_, std::chrono::seconds(10));
  }
}

bool ServerProcess::Start(const std::string& db, const std::vector<std::string>& extra,
                          const std::string& dir, const std::string& listen) {
  const std::string port_file = dir + "/port";
  fs::remove(port_file);
  err_path_ = dir + "/server.log";
  std::vector<std::string> args = {"serve", "--db",        db,       "--listen",
                                   listen,  "--port-file", port_file};
  args.insert(args.end(), extra.begin(), extra.end());
  pid_ = SpawnCli(args, dir + "/server.out", err_path_);
  // Serving once the port file holds a whole line; or the server exited.
  bool exited = false;
  const bool ready = WaitUntil(
      [&] {
        const int code = WaitForExit(pid_, Seconds(0));
        if (code != kStillRunning) {
          exit_code_ = code;
          exited = true;
          return true;
        }
        const std::string text = ReadAll(port_file);
        if (text.empty() || text.back() != '\n') return false;
        port_ = std::stoi(text);
        return true;
      },
      std::chrono::seconds(60), std::chrono::milliseconds(20));
  if (exited) pid_ = -1;
  return ready && !exited;
}

std::string ServerProcess::address() const { return "127.0.0.1:" + std::to_string(port_); }

int ServerProcess::Stop(double timeout_s) {
  if (pid_ <= 0) return exit_code_;
  ::kill(pid_, SIGTERM);
  return Wait(timeout_s);
}

int ServerProcess::Wait(double timeout_s) {
  if (pid_ <= 0) return exit_code_;
  int code = WaitForExit(pid_, Seconds(timeout_s));
  if (code == kStillRunning) {
    ::kill(pid_, SIGKILL);
    WaitForExit(pid_, std::chrono::seconds(10));
    code = -1;
  }
  pid_ = -1;
  exit_code_ = code;
  return code;
}

long ServerProcess::RssKb() const {
  if (pid_ <= 0) return 0;
  std::ifstream in("/proc/" + std::to_string(pid_) + "/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  return 0;
}

}  // namespace isodex::testing

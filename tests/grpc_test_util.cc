#include "tests/grpc_test_util.h"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "storage/sqlite_store.h"
#include "tests/cli_process.h"

namespace isodex::testing {
namespace {
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// Waits for `pid` up to timeout_s; the exit code, 128 + signal, or -1.
int WaitFor(pid_t pid, double timeout_s) {
  const auto until = Clock::now() + std::chrono::duration<double>(timeout_s);
  while (true) {
    int status = 0;
    const pid_t r = ::waitpid(pid, &status, WNOHANG);
    if (r == pid) {
      if (WIFEXITED(status)) return WEXITSTATUS(status);
      if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
      return -1;
    }
    if (r < 0) return -1;
    if (Clock::now() >= until) return -2;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

}  // namespace

const std::vector<std::string>& FastSampling() {
  static const std::vector<std::string> v = {"--target-points", "400", "--pairing-samples",
                                             "150", "--seed", "7"};
  return v;
}

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void WriteFile(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << bytes;
}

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

CliResult RunCli(const std::vector<std::string>& args, const std::string& work_dir) {
  static int n = 0;
  const std::string base = work_dir + "/cli-" + std::to_string(++n);
  const pid_t pid = SpawnCli(args, base + ".out", base + ".err");
  CliResult r;
  r.exit_code = WaitFor(pid, 600);
  r.out = ReadAll(base + ".out");
  r.err = ReadAll(base + ".err");
  return r;
}

ServerProcess::~ServerProcess() {
  if (pid_ > 0) {
    ::kill(pid_, SIGKILL);
    WaitFor(pid_, 10);
  }
}

bool ServerProcess::Start(const std::string& db, const std::vector<std::string>& extra,
                          const std::string& dir, const std::string& listen) {
  const std::string port_file = dir + "/port";
  fs::remove(port_file);
  err_path_ = dir + "/server.log";
  std::vector<std::string> args = {"serve", "--db", db, "--listen", listen, "--port-file",
                                   port_file};
  args.insert(args.end(), extra.begin(), extra.end());
  pid_ = SpawnCli(args, dir + "/server.out", err_path_);
  const auto until = Clock::now() + std::chrono::seconds(60);
  while (Clock::now() < until) {
    int status = 0;
    if (::waitpid(pid_, &status, WNOHANG) == pid_) {
      exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      pid_ = -1;
      return false;
    }
    const std::string text = ReadAll(port_file);
    if (!text.empty() && text.back() == '\n') {
      port_ = std::stoi(text);
      return true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

std::string ServerProcess::address() const { return "127.0.0.1:" + std::to_string(port_); }

int ServerProcess::Stop(double timeout_s) {
  if (pid_ <= 0) return exit_code_;
  ::kill(pid_, SIGTERM);
  return Wait(timeout_s);
}

int ServerProcess::Wait(double timeout_s) {
  if (pid_ <= 0) return exit_code_;
  int code = WaitFor(pid_, timeout_s);
  if (code == -2) {
    ::kill(pid_, SIGKILL);
    WaitFor(pid_, 10);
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

#include "tests/util/cli_process.h"

#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>

#include "absl/strings/str_cat.h"
#include "tests/util/files.h"
#include "tests/util/wait.h"

namespace isodex::testing {

pid_t SpawnCli(const std::vector<std::string>& args, const std::string& out_path,
               const std::string& err_path) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    FILE* out = std::fopen(out_path.c_str(), "w");
    FILE* err = std::fopen(err_path.c_str(), "w");
    if (!out || !err) ::_exit(120);
    ::dup2(::fileno(out), 1);
    ::dup2(::fileno(err), 2);
    std::vector<char*> argv;
    argv.push_back(const_cast<char*>(kCli));
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(kCli, argv.data());
    ::_exit(127);
  }
  return pid;
}

CliResult RunCli(const std::vector<std::string>& args, const std::string& work_dir) {
  static std::atomic<int> n{0};
  const std::string base = absl::StrCat(work_dir, "/cli-", ::getpid(), "-", ++n);
  const pid_t pid = SpawnCli(args, base + ".out", base + ".err");
  CliResult r;
  r.exit_code = WaitForExit(pid, std::chrono::seconds(600));
  if (r.exit_code == kStillRunning) {
    ::kill(pid, SIGKILL);
    WaitForExit(pid, std::chrono::seconds(10));
    r.exit_code = -1;
  }
  r.out = ReadAll(base + ".out");
  r.err = ReadAll(base + ".err");
  return r;
}

std::string Describe(const std::vector<std::string>& args, const CliResult& r) {
  std::string cmd = "isodex";
  for (const std::string& a : args) absl::StrAppend(&cmd, " ", a);
  return absl::StrCat(cmd, "\nexit ", r.exit_code, "\nstdout:\n", r.out, "\nstderr:\n", r.err);
}

const std::vector<std::string>& FastSampling() {
  static const std::vector<std::string> v = {"--target-points", "400", "--pairing-samples", "150",
                                             "--seed",          "7"};
  return v;
}

std::vector<std::string> Concat(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

}  // namespace isodex::testing

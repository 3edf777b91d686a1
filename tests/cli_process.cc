#include "tests/cli_process.h"

#include <unistd.h>

#include <cstdio>

namespace isodex::testing {

pid_t SpawnCli(const std::vector<std::string>& args, const std::string& out_path,
               const std::string& err_path) {
  static const char kCli[] = ISODEX_BINARY_DIR "/bin/isodex";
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

}  // namespace isodex::testing

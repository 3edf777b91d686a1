// Helpers of the gRPC service tests: a copy of the fixture store and an
// `isodex serve` subprocess on a free loopback port.
#ifndef ISODEX_TESTS_UTIL_GRPC_SERVER_H_
#define ISODEX_TESTS_UTIL_GRPC_SERVER_H_

#include <sys/types.h>

#include <string>
#include <vector>

#include "tests/util/files.h"

namespace isodex::testing {

// Written by tests/grpc_store.sh (ctest fixture grpc_store).
inline constexpr char kFixtureDir[] = ISODEX_BINARY_DIR "/grpc-fixture";

// A fresh directory for one test under the build tree.
std::string TestDir(const std::string& name);

// Copies the fixture store to `path` (record by record); false on error.
bool CopyFixtureStore(const std::string& path);

// `isodex serve --db DB --listen 127.0.0.1:0 --port-file ... EXTRA...`.
class ServerProcess {
 public:
  ~ServerProcess();
  // Starts it and waits (up to 60 s) until it serves; false if it exited
  // first (exit_code() then holds its code).
  bool Start(const std::string& db, const std::vector<std::string>& extra, const std::string& dir,
             const std::string& listen = "127.0.0.1:0");
  std::string address() const;  // 127.0.0.1:PORT
  int port() const { return port_; }
  pid_t pid() const { return pid_; }
  // SIGTERM, then waits up to `timeout_s`; returns the exit code, or -1
  // if it did not exit (it is then killed), or 128 + signal.
  int Stop(double timeout_s = 30.0);
  // Waits for an exit started elsewhere.
  int Wait(double timeout_s);
  bool running() const { return pid_ > 0; }
  int exit_code() const { return exit_code_; }
  std::string log() const { return ReadAll(err_path_); }
  // Resident set size of the server process, KiB (0 when unknown).
  long RssKb() const;

 private:
  pid_t pid_ = -1;
  int port_ = 0;
  int exit_code_ = -1;
  std::string err_path_;
};

}  // namespace isodex::testing

#endif  // ISODEX_TESTS_UTIL_GRPC_SERVER_H_

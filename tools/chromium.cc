#include "tools/chromium.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"

namespace isodex::cli {
namespace {

namespace fs = std::filesystem;

bool Executable(const std::string& path) { return ::access(path.c_str(), X_OK) == 0; }

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The last `n` non-empty lines of `text` that are not D-Bus noise.
std::string Tail(const std::string& text, int n) {
  std::vector<std::string> lines;
  for (absl::string_view line : absl::StrSplit(text, '\n')) {
    if (line.empty() || line.find("dbus") != absl::string_view::npos) continue;
    lines.emplace_back(line);
  }
  std::string out;
  for (size_t i = lines.size() > static_cast<size_t>(n) ? lines.size() - n : 0; i < lines.size(); ++i)
    absl::StrAppend(&out, out.empty() ? "" : "\n", lines[i]);
  return out;
}

class TempDir {
 public:
  TempDir() {
    const char* base = std::getenv("TMPDIR");
    std::string pattern = absl::StrCat(base && *base ? base : "/tmp", "/isodex-chromium-XXXXXX");
    std::vector<char> buf(pattern.begin(), pattern.end());
    buf.push_back('\0');
    if (::mkdtemp(buf.data())) path_ = buf.data();
  }
  ~TempDir() {
    if (path_.empty()) return;
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// Runs the browser with `extra` arguments and `url`; its stdout goes to
// `stdout_path`. Error on a failed start, a timeout or a non-zero exit.
absl::Status Run(const std::string& url, const std::vector<std::string>& extra,
                 const ChromiumOptions& options, const std::string& stdout_path) {
  absl::StatusOr<std::string> binary = FindChromium(options.binary);
  if (!binary.ok()) return binary.status();
  TempDir tmp;
  if (tmp.path().empty()) return absl::UnavailableError("cannot create a temporary directory");
  const std::string log_path = tmp.path() + "/stderr.log";
  std::vector<std::string> args = {
      *binary,
      "--headless",
      "--use-angle=swiftshader",
      "--enable-unsafe-swiftshader",
      "--ignore-gpu-blocklist",
      "--hide-scrollbars",
      "--mute-audio",
      "--no-first-run",
      "--no-default-browser-check",
      "--disable-extensions",
      "--disable-background-networking",
      "--disable-component-update",
      "--disable-sync",
      "--allow-file-access-from-files",
      absl::StrCat("--user-data-dir=", tmp.path(), "/profile"),
      absl::StrCat("--window-size=", options.width, ",", options.height),
  };
  if (::geteuid() == 0) args.push_back("--no-sandbox");  // the sandbox refuses root
  for (const std::string& a : extra) args.push_back(a);
  args.push_back(url);

  const pid_t pid = ::fork();
  if (pid < 0) return absl::UnavailableError("cannot start chromium: fork failed");
  if (pid == 0) {
    ::setpgid(0, 0);
    const int out = ::open(stdout_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int err = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int in = ::open("/dev/null", O_RDONLY);
    if (out < 0 || err < 0 || in < 0) ::_exit(126);
    ::dup2(in, 0);
    ::dup2(out, 1);
    ::dup2(err, 2);
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  ::setpgid(pid, pid);
  const auto start = std::chrono::steady_clock::now();
  int status = 0;
  while (true) {
    const pid_t r = ::waitpid(pid, &status, WNOHANG);
    if (r == pid) break;
    if (r < 0) return absl::InternalError("waitpid failed on chromium");
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (options.timeout_s > 0 && elapsed > options.timeout_s) {
      ::kill(-pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      return absl::DeadlineExceededError(
          absl::StrCat("chromium did not finish within ", options.timeout_s, " s on ", url));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ::kill(-pid, SIGKILL);  // helpers left behind, if any
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    const std::string why = WIFEXITED(status) ? absl::StrCat("exited with code ", WEXITSTATUS(status))
                                              : absl::StrCat("died on signal ", WTERMSIG(status));
    return absl::InternalError(absl::StrCat("chromium ", why, " on ", url, ": ",
                                            Tail(ReadAll(log_path), 3)));
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<std::string> FindChromium(const std::string& requested) {
  std::vector<std::string> candidates;
  if (!requested.empty()) {
    if (Executable(requested)) return requested;
    return absl::NotFoundError(absl::StrCat("--chromium ", requested, " is not an executable"));
  }
  if (const char* env = std::getenv("ISODEX_CHROMIUM"); env && *env) {
    if (Executable(env)) return std::string(env);
    return absl::NotFoundError(absl::StrCat("ISODEX_CHROMIUM=", env, " is not an executable"));
  }
  const char* path = std::getenv("PATH");
  for (absl::string_view dir : absl::StrSplit(path ? path : "/usr/bin:/bin", ':'))
    for (const char* name : {"chromium", "chromium-browser"}) {
      const std::string p = absl::StrCat(dir.empty() ? "." : dir, "/", name);
      if (Executable(p)) return p;
    }
  return absl::NotFoundError(
      "no chromium found on PATH (install Debian's chromium package, or set ISODEX_CHROMIUM)");
}

absl::Status ChromiumScreenshot(const std::string& url, const std::string& png_path,
                                const ChromiumOptions& options) {
  std::error_code ec;
  const fs::path target = fs::absolute(png_path, ec);
  TempDir tmp;
  if (tmp.path().empty()) return absl::UnavailableError("cannot create a temporary directory");
  // Chromium writes the file itself; give it a fresh path and move it, so
  // a failed run never leaves a stale picture at png_path.
  const std::string shot = tmp.path() + "/screenshot.png";
  if (absl::Status s = Run(url, {absl::StrCat("--screenshot=", shot)}, options,
                           tmp.path() + "/stdout.txt");
      !s.ok())
    return s;
  if (!fs::exists(shot) || fs::file_size(shot) < 8)
    return absl::InternalError(absl::StrCat("chromium wrote no screenshot of ", url));
  fs::copy_file(shot, target, fs::copy_options::overwrite_existing, ec);
  if (ec) return absl::PermissionDeniedError(absl::StrCat(png_path, ": ", ec.message()));
  return absl::OkStatus();
}

absl::StatusOr<std::string> ChromiumDumpDom(const std::string& url, const ChromiumOptions& options) {
  TempDir tmp;
  if (tmp.path().empty()) return absl::UnavailableError("cannot create a temporary directory");
  const std::string out = tmp.path() + "/dom.html";
  if (absl::Status s = Run(url, {"--dump-dom"}, options, out); !s.ok()) return s;
  return ReadAll(out);
}

std::string FileUrl(const std::string& path) {
  std::error_code ec;
  const std::string abs = fs::absolute(path, ec).lexically_normal().string();
  std::string url = "file://";
  for (unsigned char c : abs) {
    if (std::isalnum(c) || c == '/' || c == '-' || c == '_' || c == '.' || c == '~')
      url.push_back(static_cast<char>(c));
    else
      absl::StrAppend(&url, "%", absl::Hex(c, absl::kZeroPad2));
  }
  return url;
}

}  // namespace isodex::cli

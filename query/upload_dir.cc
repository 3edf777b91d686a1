#include "query/upload_dir.h"

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "core/status_macros.h"

namespace isodex {
namespace {

namespace fs = std::filesystem;
constexpr char kPrefix[] = "isodex-serve-";

// The PID of an upload directory's name, 0 when it is not one.
pid_t OwnerPid(std::string_view name) {
  const std::string_view prefix = kPrefix;
  if (name.substr(0, prefix.size()) != prefix) return 0;
  name.remove_prefix(prefix.size());
  const std::string_view digits = name.substr(0, name.find('-'));
  int64_t pid = 0;
  if (!absl::SimpleAtoi(Sv(digits), &pid) || pid <= 0) return 0;
  return static_cast<pid_t>(pid);
}

bool Runs(pid_t pid) { return ::kill(pid, 0) == 0 || errno == EPERM; }

bool WriteAll(int fd, std::string_view data) {
  while (!data.empty()) {
    const ssize_t n = ::write(fd, data.data(), data.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    data.remove_prefix(static_cast<size_t>(n));
  }
  return true;
}

}  // namespace

UploadFile::~UploadFile() {
  if (!path_.empty()) ::unlink(path_.c_str());
}

std::string UploadRoot(const std::string& root) {
  if (!root.empty()) return root;
  const char* tmp = std::getenv("TMPDIR");
  return tmp != nullptr && tmp[0] != '\0' ? std::string(tmp) : std::string("/tmp");
}

int RemoveDeadUploadDirs(const std::string& root) {
  DIR* dir = ::opendir(root.c_str());
  if (dir == nullptr) return 0;
  int removed = 0;
  while (const dirent* e = ::readdir(dir)) {
    const pid_t pid = OwnerPid(e->d_name);
    if (pid == 0 || pid == ::getpid() || Runs(pid)) continue;
    const std::string path = absl::StrCat(root, "/", e->d_name);
    struct stat st;
    if (::lstat(path.c_str(), &st) != 0 || !S_ISDIR(st.st_mode) || st.st_uid != ::geteuid())
      continue;
    std::error_code ec;
    fs::remove_all(path, ec);  // does not follow symlinks
    if (!ec) ++removed;
  }
  ::closedir(dir);
  return removed;
}

absl::StatusOr<std::unique_ptr<UploadDir>> UploadDir::Create(const std::string& root) {
  const std::string base = UploadRoot(root);
  RemoveDeadUploadDirs(base);
  std::string name = absl::StrCat(base, "/", kPrefix, ::getpid(), "-XXXXXX");
  if (::mkdtemp(name.data()) == nullptr)
    return absl::UnavailableError(
        absl::StrCat("cannot make the upload directory under ", base, ": ", std::strerror(errno)));
  return std::unique_ptr<UploadDir>(new UploadDir(std::move(name)));
}

UploadDir::~UploadDir() {
  std::error_code ec;
  fs::remove_all(path_, ec);
}

absl::StatusOr<UploadFile> UploadDir::Write(std::string_view data, const std::string& extension) {
  for (int attempt = 0; attempt < 100; ++attempt) {
    std::string path = absl::StrCat(path_, "/upload-", counter_.fetch_add(1), extension);
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0600);
    if (fd < 0) {
      if (errno == EEXIST) continue;  // taken: never write through it
      return absl::UnavailableError(
          absl::StrCat("cannot store the upload on the server: ", std::strerror(errno)));
    }
    UploadFile file(std::move(path));
    const bool written = WriteAll(fd, data);
    const bool closed = ::close(fd) == 0;
    if (!written || !closed)
      return absl::UnavailableError(
          absl::StrCat("cannot store the upload on the server: ", std::strerror(errno)));
    return file;
  }
  return absl::UnavailableError("cannot store the upload on the server: no free file name");
}

}  // namespace isodex

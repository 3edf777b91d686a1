// The server's private directory for uploaded models while their detector
// runs (the launcher reads them by path). Other local users can neither
// list it nor plant files in it: it is made by mkdtemp (mode 0700, an
// unpredictable name), each file is created new (O_CREAT | O_EXCL |
// O_NOFOLLOW, mode 0600) and removed when its call ends. No gRPC type.
#ifndef ISODEX_QUERY_UPLOAD_DIR_H_
#define ISODEX_QUERY_UPLOAD_DIR_H_

#include <atomic>
#include <memory>
#include <string>
#include <string_view>

#include "absl/status/statusor.h"

namespace isodex {

// One uploaded file; removed on destruction. Move-only.
class UploadFile {
 public:
  explicit UploadFile(std::string path) : path_(std::move(path)) {}
  UploadFile(UploadFile&& other) noexcept : path_(std::move(other.path_)) { other.path_.clear(); }
  UploadFile& operator=(UploadFile&&) = delete;
  ~UploadFile();
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

class UploadDir {
 public:
  // Removes the upload directories of servers that no longer run
  // (RemoveDeadUploadDirs), then makes $ROOT/isodex-serve-PID-XXXXXX with
  // mode 0700. `root` empty: $TMPDIR, else /tmp. Unavailable naming the
  // directory when it cannot be made.
  static absl::StatusOr<std::unique_ptr<UploadDir>> Create(const std::string& root = "");
  // Removes the directory and what is left in it.
  ~UploadDir();
  UploadDir(const UploadDir&) = delete;
  UploadDir& operator=(const UploadDir&) = delete;

  // Writes `data` to a new file upload-N`extension` (".step", or "") of
  // the directory. A name taken by anything (a file, a planted symlink) is
  // never opened: the next number is tried. Unavailable, without the
  // server's paths in the message, when no file can be written.
  absl::StatusOr<UploadFile> Write(std::string_view data, const std::string& extension);

  const std::string& path() const { return path_; }

 private:
  explicit UploadDir(std::string path) : path_(std::move(path)) {}
  std::string path_;
  std::atomic<int64_t> counter_{0};
};

// The directory uploads go under: `root`, else $TMPDIR, else /tmp.
std::string UploadRoot(const std::string& root = "");

// Removes the directories isodex-serve-PID-* (and isodex-serve-PID, of
// older servers) directly under `root` that belong to this user and whose
// PID no longer runs; returns how many it removed. Symlinks and others'
// directories are left alone.
int RemoveDeadUploadDirs(const std::string& root);

}  // namespace isodex

#endif  // ISODEX_QUERY_UPLOAD_DIR_H_

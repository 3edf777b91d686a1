// Files and scratch directories for tests: whole-file reads and writes,
// fresh temporary directories.
#ifndef ISODEX_TESTS_UTIL_FILES_H_
#define ISODEX_TESTS_UTIL_FILES_H_

#include <string>

#include "absl/status/statusor.h"

namespace isodex::testing {

// The bytes of the file at `path`; NotFound (naming the path) when it
// cannot be opened.
absl::StatusOr<std::string> ReadFile(const std::string& path);

// The bytes of the file at `path`, or "" when it cannot be opened (a log
// or port file that does not exist yet reads as empty).
std::string ReadAll(const std::string& path);

// Replaces the file at `path` with `bytes`, creating missing parent
// directories. Failures show up when the test reads the file back.
void WriteFile(const std::string& path, const std::string& bytes);

// A new directory $TMPDIR/isodex-TAG-XXXXXX (mkdtemp); "" on failure.
std::string MakeTempDir(const std::string& tag);

// A MakeTempDir directory removed with its contents on destruction.
class TempDir {
 public:
  explicit TempDir(const std::string& tag = "test");
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const std::string& path() const { return path_; }
  // path() + "/" + name.
  std::string operator/(const std::string& name) const;

 private:
  std::string path_;
};

}  // namespace isodex::testing

#endif  // ISODEX_TESTS_UTIL_FILES_H_

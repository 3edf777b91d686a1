#include "storage/file_write.h"

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <system_error>

#include "absl/strings/str_cat.h"

namespace isodex {
namespace {

namespace fs = std::filesystem;

absl::Status WriteDirect(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  if (!out) return absl::InvalidArgumentError(absl::StrCat(path, ": cannot open for writing"));
  out << text;
  out.flush();
  if (!out) return absl::DataLossError(absl::StrCat(path, ": write failed"));
  return absl::OkStatus();
}

}  // namespace

absl::Status WriteFileWhole(const std::string& path, const std::string& text) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);  // follows links
  std::string target = path;
  if (fs::exists(st)) {
    if (fs::is_directory(st))
      return absl::InvalidArgumentError(absl::StrCat(path, ": is a directory"));
    if (!fs::is_regular_file(st)) return WriteDirect(path, text);
    if (fs::is_symlink(fs::symlink_status(path, ec))) {
      const fs::path real = fs::canonical(path, ec);
      if (ec)
        return absl::InvalidArgumentError(
            absl::StrCat(path, ": cannot resolve the link: ", ec.message()));
      target = real.string();
    }
  }
  const std::string tmp = absl::StrCat(target, ".tmp.", getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) return absl::InvalidArgumentError(absl::StrCat(path, ": cannot open for writing"));
    out << text;
    out.flush();
    if (!out) {
      std::remove(tmp.c_str());
      return absl::DataLossError(absl::StrCat(path, ": write failed (disk full?)"));
    }
  }
  fs::rename(tmp, target, ec);
  if (ec) {
    std::remove(tmp.c_str());
    return absl::InvalidArgumentError(absl::StrCat(path, ": cannot write: ", ec.message()));
  }
  return absl::OkStatus();
}

}  // namespace isodex

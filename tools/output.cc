#include "tools/output.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <unistd.h>

#include "absl/strings/str_cat.h"

namespace isodex::cli {

absl::Status WriteText(const std::string& target, const std::string& text) {
  if (target == "-") {
    std::cout << text;
    std::cout.flush();
    return std::cout ? absl::OkStatus() : absl::UnavailableError("cannot write to stdout");
  }
  const std::string tmp = absl::StrCat(target, ".tmp.", getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) return absl::InvalidArgumentError(absl::StrCat(target, ": cannot open for writing"));
    out << text;
    out.flush();
    if (!out) {
      std::remove(tmp.c_str());
      return absl::DataLossError(absl::StrCat(target, ": write failed (disk full?)"));
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, target, ec);
  if (ec) {
    std::remove(tmp.c_str());
    return absl::InvalidArgumentError(absl::StrCat(target, ": cannot write: ", ec.message()));
  }
  return absl::OkStatus();
}

}  // namespace isodex::cli

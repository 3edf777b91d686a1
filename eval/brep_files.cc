#include "eval/brep_files.h"

#include <algorithm>
#include <system_error>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "core/status_macros.h"

namespace isodex::cli {

absl::StatusOr<std::vector<std::filesystem::path>> BrepFiles(const std::filesystem::path& dir,
                                                             std::string_view what,
                                                             std::string_view family) {
  std::vector<std::filesystem::path> files;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec))
    if (e.path().extension() == ".brep" || e.path().extension() == ".step")
      files.push_back(e.path());
  if (ec || files.empty())
    return absl::InvalidArgumentError(absl::StrCat(dir.string(), ": no .brep or .step ", Sv(what),
                                                   " (run isodex generate ", dir.string(),
                                                   " --family ", Sv(family), ")"));
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace isodex::cli

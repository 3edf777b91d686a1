// The models of a generated set: the NAME.brep (and NAME.step) files of a
// folder that `isodex generate` wrote, for the scorers.
#ifndef ISODEX_EVAL_BREP_FILES_H_
#define ISODEX_EVAL_BREP_FILES_H_

#include <filesystem>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"

namespace isodex::cli {

// The .brep and .step files directly in `dir`, sorted. InvalidArgument
// when there is none or `dir` cannot be read: "DIR: no .brep or .step WHAT
// (run isodex generate DIR --family FAMILY)".
absl::StatusOr<std::vector<std::filesystem::path>> BrepFiles(const std::filesystem::path& dir,
                                                             std::string_view what,
                                                             std::string_view family);

}  // namespace isodex::cli

#endif  // ISODEX_EVAL_BREP_FILES_H_

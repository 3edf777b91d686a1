// Writing command output: JSON to a file or stdout.
#ifndef ISODEX_TOOLS_OUTPUT_H_
#define ISODEX_TOOLS_OUTPUT_H_

#include <string>

#include "absl/status/status.h"

namespace isodex::cli {

// Writes `text` to `target`: "-" is stdout, anything else a file path
// (written to a temporary file beside it, then renamed, so a reader never
// sees half a file). Errors name the path.
absl::Status WriteText(const std::string& target, const std::string& text);

}  // namespace isodex::cli

#endif  // ISODEX_TOOLS_OUTPUT_H_

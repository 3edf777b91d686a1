// Writing command output: JSON to a file or stdout, errors to stderr.
#ifndef ISODEX_TOOLS_OUTPUT_H_
#define ISODEX_TOOLS_OUTPUT_H_

#include <string>

#include "absl/status/status.h"

namespace isodex::cli {

// Writes `text` to `target`: "-" is stdout, anything else a file path
// (written to a temporary file beside it, then renamed, so a reader never
// sees half a file). Errors name the path.
absl::Status WriteText(const std::string& target, const std::string& text);

// Prints "isodex <command>: <message>" to stderr.
void PrintError(const std::string& command, const absl::Status& status);

}  // namespace isodex::cli

#endif  // ISODEX_TOOLS_OUTPUT_H_

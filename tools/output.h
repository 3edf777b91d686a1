// Writing command output: JSON to a file or stdout.
#ifndef ISODEX_TOOLS_OUTPUT_H_
#define ISODEX_TOOLS_OUTPUT_H_

#include <string>

#include "absl/status/status.h"

namespace isodex::cli {

// Writes `text` to `target`: "-" is stdout, anything else a path
// (WriteFileWhole, storage/file_write.h: a regular file is written to a
// temporary file beside it, then renamed, so a reader never sees half of
// it; /dev/null, a FIFO or a device is written to directly). Errors name
// the path.
absl::Status WriteText(const std::string& target, const std::string& text);

}  // namespace isodex::cli

#endif  // ISODEX_TOOLS_OUTPUT_H_

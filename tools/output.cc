#include "tools/output.h"

#include <iostream>

#include "storage/file_write.h"

namespace isodex::cli {

absl::Status WriteText(const std::string& target, const std::string& text) {
  if (target == "-") {
    std::cout << text;
    std::cout.flush();
    return std::cout ? absl::OkStatus() : absl::UnavailableError("cannot write to stdout");
  }
  return WriteFileWhole(target, text);
}

}  // namespace isodex::cli

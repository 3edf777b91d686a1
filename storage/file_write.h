// Writing a small file whole (command output, a server's port file) so
// that a reader never sees half of it, without clobbering what the path
// names when it is not a regular file.
#ifndef ISODEX_STORAGE_FILE_WRITE_H_
#define ISODEX_STORAGE_FILE_WRITE_H_

#include <string>

#include "absl/status/status.h"

namespace isodex {

// Writes `text` to `path`:
//   - a regular file, or a path that does not exist: into a temporary file
//     beside it, then renamed over it;
//   - a symbolic link: the same for the file it resolves to (the link
//     stays a link);
//   - an existing device, FIFO or socket (/dev/null, /dev/stdout, a
//     pipe): written to directly. Renaming over them would replace the
//     node with a regular file (as root, /dev/null itself).
// A directory is refused. Errors name the path and the reason.
absl::Status WriteFileWhole(const std::string& path, const std::string& text);

}  // namespace isodex

#endif  // ISODEX_STORAGE_FILE_WRITE_H_

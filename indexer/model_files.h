// Which files a batch indexes and under which part ids: model files found
// by walking directories, or the rows of a CSV manifest (part id, file
// path) as PLM systems export them. No file content is read here.
#ifndef ISODEX_INDEXER_MODEL_FILES_H_
#define ISODEX_INDEXER_MODEL_FILES_H_

#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"

namespace isodex {

// One model to index.
struct ModelJob {
  std::string part_id;  // the store key
  std::string path;     // absolute, lexically normal
};

enum class PartIdMode {
  // The path relative to the root it was found under, extension removed,
  // '/' separators: ROOT/occ/bottle.brep -> "occ/bottle". A file given
  // directly as a root gets its stem.
  kRelativePath,
  // The file name without its extension: ROOT/occ/bottle.brep -> "bottle".
  kStem,
};

// True for the model extensions, in any case: .step .stp .iges .igs .brep
// .brp.
bool IsModelFileName(std::string_view name);

// The model files under each root (a directory, walked recursively, or a
// model file), sorted by part id. Symbolic links to files are listed (a
// dangling one too: indexing then records why it cannot be read);
// symbolic links to directories are not followed. Errors:
//  NotFound          a root does not exist
//  InvalidArgument   two files give the same part id (naming both), or a
//                    root that is a file without a model extension
// Directories that cannot be listed are skipped; each is described in
// `warnings` when given.
absl::StatusOr<std::vector<ModelJob>> FindModelFiles(
    const std::vector<std::string>& roots, PartIdMode mode,
    std::vector<std::string>* warnings = nullptr);

// The jobs of a CSV manifest: one row per part, columns part_id and
// file_path. A first row naming both columns ("part_id", "file_path", any
// case, any order, other columns allowed) is a header; without a header
// the first two columns are used. Fields may be quoted ("a, ""b""");
// blank lines are skipped; CRLF line ends are accepted. Relative file
// paths resolve against the manifest's folder. Files are not checked
// (a missing one is recorded as failed by the indexer). Sorted by part id.
// Errors (InvalidArgument naming the manifest and line): a row with fewer
// columns, an empty part id or path, a part id given twice (both lines),
// an unterminated quote. NotFound / PermissionDenied when the manifest
// cannot be read.
absl::StatusOr<std::vector<ModelJob>> ReadManifest(const std::string& csv_path);

// The same from the manifest's text; `folder` resolves relative paths and
// `name` names the manifest in errors.
absl::StatusOr<std::vector<ModelJob>> ParseManifest(std::string_view text,
                                                    const std::string& folder,
                                                    const std::string& name);

}  // namespace isodex

#endif  // ISODEX_INDEXER_MODEL_FILES_H_

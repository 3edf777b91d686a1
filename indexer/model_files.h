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
  // Other files that give the same part id (a collision: the same part as
  // a.stp and a.igs, say). Such a job is not detected: the indexer stores
  // the part id as failed with an error naming every file, and the rest of
  // the batch goes on.
  std::vector<std::string> also_given_by;
};

enum class PartIdMode {
  // The path relative to the root it was found under, extension removed,
  // '/' separators: ROOT/occ/bottle.brep -> "occ/bottle". A file given
  // directly as a root gets its stem.
  kRelativePath,
  // The file name without its extension: ROOT/occ/bottle.brep -> "bottle".
  kStem,
  // The path relative to the root with its extension: ROOT/occ/bottle.brep
  // -> "occ/bottle.brep" (a.stp and a.igs get two ids). A file given
  // directly as a root gets its file name.
  kRelativePathWithExtension,
};

// True for the model extensions, in any case: .step .stp .iges .igs .brep
// .brp.
bool IsModelFileName(std::string_view name);

// The model files under each root (a directory, walked recursively, or a
// model file), sorted by part id. Symbolic links to files are listed (a
// dangling one too: indexing then records why it cannot be read);
// symbolic links to directories are not followed. Files that give the
// same part id make one job with `also_given_by` set. Errors:
//  NotFound          a root does not exist
//  InvalidArgument   a root that is a file without a model extension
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
// A part id on several rows with different files makes one job with
// `also_given_by` set; the same row twice counts once.
// Errors (InvalidArgument naming the manifest and line): a row with fewer
// columns, an empty part id or path, an unterminated quote. NotFound / PermissionDenied when the manifest
// cannot be read.
absl::StatusOr<std::vector<ModelJob>> ReadManifest(const std::string& csv_path);

// The same from the manifest's text; `folder` resolves relative paths and
// `name` names the manifest in errors.
absl::StatusOr<std::vector<ModelJob>> ParseManifest(std::string_view text,
                                                    const std::string& folder,
                                                    const std::string& name);

}  // namespace isodex

#endif  // ISODEX_INDEXER_MODEL_FILES_H_

// The truth of the copies of a real model (issue 14, item 2a): which files
// are rigid or mirrored copies of which original, under which isometry.
// Written beside the copies as `<stem>.copies.json` by WriteModelCopies
// (eval/models/model_copies.h); read back by the evaluation. Pure JSON over
// isodex values: no OpenCASCADE, no file other than the one read.
//
// Format (schema "isodex.copies-truth/1"), lengths in mm:
//   {"schema": "isodex.copies-truth/1",
//    "source": "/data/x.step",          the original, as it was given
//    "source_sha256": "9f2c...",        its content (64 hex digits)
//    "source_format": "step",           step | iges | brep
//    "seed": 1234,                      the model's own seed (see CopyOptions)
//    "face_count": 42, "area": 812.5,   as BrepModel::Read reads the original
//    "diagonal": 17.3,                  its bounding-box diagonal
//    "copies": [
//      {"file": "x.moved.step",         beside the truth file
//       "kind": "moved",                moved | mirrored | reexported
//       "format": "step",
//       "matrix": [[r00, r01, r02, t0], [r10, r11, r12, t1], [r20, r21, r22, t2]],
//                                       original -> copy: p' = R p + t
//       "mirrored": false,              det R = -1
//       "sha256": "...",
//       "face_count": 42, "area": 812.5, the copy as read back
//       "check": {"area_error": 1e-9, "volume_error": 2e-9, "bbox_error": 3e-8,
//                 "vertex_error": 1e-9, "vertices": 80}}, ...]}
// The check errors are relative: area and volume to the original's, the
// box and vertex distances to its diagonal; `vertices` is the number of
// the original's vertices found, mapped by the matrix, on the copy.
#ifndef ISODEX_EVAL_MODELS_COPIES_TRUTH_H_
#define ISODEX_EVAL_MODELS_COPIES_TRUTH_H_

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "core/isometry.h"
#include "core/model_info.h"

namespace isodex {

// Persistent values: do not renumber.
enum class CopyKind : int {
  kMoved = 0,       // a direct isometry (rotation and translation)
  kMirrored = 1,    // a mirror in a plane, then a direct isometry (det -1)
  kReexported = 2,  // the identity, written in the other exchange format
};
// "moved", "mirrored", "reexported".
std::string_view CopyKindName(CopyKind kind);
std::optional<CopyKind> CopyKindFromName(std::string_view name);

// How closely a copy read back matches its original mapped by the truth.
struct CopyCheck {
  double area_error = 0.0;    // |A' - A| / A
  double volume_error = 0.0;  // |V' - V| / V over closed shells; 0 without any
  double bbox_error = 0.0;    // box of the copy mapped back vs the original's, / diagonal
  double vertex_error = 0.0;  // largest distance of a mapped vertex to the copy's, / diagonal
  int32_t vertices = 0;       // the original's vertices found on the copy
};

struct ModelCopy {
  std::string file;  // file name, in the directory of the truth file
  CopyKind kind = CopyKind::kMoved;
  ModelFormat format = ModelFormat::kStep;
  RigidTransform transform;  // original -> copy, mm
  bool mirrored = false;     // transform.rotation has det -1
  std::string sha256;        // of the copy's file
  int32_t face_count = 0;    // as BrepModel::Read reads the copy
  double area = 0.0;         // mm^2
  CopyCheck check;
};

struct CopiesTruth {
  std::string source;  // the original's path, as given
  std::string source_sha256;
  ModelFormat source_format = ModelFormat::kStep;
  uint64_t seed = 0;
  int32_t face_count = 0;
  double area = 0.0;      // mm^2
  double diagonal = 0.0;  // mm
  std::vector<ModelCopy> copies;
};

// The truth as JSON text (the format above), ending in a newline.
std::string CopiesTruthJson(const CopiesTruth& truth);

// Parses the text of a truth file. InvalidArgument, naming the field, when
// the text is not JSON, the schema is not isodex.copies-truth/1, a field is
// missing or has the wrong type, a kind or format is unknown, or a matrix's
// 3x3 part is not orthogonal (within 1e-6) or disagrees with `mirrored`.
absl::StatusOr<CopiesTruth> ParseCopiesTruthJson(std::string_view text);

// Reads and parses the truth file at `path`. NotFound when it cannot be
// opened; parse errors as above, prefixed with the path.
absl::StatusOr<CopiesTruth> ReadCopiesTruth(const std::string& path);

// The path of `copy`'s file for the truth file at `truth_path` (its
// directory joined with copy.file).
std::string CopyFilePath(const std::string& truth_path, const ModelCopy& copy);

}  // namespace isodex

#endif  // ISODEX_EVAL_MODELS_COPIES_TRUTH_H_

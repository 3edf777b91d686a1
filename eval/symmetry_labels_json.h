// Symmetry labels as JSON (schema isodex.symmetry-labels/1), so labels can
// be stored beside models as truth files. The format is described in
// docs/symmetry_labels.md. Pure format code: no I/O.
#ifndef ISODEX_EVAL_SYMMETRY_LABELS_JSON_H_
#define ISODEX_EVAL_SYMMETRY_LABELS_JSON_H_

#include <string>

#include "absl/status/statusor.h"
#include "eval/symmetry_labels.h"

namespace isodex {

// The labels as a JSON object (indented, newline-terminated). Every field
// of SymmetryLabels except `tests`.
std::string SymmetryLabelsJson(const SymmetryLabels& labels);

// Parses SymmetryLabelsJson's output. InvalidArgument, saying what is
// wrong, for text that is not a JSON object, another schema, a missing or
// mistyped field, a zero direction or an order below 2 (0 only with
// continuous). Directions are returned unit length.
absl::StatusOr<SymmetryLabels> ParseSymmetryLabelsJson(const std::string& text);

}  // namespace isodex

#endif  // ISODEX_EVAL_SYMMETRY_LABELS_JSON_H_

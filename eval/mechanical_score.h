// Scoring of detection against the true global symmetry of mechanical
// parts (isodex evaluate-mechanical, issue 9): recall of true mirror
// planes and rotation axes with their orders, false whole-part symmetries,
// Schoenflies match. Pure computation over Detection values, so the
// counting is tested with hand-made detections (tests/
// evaluate_mechanical_test.cc).
#ifndef ISODEX_EVAL_MECHANICAL_SCORE_H_
#define ISODEX_EVAL_MECHANICAL_SCORE_H_

#include <map>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/detection.h"
#include "eval/models/mechanical_parts.h"

namespace isodex::cli {

struct MechanicalScoreOptions {
  // A detected symmetry is a whole-part one by core/part_symmetry.h's rule
  // (IsWholePartSymmetry: this coverage, and both patches touching the
  // same faces), the rule the summary uses; a continuous group of faces by
  // its face coverage. Default: PartSymmetryOptions' 0.985.
  double min_coverage = 0.985;
  // Two isometries agree when IsometryGap (mechanical_parts.h) is below
  // this: ~0.01 of the diagonal, ~1 degree.
  double tolerance = 0.01;
  double angle_tolerance_deg = 1.0;
};

struct PartScore {
  std::string name, family;
  std::string true_schoenflies, found_schoenflies;
  int true_mirrors = 0, found_mirrors = 0;
  int true_axes = 0, found_axes = 0;  // continuous axes included (order 0)
  int whole_part = 0;         // detected whole-part symmetries and groups
  int false_symmetries = 0;   // of those, not in the true group
  bool schoenflies_match = false;
  double detect_ms = 0.0;
  bool truncated = false;     // validation's work budget ran out
  std::vector<std::string> notes;  // missed and false items, one line each
};

// Scores one detection. `center` and `diagonal` are the model's bounding
// box centre and diagonal (the truth's).
PartScore ScoreMechanical(const std::string& name, const std::string& family,
                          const MechanicalTruth& truth, const Detection& detection,
                          const Vec3& center, double diagonal,
                          const MechanicalScoreOptions& options = {});

struct FamilyTotals {
  int parts = 0;
  int true_mirrors = 0, found_mirrors = 0, true_axes = 0, found_axes = 0;
  int false_symmetries = 0, parts_with_false = 0, schoenflies_match = 0, truncated = 0;
  std::vector<double> ms;
  double MirrorRecall() const;
  double AxisRecall() const;
  double Recall() const;  // mirrors and axes together
  double MedianMs() const;
  double MaxMs() const;
};

// Per family (key) and "all".
std::map<std::string, FamilyTotals> Totals(const std::vector<PartScore>& scores);

// The OCCT data truth file (tests/data/occt_symmetry_truth.tsv): lines
//   MODEL <TAB> SCHOENFLIES <TAB> MIRRORS <TAB> AXES [<TAB> TOL [<TAB> comment]]
// MIRRORS and AXES are ';'-separated generators of the group, '-' for
// none: a mirror "px,py,pz/nx,ny,nz", an axis "px,py,pz/dx,dy,dz/n"
// (n >= 2; n = 0 a continuous axis), an inversion "inv@px,py,pz" in the
// MIRRORS column. '#' lines are comments. For a continuous axis list one
// mirror containing it if the part has such mirrors (the rest are
// implied). TOL: how far (times the diagonal) the model's surface is from
// exactly symmetric (the geometric check's tolerance; default 1e-4).
struct OcctTruthLine {
  std::string model;
  std::string schoenflies;
  std::vector<RigidTransform> generators;
  bool continuous = false;
  TrueAxis continuous_axis;
  double tolerance = 1e-4;
};
absl::StatusOr<std::vector<OcctTruthLine>> ParseOcctTruth(const std::string& text);

// The truth of a line for a model with this bounding box (elements by
// closure, lists derived).
absl::StatusOr<MechanicalTruth> OcctTruth(const OcctTruthLine& line, const Vec3& center,
                                          double diagonal);

}  // namespace isodex::cli

#endif  // ISODEX_EVAL_MECHANICAL_SCORE_H_

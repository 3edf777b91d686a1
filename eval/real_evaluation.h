// The results of isodex evaluate-real (issue 14): one row per original
// model (its copies found or missed, its labels against the detector's
// whole-part symmetry), one per pin-header `contains` query, the stage
// times; their totals, the printed tables and the isodex.evaluate-real/1
// JSON. Pure computation over values: the command (evaluate_real_command.cc)
// runs the stages and fills the rows.
#ifndef ISODEX_EVAL_REAL_EVALUATION_H_
#define ISODEX_EVAL_REAL_EVALUATION_H_

#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/detection.h"
#include "eval/part_elements.h"
#include "eval/real_inputs.h"
#include "eval/real_scores.h"
#include "eval/real_stages.h"

namespace isodex {

// A detector whole-part symmetry and its coverage by the labels' test.
struct MeasuredClaim {
  WholePartClaim claim;
  double coverage = 0.0;
};

struct RealModelRow {
  RealModel model;
  int32_t faces = 0;
  // Why a stage failed for this model (empty when it did not).
  std::string copies_error, index_error, labels_error;
  std::vector<CopyFinding> copies;  // one per copy written
  std::vector<std::string> twins;   // twins of the original in its answer (IsTwin)
  // The labels against the detection (labelled: both are there).
  bool labelled = false;
  std::string label_group, detected_group;  // Schoenflies names
  bool chiral = false;
  bool chiral_at_margin = false;  // IsChiralAtMargin, the flag's margin
  LabelRecall recall;
  bool closed = true;  // PartElements::closed
  std::vector<MeasuredClaim> claims;
  double similar_ms = 0.0;
  // Generators of the detected point group mapping less than `below` of
  // the surface onto itself.
  int32_t FalseGenerators(double below) const;
  int32_t FalseClaims(double below) const;  // any whole-part symmetry
};

// Fills the symmetry fields of `row` from the model's labels (with the
// coverages of its claims measured) and its detection.
void ScoreSymmetry(const LabelRecord& labels, const Detection& detection, double diagonal,
                   const ElementTolerances& tolerances, RealModelRow& row);

struct ContainsRow {
  std::string query, family;
  std::vector<std::string> targets;  // part ids expected in the top k
  std::vector<std::string> found;    // those found there
  std::string error;                 // the query could not run
  double Recall() const;             // found / targets (0 on error)
};

struct StageTime {
  double wall_s = 0.0;    // of the stage
  double worker_s = 0.0;  // summed over its worker processes
  int64_t ran = 0, cached = 0, failed = 0;
};

struct RealEvaluation {
  nlohmann::json settings;  // the command's options, echoed
  ElementTolerances tolerances;
  double false_below = 0.9;  // a generator mapping less of the surface is false
  int32_t contains_k = 10;   // contains queries: recall in the first k results
  std::vector<RealModelRow> rows;
  std::vector<ContainsRow> contains;
  std::map<std::string, StageTime> times;  // "copies", "index", "labels", "similar", "contains"
};

// The totals and every row (schema isodex.evaluate-real/1).
nlohmann::json RealEvaluationJson(const RealEvaluation& e);

// The tables printed on stdout: copies by family and kind with the
// misses, whole-part symmetry against the labels by family with the
// disagreements and false generators, contains queries, stage times.
std::string RealEvaluationTables(const RealEvaluation& e);

}  // namespace isodex

#endif  // ISODEX_EVAL_REAL_EVALUATION_H_

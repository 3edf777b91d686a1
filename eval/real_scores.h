// The counting of isodex evaluate-real (issue 14): which `mirrored` flag a
// copy of a real part must come back with, whether a copy was found in a
// ranked answer, and recall at k. Pure computation over values, so the
// rules are tested on small constructed inputs (tests/evaluate_real_test.cc).
#ifndef ISODEX_EVAL_REAL_SCORES_H_
#define ISODEX_EVAL_REAL_SCORES_H_

#include <cstdint>
#include <set>
#include <string>
#include <vector>

#include "eval/models/copies_truth.h"
#include "eval/symmetry_labels.h"

namespace isodex {

// A part is chiral (it has a distinct opposite-hand twin) when its labels
// have no indirect element: no mirror plane, no rotoreflection, no
// inversion, and no continuous axis (a surface of revolution has every
// plane through its axis as a mirror; the labels leave those implied
// mirrors out of their list).
bool IsChiral(const SymmetryLabels& labels);

// Chirality at the `mirrored` flag's own margin (query/verification.cc:
// a mirror image is flagged unless a motion matches it with a coverage
// within `margin`, ModelMatchOptions::handedness_margin, 0.01): a part is
// chiral at `margin` when no indirect element of its labels maps at least
// 1 - margin of its surface onto itself, each by its measured coverage
// (mirrors, rotoreflections, the inversion; a continuous axis's implied
// mirrors by its rotation's). A part whose best mirror maps 0.95-0.99 (a
// DIP socket whose pin-1 notch breaks its mirror) is achiral by the
// labels' 0.95 rule (IsChiral), yet every motion of it misses its mirror
// image by more than the margin.
bool IsChiralAtMargin(const SymmetryLabels& labels, double margin);

// The flag's margin: ModelMatchOptions::handedness_margin's default.
double FlagMargin();

// The `mirrored` flag a copy must have: an indirect copy (det -1) of a
// chiral part. A moved or re-exported copy is never mirrored; the mirror
// image of a part with a mirror plane is a moved copy of it.
bool ExpectedMirrored(bool indirect_copy, const SymmetryLabels& original);

// One expectation: a copy in the answer to `similar ORIGINAL`.
struct CopyFinding {
  std::string original;  // part ids
  std::string copy;
  std::string family;
  CopyKind kind = CopyKind::kMoved;
  bool expected_mirrored = false;
  // The flag expected when chirality is judged at the flag's own margin
  // (IsChiralAtMargin).
  bool expected_mirrored_at_margin = false;
  int32_t rank = 0;  // 1-based rank in the answer; 0 when absent
  // The rank among the answer's parts that are not twins of the original
  // (see LocateCopy); 0 when absent.
  int32_t effective_rank = 0;
  bool mirrored = false;  // the flag it came back with (rank > 0)
  // Among the first `top` (effective rank) with the expected flag.
  bool Hit(int32_t top = 3) const {
    return effective_rank >= 1 && effective_rank <= top && mirrored == expected_mirrored;
  }
  bool HitAtMargin(int32_t top = 3) const {
    return effective_rank >= 1 && effective_rank <= top &&
           mirrored == expected_mirrored_at_margin;
  }
};

// One answer entry (of a SimilarResult).
struct RankedPart {
  std::string part_id;
  bool mirrored = false;
  double coverage = 0.0;  // the smaller of the query's and the candidate's coverage
};

// A twin of the original in an answer: a part that is not one of its own
// copies (`own`) and matches it as closely as a copy does, both coverages
// at least `twin_coverage` (the `duplicates` rule, 0.98): another model of
// the corpus that is the same part (a .stp and an .igs of it, a left- and
// a right-hand pin header). A copy is not held back by the twins ranked
// before it.
bool IsTwin(const RankedPart& part, const std::set<std::string>& own, double twin_coverage);

// Finds `finding.copy` in `answer` (in rank order) and fills rank,
// effective_rank (twins skipped) and mirrored; ranks 0 when it is not
// there.
void LocateCopy(const std::vector<RankedPart>& answer, const std::set<std::string>& own,
                double twin_coverage, CopyFinding& finding);

// The fraction of `relevant` among the first k of `ranked` (1 when
// `relevant` is empty: nothing to find).
double RecallAtK(const std::vector<std::string>& ranked, const std::set<std::string>& relevant,
                 int32_t k);

// Hits over expectations.
struct Fraction {
  int64_t hits = 0, total = 0;
  void Add(bool hit) {
    hits += hit ? 1 : 0;
    ++total;
  }
  // hits / total; 1 when total is 0.
  double Value() const { return total == 0 ? 1.0 : static_cast<double>(hits) / total; }
};

}  // namespace isodex

#endif  // ISODEX_EVAL_REAL_SCORES_H_

#include "eval/real_scores.h"

#include <algorithm>

#include "core/model_match.h"

namespace isodex {

bool IsChiral(const SymmetryLabels& labels) {
  const bool continuous = std::any_of(labels.axes.begin(), labels.axes.end(),
                                      [](const LabelAxis& a) { return a.continuous; });
  return labels.mirrors.empty() && labels.rotoreflections.empty() && !labels.inversion &&
         !continuous;
}

bool IsChiralAtMargin(const SymmetryLabels& labels, double margin) {
  const double keep = 1.0 - margin;
  for (const LabelMirror& m : labels.mirrors)
    if (m.coverage >= keep) return false;
  for (const LabelAxis& a : labels.rotoreflections)
    if (a.coverage >= keep) return false;
  for (const LabelAxis& a : labels.axes)
    if (a.continuous && a.coverage >= keep) return false;
  return !(labels.inversion && labels.inversion_coverage >= keep);
}

double FlagMargin() { return ModelMatchOptions().handedness_margin; }

bool ExpectedMirrored(bool indirect_copy, const SymmetryLabels& original) {
  return indirect_copy && IsChiral(original);
}

bool IsTwin(const RankedPart& part, const std::set<std::string>& own, double twin_coverage) {
  return !own.count(part.part_id) && part.coverage >= twin_coverage;
}

void LocateCopy(const std::vector<RankedPart>& answer, const std::set<std::string>& own,
                double twin_coverage, CopyFinding& finding) {
  finding.rank = finding.effective_rank = 0;
  finding.mirrored = false;
  int32_t twins = 0;
  for (size_t i = 0; i < answer.size(); ++i) {
    if (IsTwin(answer[i], own, twin_coverage)) {
      ++twins;
      continue;
    }
    if (answer[i].part_id != finding.copy) continue;
    finding.rank = static_cast<int32_t>(i) + 1;
    finding.effective_rank = finding.rank - twins;
    finding.mirrored = answer[i].mirrored;
    return;
  }
}

double RecallAtK(const std::vector<std::string>& ranked, const std::set<std::string>& relevant,
                 int32_t k) {
  if (relevant.empty()) return 1.0;
  std::set<std::string> found;
  for (size_t i = 0; i < ranked.size() && static_cast<int32_t>(i) < k; ++i)
    if (relevant.count(ranked[i])) found.insert(ranked[i]);
  return static_cast<double>(found.size()) / static_cast<double>(relevant.size());
}

}  // namespace isodex

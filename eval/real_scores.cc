#include "eval/real_scores.h"

#include <algorithm>

namespace isodex {

bool IsChiral(const SymmetryLabels& labels) {
  const bool continuous = std::any_of(labels.axes.begin(), labels.axes.end(),
                                      [](const LabelAxis& a) { return a.continuous; });
  return labels.mirrors.empty() && labels.rotoreflections.empty() && !labels.inversion &&
         !continuous;
}

bool ExpectedMirrored(bool indirect_copy, const SymmetryLabels& original) {
  return indirect_copy && IsChiral(original);
}

void LocateCopy(const std::vector<RankedPart>& answer, CopyFinding& finding) {
  finding.rank = 0;
  finding.mirrored = false;
  for (size_t i = 0; i < answer.size(); ++i)
    if (answer[i].part_id == finding.copy) {
      finding.rank = static_cast<int32_t>(i) + 1;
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

#include "eval/real_evaluation.h"

#include <algorithm>
#include <array>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/part_symmetry.h"

namespace isodex {
namespace {

constexpr std::array<CopyKind, 3> kKinds = {CopyKind::kMoved, CopyKind::kMirrored,
                                            CopyKind::kReexported};

}  // namespace

int32_t RealModelRow::FalseGenerators(double below) const {
  int32_t n = 0;
  for (const MeasuredClaim& c : claims) n += c.claim.generator && c.coverage < below;
  return n;
}

int32_t RealModelRow::FalseClaims(double below) const {
  int32_t n = 0;
  for (const MeasuredClaim& c : claims) n += c.coverage < below;
  return n;
}

void ScoreSymmetry(const LabelRecord& labels, const Detection& detection, double diagonal,
                   const ElementTolerances& tolerances, RealModelRow& row) {
  const PartSymmetry summary = WholePartSymmetry(detection.symmetries, detection.groups, diagonal);
  const PartElements found =
      DetectedElements(detection, labels.labels.centroid, labels.labels.diagonal);
  row.labelled = true;
  row.label_group = labels.labels.schoenflies;
  row.detected_group = summary.schoenflies;
  row.chiral = IsChiral(labels.labels);
  row.chiral_at_margin = IsChiralAtMargin(labels.labels, FlagMargin());
  row.recall = MatchLabels(labels.labels, found, tolerances);
  row.closed = found.closed;
  row.claims.clear();
  for (const WholePartClaim& c : WholePartClaims(detection, summary)) {
    const std::optional<double> coverage = RecordedCoverage(labels, c.transform);
    row.claims.push_back({c, coverage.value_or(0.0)});
  }
}

double ContainsRow::Recall() const {
  if (!error.empty() || targets.empty()) return 0.0;
  return static_cast<double>(found.size()) / static_cast<double>(targets.size());
}

namespace {

// The totals of a set of rows (a family, or all).
struct Totals {
  int64_t models = 0;
  Fraction copies;
  Fraction copies_at_margin;  // with chirality at the flag's margin
  std::array<Fraction, 3> by_kind;
  int64_t labelled = 0, mirrors = 0, mirrors_found = 0, axes = 0, axes_found = 0;
  int64_t group_agree = 0, chiral = 0, claims = 0, generators = 0;
  int64_t false_generators = 0, parts_with_false = 0, false_claims = 0;
  int64_t failed = 0;  // rows with a stage error

  void Add(const RealModelRow& r, double below) {
    ++models;
    failed += !r.copies_error.empty() || !r.index_error.empty() || !r.labels_error.empty();
    for (const CopyFinding& c : r.copies) {
      copies.Add(c.Hit());
      copies_at_margin.Add(c.HitAtMargin());
      by_kind[static_cast<int>(c.kind)].Add(c.Hit());
    }
    if (!r.labelled) return;
    ++labelled;
    mirrors += r.recall.mirrors;
    mirrors_found += r.recall.mirrors_found;
    axes += r.recall.axes;
    axes_found += r.recall.axes_found;
    group_agree += r.label_group == r.detected_group;
    chiral += r.chiral;
    claims += static_cast<int64_t>(r.claims.size());
    for (const MeasuredClaim& c : r.claims) generators += c.claim.generator;
    false_generators += r.FalseGenerators(below);
    parts_with_false += r.FalseGenerators(below) > 0;
    false_claims += r.FalseClaims(below);
  }
  double LabelRecall() const {
    const int64_t n = mirrors + axes;
    return n == 0 ? 1.0 : static_cast<double>(mirrors_found + axes_found) / n;
  }
  double Agreement() const {
    return labelled == 0 ? 1.0 : static_cast<double>(group_agree) / labelled;
  }
  nlohmann::json Json() const {
    nlohmann::json kinds = nlohmann::json::object();
    for (CopyKind k : kKinds) {
      const Fraction& f = by_kind[static_cast<int>(k)];
      kinds[std::string(CopyKindName(k))] = {
          {"hits", f.hits}, {"total", f.total}, {"fraction", f.Value()}};
    }
    return {{"models", models},
            {"failed_models", failed},
            {"copies",
             {{"hits", copies.hits},
              {"total", copies.total},
              {"fraction", copies.Value()},
              {"by_kind", kinds},
              {"at_margin",
               {{"hits", copies_at_margin.hits},
                {"total", copies_at_margin.total},
                {"fraction", copies_at_margin.Value()}}}}},
            {"labelled", labelled},
            {"chiral", chiral},
            {"mirrors", mirrors},
            {"mirrors_found", mirrors_found},
            {"axes", axes},
            {"axes_found", axes_found},
            {"label_recall", LabelRecall()},
            {"point_group_agreement", Agreement()},
            {"point_group_agree", group_agree},
            {"whole_part_symmetries", claims},
            {"generators", generators},
            {"false_generators", false_generators},
            {"parts_with_false_generators", parts_with_false},
            {"false_whole_part_symmetries", false_claims}};
  }
};

std::map<std::string, Totals> TotalsByFamily(const RealEvaluation& e) {
  std::map<std::string, Totals> out;
  for (const RealModelRow& r : e.rows) {
    out[r.model.family].Add(r, e.false_below);
    out["all"].Add(r, e.false_below);
  }
  return out;
}

nlohmann::json CopyJson(const CopyFinding& c) {
  return {{"copy", c.copy},         {"kind", CopyKindName(c.kind)},
          {"rank", c.rank},         {"effective_rank", c.effective_rank},
          {"mirrored", c.mirrored}, {"expected_mirrored", c.expected_mirrored},
          {"expected_mirrored_at_margin", c.expected_mirrored_at_margin},
          {"hit", c.Hit()},         {"hit_at_margin", c.HitAtMargin()}};
}

nlohmann::json ClaimJson(const MeasuredClaim& m, double below) {
  return {{"symmetry", m.claim.symmetry_id}, {"class", IsometryClassName(m.claim.cls)},
          {"angle_deg", m.claim.angle_deg},  {"generator", m.claim.generator},
          {"coverage", m.coverage},          {"false", m.coverage < below}};
}

nlohmann::json RowJson(const RealModelRow& r, double below) {
  nlohmann::json copies = nlohmann::json::array(), claims = nlohmann::json::array();
  for (const CopyFinding& c : r.copies) copies.push_back(CopyJson(c));
  for (const MeasuredClaim& m : r.claims) claims.push_back(ClaimJson(m, below));
  nlohmann::json j = {{"part_id", r.model.part_id}, {"path", r.model.path},
                      {"family", r.model.family},   {"faces", r.faces},
                      {"copies", copies},           {"twins", r.twins},
                      {"similar_ms", r.similar_ms}};
  for (const auto& [key, error] :
       {std::pair{"copies_error", &r.copies_error}, std::pair{"index_error", &r.index_error},
        std::pair{"labels_error", &r.labels_error}})
    if (!error->empty()) j[key] = *error;
  if (!r.labelled) return j;
  j["labels"] = {{"point_group", r.label_group}, {"chiral", r.chiral},
                 {"mirrors", r.recall.mirrors},  {"mirrors_found", r.recall.mirrors_found},
                 {"axes", r.recall.axes},        {"axes_found", r.recall.axes_found},
                 {"missed", r.recall.missed}};
  j["detected"] = {{"point_group", r.detected_group},
                   {"closed", r.closed},
                   {"whole_part_symmetries", claims},
                   {"false_generators", r.FalseGenerators(below)}};
  return j;
}

nlohmann::json ContainsJson(const RealEvaluation& e) {
  nlohmann::json rows = nlohmann::json::array();
  std::map<std::string, std::pair<double, int64_t>> by_family;  // recall sum, queries
  for (const ContainsRow& c : e.contains) {
    rows.push_back({{"query", c.query},
                    {"family", c.family},
                    {"targets", c.targets},
                    {"found", c.found},
                    {"recall", c.Recall()}});
    if (!c.error.empty()) rows.back()["error"] = c.error;
    for (const std::string& key : {c.family, std::string("all")}) {
      by_family[key].first += c.Recall();
      ++by_family[key].second;
    }
  }
  nlohmann::json families = nlohmann::json::object();
  for (const auto& [f, s] : by_family)
    families[f] = {{"queries", s.second},
                   {"recall_at_k", s.first / std::max<int64_t>(1, s.second)}};
  return {{"k", e.contains_k}, {"families", families}, {"queries", rows}};
}

}  // namespace

nlohmann::json RealEvaluationJson(const RealEvaluation& e) {
  nlohmann::json families = nlohmann::json::object(), rows = nlohmann::json::array(),
                 times = nlohmann::json::object();
  for (const auto& [family, t] : TotalsByFamily(e)) families[family] = t.Json();
  for (const RealModelRow& r : e.rows) rows.push_back(RowJson(r, e.false_below));
  for (const auto& [stage, t] : e.times)
    times[stage] = {{"wall_s", t.wall_s},
                    {"worker_s", t.worker_s},
                    {"ran", t.ran},
                    {"cached", t.cached},
                    {"failed", t.failed}};
  nlohmann::json all = families.contains("all") ? families["all"] : nlohmann::json::object();
  families.erase("all");
  return {{"schema", "isodex.evaluate-real/1"},
          {"settings", e.settings},
          {"tolerances",
           {{"angle_deg", e.tolerances.angle_deg},
            {"distance", e.tolerances.distance},
            {"false_generator_below", e.false_below},
            {"copy_top", 3}}},
          {"totals", all},
          {"families", families},
          {"contains", ContainsJson(e)},
          {"times", times},
          {"models", rows}};
}

namespace {

std::string Ratio(const Fraction& f) {
  return f.total == 0 ? "-" : absl::StrFormat("%d/%d", f.hits, f.total);
}

std::string CopyTable(const std::map<std::string, Totals>& totals) {
  std::string out =
      "Copies in the top 3 of `similar ORIGINAL --top 5` with the right mirrored flag\n";
  absl::StrAppendFormat(&out, "%-28s %6s %9s %9s %10s %9s %6s\n", "family", "models", "moved",
                        "mirrored", "reexported", "all", "");
  for (const auto& [family, t] : totals) {
    if (family == "all") continue;
    absl::StrAppendFormat(&out, "%-28s %6d %9s %9s %10s %9s %6.3f\n", family, t.models,
                          Ratio(t.by_kind[0]), Ratio(t.by_kind[1]), Ratio(t.by_kind[2]),
                          Ratio(t.copies), t.copies.Value());
  }
  if (auto it = totals.find("all"); it != totals.end()) {
    const Totals& t = it->second;
    absl::StrAppendFormat(&out, "%-28s %6d %9s %9s %10s %9s %6.3f\n", "all", t.models,
                          Ratio(t.by_kind[0]), Ratio(t.by_kind[1]), Ratio(t.by_kind[2]),
                          Ratio(t.copies), t.copies.Value());
    absl::StrAppendFormat(&out, "%-65s %9s %6.3f\n",
                          "all, chirality at the flag's 1% margin (IsChiralAtMargin)",
                          Ratio(t.copies_at_margin), t.copies_at_margin.Value());
  }
  return out;
}

std::string FlagName(bool mirrored) { return mirrored ? "mirrored" : "direct"; }

std::string CopyMisses(const RealEvaluation& e) {
  std::string out;
  for (const RealModelRow& r : e.rows)
    for (const CopyFinding& c : r.copies) {
      if (c.Hit()) continue;
      std::string where = c.rank == 0 ? "MISS" : absl::StrFormat("rank %d", c.rank);
      if (c.rank != c.effective_rank)
        absl::StrAppendFormat(&where, " (%d without twins)", c.effective_rank);
      if (c.rank > 0) absl::StrAppend(&where, ", ", FlagName(c.mirrored));
      absl::StrAppendFormat(&out, "  %s  %s: %s (expected %s%s)\n", r.model.part_id,
                            CopyKindName(c.kind), where, FlagName(c.expected_mirrored),
                            c.HitAtMargin() ? "; a hit at the 1% margin" : "");
    }
  for (const RealModelRow& r : e.rows)
    for (const std::string* error : {&r.copies_error, &r.index_error})
      if (!error->empty())
        absl::StrAppendFormat(&out, "  %s  failed: %s\n", r.model.part_id, *error);
  return out.empty() ? out : "Misses (rank in the answer or MISS, the flag returned):\n" + out;
}

std::string SymmetryLine(const std::string& family, const Totals& t) {
  return absl::StrFormat("%-28s %8d %9s %9s %7.3f %6d/%-4d %6.3f %6d (%d)\n", family, t.labelled,
                         absl::StrFormat("%d/%d", t.mirrors_found, t.mirrors),
                         absl::StrFormat("%d/%d", t.axes_found, t.axes), t.LabelRecall(),
                         t.group_agree, t.labelled, t.Agreement(), t.false_generators,
                         t.parts_with_false);
}

std::string SymmetryTable(const RealEvaluation& e, const std::map<std::string, Totals>& totals) {
  std::string out = absl::StrFormat(
      "Whole-part symmetry against the labels (directions within %.3g deg, planes and axes\n"
      "within %.3g%% of the diagonal; a false generator maps < %.0f%% of the surface)\n",
      e.tolerances.angle_deg, 100.0 * e.tolerances.distance, 100.0 * e.false_below);
  absl::StrAppendFormat(&out, "%-28s %8s %9s %9s %7s %11s %6s %s\n", "family", "labelled",
                        "mirrors", "axes", "recall", "point group", "", "false generators (parts)");
  for (const auto& [family, t] : totals)
    if (family != "all") out += SymmetryLine(family, t);
  if (auto it = totals.find("all"); it != totals.end()) out += SymmetryLine("all", it->second);
  return out;
}

std::string SymmetryMisses(const RealEvaluation& e) {
  std::string out;
  for (const RealModelRow& r : e.rows) {
    if (!r.labels_error.empty())
      absl::StrAppendFormat(&out, "  %s  labels failed: %s\n", r.model.part_id, r.labels_error);
    if (!r.labelled) continue;
    if (r.label_group == r.detected_group && r.recall.missed.empty() &&
        r.FalseGenerators(e.false_below) == 0)
      continue;
    absl::StrAppendFormat(&out, "  %s  labels %s, detected %s", r.model.part_id, r.label_group,
                          r.detected_group);
    for (const std::string& m : r.recall.missed) absl::StrAppend(&out, "; missed ", m);
    for (const MeasuredClaim& c : r.claims)
      if (c.claim.generator && c.coverage < e.false_below)
        absl::StrAppendFormat(&out, "; false generator #%d %s %.1f deg (coverage %.3f)",
                              c.claim.symmetry_id, IsometryClassName(c.claim.cls),
                              c.claim.angle_deg, c.coverage);
    out += "\n";
  }
  return out.empty() ? out : "Disagreements:\n" + out;
}

std::string ContainsTable(const RealEvaluation& e) {
  if (e.contains.empty()) return "";
  std::map<std::string, std::array<double, 4>> f;  // queries, found, targets, recall sum
  for (const ContainsRow& c : e.contains)
    for (const std::string& key : {c.family, std::string("all")}) {
      f[key][0] += 1;
      f[key][1] += static_cast<double>(c.found.size());
      f[key][2] += static_cast<double>(c.targets.size());
      f[key][3] += c.Recall();
    }
  std::string out = absl::StrFormat(
      "Contains queries (pin headers: --faces with every face of 1xN finds the same\n"
      "variant's 1x(N+1) ... 1x(N+5) in the top %d)\n%-28s %7s %13s %6s\n",
      e.contains_k, "family", "queries", "found/targets", absl::StrCat("R@", e.contains_k));
  for (const auto& [family, v] : f)
    absl::StrAppendFormat(&out, "%-28s %7.0f %13s %6.3f\n", family, v[0],
                          absl::StrFormat("%.0f/%.0f", v[1], v[2]), v[3] / std::max(1.0, v[0]));
  for (const ContainsRow& c : e.contains)
    if (c.found.size() < c.targets.size())
      absl::StrAppendFormat(&out, "  %s  %d/%d%s\n", c.query, c.found.size(), c.targets.size(),
                            c.error.empty() ? "" : ": " + c.error);
  return out;
}

std::string TimesTable(const RealEvaluation& e) {
  std::string out = absl::StrFormat("Times\n%-14s %9s %11s %6s %7s %7s\n", "stage", "wall s",
                                    "workers s", "ran", "cached", "failed");
  for (const char* stage : {"copies", "index", "contains-index", "labels", "similar", "contains"}) {
    auto it = e.times.find(stage);
    if (it == e.times.end()) continue;
    const StageTime& t = it->second;
    absl::StrAppendFormat(&out, "%-14s %9.1f %11.1f %6d %7d %7d\n", stage, t.wall_s, t.worker_s,
                          t.ran, t.cached, t.failed);
  }
  return out;
}

}  // namespace

std::string RealEvaluationTables(const RealEvaluation& e) {
  const std::map<std::string, Totals> totals = TotalsByFamily(e);
  std::string out =
      CopyTable(totals) + CopyMisses(e) + "\n" + SymmetryTable(e, totals) + SymmetryMisses(e);
  const std::string contains = ContainsTable(e);
  if (!contains.empty()) out += "\n" + contains;
  return out + "\n" + TimesTable(e);
}

}  // namespace isodex

// isodex evaluate-similar: scores inter-model similarity on the generated
// family set (isodex generate OUT --family similar, indexed with
// --part-id stem): per relation to the base part, recall@k, precision@k
// and mean average precision, for the descriptor ranking alone and after
// verification (docs/evaluation.md).
#include <algorithm>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "query/similar_search.h"
#include "storage/sqlite_store.h"
#include "tools/args.h"
#include "eval/commands.h"
#include "tools/commands.h"
#include "tools/output.h"

namespace isodex::cli {
namespace {

struct Truth {
  std::string base, relation;
};

// Accumulates one row of the table: queries of one kind, each with its
// ranked list and its relevant parts.
struct Row {
  std::string name, what;
  int queries = 0;
  double hit1 = 0, recall5 = 0, recall10 = 0, precision5 = 0, ap = 0, flagged = 0;
  int flag_count = 0;
  void Add(const std::vector<std::string>& ranked, const std::set<std::string>& relevant) {
    ++queries;
    int found = 0, found5 = 0, found10 = 0;
    double ap_sum = 0.0;
    for (size_t i = 0; i < ranked.size(); ++i) {
      if (!relevant.count(ranked[i])) continue;
      ++found;
      ap_sum += static_cast<double>(found) / static_cast<double>(i + 1);
      if (i < 5) ++found5;
      if (i < 10) ++found10;
    }
    const double n = static_cast<double>(relevant.size());
    hit1 += !ranked.empty() && relevant.count(ranked[0]) ? 1 : 0;
    recall5 += found5 / n;
    recall10 += found10 / n;
    precision5 += found5 / std::min(5.0, n);
    ap += ap_sum / n;
  }
  nlohmann::json Json() const {
    const double q = std::max(1, queries);
    nlohmann::json j = {{"kind", name},         {"what", what},
                        {"queries", queries},   {"at_rank_1", hit1 / q},
                        {"recall_at_5", recall5 / q}, {"recall_at_10", recall10 / q},
                        {"precision_at_5", precision5 / q}, {"map", ap / q}};
    if (flag_count > 0) j["mirrored_flagged"] = flagged / flag_count;
    return j;
  }
};

}  // namespace

int RunEvaluateSimilar(int argc, char** argv) {
  Args args("isodex evaluate-similar", "isodex evaluate-similar DIR --db FILE [--json FILE|-]",
            "Scores `isodex similar` on the family set written by\n"
            "`isodex generate DIR --family similar` and indexed by\n"
            "`isodex index DIR --db FILE --part-id stem`. Queries, per base part: the whole\n"
            "part (moved copy among direct matches, mirror copy among indirect ones), its\n"
            "non-planar faces (--faces: the containing part), and each edited variant\n"
            "(its family: base, moved, mirror, the other variants). Prints, per kind,\n"
            "rank-1 rate, recall@5/10, precision@5 and mean average precision, for the\n"
            "descriptor ranking alone and after verification.");
  args.Positional("DIR", "the generated family set (similar.truth.json)");
  args.Option("db", "FILE", "the store it was indexed into");
  args.Option("candidates", "N",
              "candidates verified per query (5 for the moved and mirror copies)", "10");
  args.Option("json", "FILE", "also write the table as JSON (- for stdout)");
  if (absl::Status s = args.Parse(argc, argv, 1); !s.ok()) {
    PrintError("evaluate-similar", s);
    return kExitUsage;
  }
  if (args.help_requested()) {
    std::cout << args.Help();
    return kExitOk;
  }
  if (args.positional().size() != 1 || !args.Get("db")) {
    PrintError("evaluate-similar",
               absl::InvalidArgumentError("expects one DIR argument and --db FILE"));
    return kExitUsage;
  }
  absl::StatusOr<int64_t> candidates = args.GetInt("candidates", 10, 10, 1000);
  if (!candidates.ok()) {
    PrintError("evaluate-similar", candidates.status());
    return kExitUsage;
  }
  const std::string truth_path = args.positional()[0] + "/similar.truth.json";
  std::ifstream in(truth_path);
  if (!in) {
    PrintError("evaluate-similar", absl::NotFoundError(absl::StrCat(
                                       truth_path, ": cannot read (run isodex generate DIR "
                                                   "--family similar first)")));
    return kExitFailure;
  }
  nlohmann::json truth;
  try {
    truth = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    PrintError("evaluate-similar",
               absl::InvalidArgumentError(absl::StrCat(truth_path, ": ", e.what())));
    return kExitFailure;
  }
  std::map<std::string, Truth> parts;
  std::map<std::string, std::map<std::string, std::string>> family;  // base -> relation -> id
  for (const nlohmann::json& p : truth["parts"]) {
    const Truth t{p["base"], p["relation"]};
    parts[p["part_id"]] = t;
    if (!t.base.empty()) family[t.base][t.relation] = p["part_id"];
  }
  SqliteStoreOptions so;
  so.read_only = true;
  so.create = false;
  absl::StatusOr<std::unique_ptr<SqliteStore>> store = SqliteStore::Open(*args.Get("db"), so);
  if (!store.ok()) {
    PrintError("evaluate-similar", store.status());
    return kExitFailure;
  }
  for (const auto& [id, t] : parts)
    if (!(*store)->GetSummary(id).ok()) {
      PrintError("evaluate-similar",
                 absl::NotFoundError(absl::StrCat(
                     "part '", id, "' of ", truth_path, " is not in ", *args.Get("db"),
                     " (index DIR with --part-id stem)")));
      return kExitFailure;
    }
  SimilarOptions options;
  options.verify_candidates = static_cast<int32_t>(*candidates);
  absl::StatusOr<std::unique_ptr<SimilarSearch>> search =
      OpenSimilarSearch(**store, *args.Get("db"), options);
  if (!search.ok()) {
    PrintError("evaluate-similar", search.status());
    return kExitFailure;
  }
  // The moved and mirror copies have the query's descriptors: the 5 nearest
  // candidates are verified for them.
  SimilarOptions few = options;
  few.verify_candidates = 5;
  absl::StatusOr<std::unique_ptr<SimilarSearch>> search5 =
      OpenSimilarSearch(**store, *args.Get("db"), few);
  if (!search5.ok()) {
    PrintError("evaluate-similar", search5.status());
    return kExitFailure;
  }
  // Rows: [0] ranking alone, [1] verified.
  std::map<std::string, std::array<Row, 2>> rows;
  const std::vector<std::pair<std::string, std::string>> kinds = {
      {"moved", "whole part, --mirrored exclude: the moved copy"},
      {"mirror", "whole part, --mirrored only: the mirror copy"},
      {"family", "whole part: moved, mirror and the 3 edited variants"},
      {"edited", "each edited variant: its 5 whole-part relatives"},
      {"contains", "--faces (non-planar faces of the base): the containing part"}};
  for (const auto& [k, what] : kinds)
    for (Row& r : rows[k]) r.name = k, r.what = what;
  double rank_ms = 0, verify_ms = 0;
  int query_count = 0;
  auto run = [&](SimilarQuery q, const std::string& kind,
                 const std::set<std::string>& relevant) -> absl::StatusOr<SimilarResponse> {
    const bool copy = kind == "moved" || kind == "mirror";
    absl::StatusOr<SimilarResponse> r = (copy ? *search5 : *search)->Find(q, **store);
    if (!r.ok()) return r.status();
    std::vector<std::string> verified;
    for (const SimilarResult& s : r->results) verified.push_back(s.part_id);
    std::vector<std::string> ranked = r->ranked_part_ids;
    rows[kind][0].Add(ranked, relevant);
    rows[kind][1].Add(verified, relevant);
    rank_ms += r->rank_ms;
    verify_ms += r->verify_ms;
    ++query_count;
    return r;
  };
  for (const auto& [base, rel] : family) {
    std::cerr << "evaluate-similar: " << base << "\n";
    SimilarQuery q;
    q.part_id = base;
    q.top_k = 10;
    std::set<std::string> whole;
    for (const char* r : {"moved", "mirror", "hole_added", "fillet_changed", "patch_deformed"})
      if (rel.count(r)) whole.insert(rel.at(r));
    absl::StatusOr<SimilarResponse> r = run(q, "family", whole);
    if (!r.ok()) {
      PrintError("evaluate-similar", r.status());
      return kExitFailure;
    }
    if (rel.count("moved")) {
      SimilarQuery m = q;
      m.top_k = 5;
      m.mirrored = MirroredMode::kExclude;
      if (!run(m, "moved", {rel.at("moved")}).ok()) return kExitFailure;
    }
    if (rel.count("mirror")) {
      SimilarQuery m = q;
      m.top_k = 5;
      m.mirrored = MirroredMode::kOnly;
      absl::StatusOr<SimilarResponse> mr = run(m, "mirror", {rel.at("mirror")});
      if (!mr.ok()) return kExitFailure;
      for (const SimilarResult& s : mr->results)
        if (s.part_id == rel.at("mirror")) {
          rows["mirror"][1].flagged += s.mirrored ? 1 : 0;
          rows["mirror"][1].flag_count++;
        }
    }
    if (rel.count("contains")) {
      absl::StatusOr<PartRecord> rec = (*store)->Get(base);
      if (!rec.ok()) return kExitFailure;
      SimilarQuery f = q;
      for (const FaceInfo& fi : rec->model.faces)
        if (fi.surface != SurfaceType::kPlane) f.faces.push_back(fi.index);
      if (!run(f, "contains", {rel.at("contains")}).ok()) return kExitFailure;
    }
    for (const char* e : {"hole_added", "fillet_changed", "patch_deformed"}) {
      if (!rel.count(e)) continue;
      SimilarQuery eq;
      eq.part_id = rel.at(e);
      eq.top_k = 10;
      std::set<std::string> relatives = whole;
      relatives.erase(rel.at(e));
      relatives.insert(base);
      if (!run(eq, "edited", relatives).ok()) return kExitFailure;
    }
  }
  nlohmann::json table = nlohmann::json::array();
  std::cout << absl::StrFormat("%-9s %-9s %7s %8s %8s %9s %8s %6s  %s\n", "kind", "stage",
                               "queries", "rank-1", "R@5", "R@10", "P@5", "MAP", "");
  for (const auto& [k, what] : kinds) {
    for (int stage = 0; stage < 2; ++stage) {
      const Row& r = rows[k][stage];
      nlohmann::json j = r.Json();
      j["stage"] = stage == 0 ? "ranking" : "verified";
      table.push_back(j);
      const double q = std::max(1, r.queries);
      std::cout << absl::StrFormat("%-9s %-9s %7d %8.3f %8.3f %9.3f %8.3f %6.3f  %s\n", k,
                                   stage == 0 ? "ranking" : "verified", r.queries, r.hit1 / q,
                                   r.recall5 / q, r.recall10 / q, r.precision5 / q, r.ap / q,
                                   r.flag_count ? absl::StrFormat("mirrored flagged %.3f",
                                                                  r.flagged / r.flag_count)
                                                : std::string());
    }
  }
  std::cout << absl::StrFormat("%d queries: ranking %.1f ms, verification %.0f ms per query\n",
                               query_count, rank_ms / std::max(1, query_count),
                               verify_ms / std::max(1, query_count));
  if (args.Has("json")) {
    nlohmann::json out = {{"schema", "isodex.evaluate-similar/1"},
                          {"rows", table},
                          {"queries", query_count},
                          {"rank_ms_mean", rank_ms / std::max(1, query_count)},
                          {"verify_ms_mean", verify_ms / std::max(1, query_count)}};
    if (absl::Status s = WriteText(*args.Get("json"), out.dump(2) + "\n"); !s.ok()) {
      PrintError("evaluate-similar", s);
      return kExitFailure;
    }
  }
  return kExitOk;
}

}  // namespace isodex::cli

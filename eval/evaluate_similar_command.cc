// isodex evaluate-similar: scores inter-model similarity on the generated
// family set (isodex generate OUT --family similar, indexed with
// --part-id stem): per relation to the base part, recall@k, precision@k
// and mean average precision, for the descriptor ranking alone and after
// verification (docs/evaluation.md).
#include <algorithm>
#include <array>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/status_macros.h"
#include "query/similar_search.h"
#include "storage/open_store.h"
#include "tools/args.h"
#include "eval/commands.h"
#include "tools/command_status.h"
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

Args EvaluateSimilarArgs() {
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
  return args;
}

// similar.truth.json: each part's base and relation to it.
struct FamilySet {
  std::map<std::string, Truth> parts;
  std::map<std::string, std::map<std::string, std::string>> family;  // base -> relation -> id
};

absl::StatusOr<FamilySet> ReadFamilySet(const std::string& truth_path) {
  std::ifstream in(truth_path);
  if (!in)
    return absl::NotFoundError(absl::StrCat(
        truth_path, ": cannot read (run isodex generate DIR --family similar first)"));
  nlohmann::json truth;
  try {
    truth = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    return absl::InvalidArgumentError(absl::StrCat(truth_path, ": ", e.what()));
  }
  FamilySet set;
  for (const nlohmann::json& p : truth["parts"]) {
    const Truth t{p["base"], p["relation"]};
    set.parts[p["part_id"]] = t;
    if (!t.base.empty()) set.family[t.base][t.relation] = p["part_id"];
  }
  return set;
}

// The kinds of query and what they find, in the order of the table.
constexpr std::pair<const char*, const char*> kQueryKinds[] = {
    {"moved", "whole part, --mirrored exclude: the moved copy"},
    {"mirror", "whole part, --mirrored only: the mirror copy"},
    {"family", "whole part: moved, mirror and the 3 edited variants"},
    {"edited", "each edited variant: its 5 whole-part relatives"},
    {"contains", "--faces (non-planar faces of the base): the containing part"}};

// The queries run so far and their scores.
class SimilarScorer {
 public:
  SimilarScorer(PartStore& store, std::unique_ptr<SimilarSearch> search,
                std::unique_ptr<SimilarSearch> search5)
      : store_(store), search_(std::move(search)), search5_(std::move(search5)) {
    for (const auto& [k, what] : kQueryKinds)
      for (Row& r : rows_[k]) r.name = k, r.what = what;
  }

  // Runs `q` and scores its ranked and verified lists against `relevant`.
  absl::StatusOr<SimilarResponse> Run(const SimilarQuery& q, const std::string& kind,
                                      const std::set<std::string>& relevant) {
    // The moved and mirror copies have the query's descriptors: the 5
    // nearest candidates are verified for them.
    const bool copy = kind == "moved" || kind == "mirror";
    absl::StatusOr<SimilarResponse> r = (copy ? *search5_ : *search_).Find(q, store_);
    if (!r.ok()) return r.status();
    std::vector<std::string> verified;
    for (const SimilarResult& s : r->results) verified.push_back(s.part_id);
    rows_[kind][0].Add(r->ranked_part_ids, relevant);
    rows_[kind][1].Add(verified, relevant);
    rank_ms_ += r->rank_ms;
    verify_ms_ += r->verify_ms;
    ++query_count_;
    return r;
  }

  // The queries of one base part and its relatives `rel` (relation -> id).
  absl::Status RunFamily(const std::string& base, const std::map<std::string, std::string>& rel);

  // Prints the table on stdout; returns its JSON.
  nlohmann::json PrintTable();

 private:
  PartStore& store_;
  std::unique_ptr<SimilarSearch> search_, search5_;
  // Rows: [0] ranking alone, [1] verified.
  std::map<std::string, std::array<Row, 2>> rows_;
  double rank_ms_ = 0, verify_ms_ = 0;
  int query_count_ = 0;
};

absl::Status SimilarScorer::RunFamily(const std::string& base,
                                      const std::map<std::string, std::string>& rel) {
  SimilarQuery q;
  q.part_id = base;
  q.top_k = 10;
  std::set<std::string> whole;
  for (const char* r : {"moved", "mirror", "hole_added", "fillet_changed", "patch_deformed"})
    if (rel.count(r)) whole.insert(rel.at(r));
  ISODEX_RETURN_IF_ERROR(Run(q, "family", whole).status());
  if (rel.count("moved")) {
    SimilarQuery m = q;
    m.top_k = 5;
    m.mirrored = MirroredMode::kExclude;
    ISODEX_RETURN_IF_ERROR(Run(m, "moved", {rel.at("moved")}).status());
  }
  if (rel.count("mirror")) {
    SimilarQuery m = q;
    m.top_k = 5;
    m.mirrored = MirroredMode::kOnly;
    ISODEX_ASSIGN_OR_RETURN(const SimilarResponse mr, Run(m, "mirror", {rel.at("mirror")}));
    for (const SimilarResult& s : mr.results)
      if (s.part_id == rel.at("mirror")) {
        rows_["mirror"][1].flagged += s.mirrored ? 1 : 0;
        rows_["mirror"][1].flag_count++;
      }
  }
  if (rel.count("contains")) {
    ISODEX_ASSIGN_OR_RETURN(const PartRecord rec, store_.Get(base));
    SimilarQuery f = q;
    for (const FaceInfo& fi : rec.model.faces)
      if (fi.surface != SurfaceType::kPlane) f.faces.push_back(fi.index);
    ISODEX_RETURN_IF_ERROR(Run(f, "contains", {rel.at("contains")}).status());
  }
  for (const char* e : {"hole_added", "fillet_changed", "patch_deformed"}) {
    if (!rel.count(e)) continue;
    SimilarQuery eq;
    eq.part_id = rel.at(e);
    eq.top_k = 10;
    std::set<std::string> relatives = whole;
    relatives.erase(rel.at(e));
    relatives.insert(base);
    ISODEX_RETURN_IF_ERROR(Run(eq, "edited", relatives).status());
  }
  return absl::OkStatus();
}

nlohmann::json SimilarScorer::PrintTable() {
  nlohmann::json table = nlohmann::json::array();
  std::cout << absl::StrFormat("%-9s %-9s %7s %8s %8s %9s %8s %6s  %s\n", "kind", "stage",
                               "queries", "rank-1", "R@5", "R@10", "P@5", "MAP", "");
  for (const auto& [k, what] : kQueryKinds) {
    for (int stage = 0; stage < 2; ++stage) {
      const Row& r = rows_[k][stage];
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
  const int n = std::max(1, query_count_);
  std::cout << absl::StrFormat("%d queries: ranking %.1f ms, verification %.0f ms per query\n",
                               query_count_, rank_ms_ / n, verify_ms_ / n);
  return {{"schema", "isodex.evaluate-similar/1"},
          {"rows", table},
          {"queries", query_count_},
          {"rank_ms_mean", rank_ms_ / n},
          {"verify_ms_mean", verify_ms_ / n}};
}

// The store (read-only), checked to hold every part of the family set.
absl::StatusOr<std::unique_ptr<PartStore>> OpenFamilyStore(const std::string& db,
                                                             const FamilySet& set,
                                                             const std::string& truth_path) {
  OpenStoreOptions so;
  so.read_only = true;
  so.create = false;
  ISODEX_ASSIGN_OR_RETURN(std::unique_ptr<PartStore> store, OpenPartStore(db, so));
  for (const auto& [id, t] : set.parts)
    if (!store->GetSummary(id).ok())
      return absl::NotFoundError(absl::StrCat("part '", id, "' of ", truth_path, " is not in ",
                                              db, " (index DIR with --part-id stem)"));
  return store;
}

}  // namespace

absl::Status RunEvaluateSimilar(int argc, char** argv) {
  Args args = EvaluateSimilarArgs();
  if (std::optional<absl::Status> done = ParseOrHelp(args, argc, argv)) return *done;
  if (args.positional().size() != 1 || !args.Get("db"))
    return UsageError("expects one DIR argument and --db FILE");
  absl::StatusOr<int64_t> candidates = args.GetInt("candidates", 10, 10, 1000);
  if (!candidates.ok()) return AsUsageError(candidates.status());
  const std::string truth_path = args.positional()[0] + "/similar.truth.json";
  ISODEX_ASSIGN_OR_RETURN(const FamilySet set, ReadFamilySet(truth_path));
  const std::string db = *args.Get("db");
  ISODEX_ASSIGN_OR_RETURN(std::unique_ptr<PartStore> store,
                          OpenFamilyStore(db, set, truth_path));
  SimilarOptions options;
  options.verify_candidates = static_cast<int32_t>(*candidates);
  ISODEX_ASSIGN_OR_RETURN(std::unique_ptr<SimilarSearch> search,
                          OpenSimilarSearch(*store, db, options));
  SimilarOptions few = options;
  few.verify_candidates = 5;
  ISODEX_ASSIGN_OR_RETURN(std::unique_ptr<SimilarSearch> search5,
                          OpenSimilarSearch(*store, db, few));
  SimilarScorer scorer(*store, std::move(search), std::move(search5));
  for (const auto& [base, rel] : set.family) {
    std::cerr << "evaluate-similar: " << base << "\n";
    ISODEX_RETURN_IF_ERROR(scorer.RunFamily(base, rel));
  }
  const nlohmann::json out = scorer.PrintTable();
  if (args.Has("json")) ISODEX_RETURN_IF_ERROR(WriteText(*args.Get("json"), out.dump(2) + "\n"));
  return absl::OkStatus();
}

}  // namespace isodex::cli

// isodex similar, isodex duplicates: inter-model similarity over a store
// (query/similar_search.h). Both open the store read-only: a --file query
// never adds its model.
#include <algorithm>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "indexer/detect_file.h"
#include "query/similar_search.h"
#include "storage/sqlite_store.h"
#include "tools/args.h"
#include "tools/commands.h"
#include "tools/detection_json.h"
#include "tools/model_input.h"
#include "tools/output.h"
#include "tools/similar_json.h"

namespace isodex::cli {
namespace {

absl::StatusOr<std::vector<int32_t>> ParseFaces(const std::string& text) {
  std::vector<int32_t> faces;
  for (absl::string_view part : absl::StrSplit(text, ',')) {
    int32_t f = 0;
    if (!absl::SimpleAtoi(part, &f) || f < 0)
      return absl::InvalidArgumentError(absl::StrCat(
          "--faces: '", part, "' is not a face index (expected e.g. --faces 3,4,7)"));
    faces.push_back(f);
  }
  if (faces.empty()) return absl::InvalidArgumentError("--faces: no face given");
  return faces;
}

absl::StatusOr<MirroredMode> ParseMirrored(const std::string& s) {
  if (s == "include") return MirroredMode::kInclude;
  if (s == "exclude") return MirroredMode::kExclude;
  if (s == "only") return MirroredMode::kOnly;
  return absl::InvalidArgumentError(
      absl::StrCat("--mirrored: unknown value '", s, "' (known: include, exclude, only)"));
}

// The sampling settings the store's parts were indexed with (the detector
// configuration string, indexer/model_work.h), so that an uploaded model
// is sampled alike; defaults for anything not found.
SamplingOptions StoreSampling(PartStore& store, const Args& args) {
  SamplingOptions s;
  ListOptions lo;
  lo.page_size = 1;
  lo.status = PartStatus::kIndexed;
  absl::StatusOr<ListPage> page = store.List(lo);
  if (!page.ok() || page->parts.empty()) return s;
  for (absl::string_view tok : absl::StrSplit(page->parts[0].detector_version, ' ')) {
    std::pair<std::string, std::string> kv = absl::StrSplit(tok, absl::MaxSplits('=', 1));
    double d = 0;
    int64_t i = 0;
    if (kv.first == "spacing" && absl::SimpleAtod(kv.second, &d)) s.spacing = d;
    if (kv.first == "target-points" && absl::SimpleAtoi(kv.second, &i)) s.target_points = i;
    if (kv.first == "pairing-samples" && absl::SimpleAtoi(kv.second, &i)) s.pairing_samples = i;
    if (kv.first == "seed" && absl::SimpleAtoi(kv.second, &i)) s.seed = i;
  }
  return s;
}

}  // namespace

nlohmann::json SimilarResponseJson(const SimilarResponse& r) {
  nlohmann::json query = {{"part_id", r.query_part_id}, {"faces", r.faces}};
  nlohmann::json results = nlohmann::json::array();
  for (const SimilarResult& s : r.results) {
    nlohmann::json matches = nlohmann::json::array();
    for (const FaceMatch& m : s.matches)
      matches.push_back({{"query_faces", m.query_faces}, {"candidate_faces", m.candidate_faces}});
    results.push_back({{"part_id", s.part_id},
                       {"rank", s.rank},
                       {"score", s.score},
                       {"class", std::string(IsometryClassName(s.cls))},
                       {"mirrored", s.mirrored},
                       {"matrix", MatrixJson(s.transform)},
                       {"coverage_query", s.coverage_query},
                       {"coverage_candidate", s.coverage_candidate},
                       {"rms_deviation", s.rms_deviation},
                       {"matches", matches},
                       {"descriptor_distance", s.descriptor_distance}});
  }
  return {{"schema", "isodex.similar/1"},
          {"query", query},
          {"results", results},
          {"rank_ms", r.rank_ms},
          {"verify_ms", r.verify_ms}};
}

int RunSimilar(int argc, char** argv) {
  Args args("isodex similar",
            "isodex similar (PART_ID | --file MODEL) --db FILE [--faces 3,4,7] [--top K]\n"
            "                      [--min-score X] [--mirrored include|exclude|only] [--json]",
            "Finds the stored parts that share patches with a part: candidates ranked by\n"
            "pose-invariant descriptors, then verified by pairing, voting and region growing\n"
            "between the two nets. Each result gives the isometry query -> candidate and its\n"
            "class (mirrored: an indirect isometry, a left/right-hand part), the matched faces,\n"
            "the coverage of both parts and the RMS deviation (mm). The store is only read:\n"
            "a --file model is not added to it.");
  args.Positional("PART_ID", "a part of the store (or --file MODEL)");
  args.Option("db", "FILE", "the store (isodex index --db FILE)");
  args.Option("file", "MODEL", "query with a model file that is not in the store");
  args.Option("faces", "LIST",
              "comma-separated face indices of the query: find parts containing a patch\n"
              "                          like these faces (a feature search)");
  args.Option("top", "K", "results at most", "10");
  args.Option("min-score", "X", "drop results scoring below X, in [0, 1]", "0");
  args.Option("mirrored", "MODE", "include, exclude or only mirror-image (indirect) matches",
              "include");
  args.Option("candidates", "N", "candidates verified after the descriptor ranking", "20");
  args.Flag("json", "print isodex.similar/1 JSON");
  AddSamplingOptions(args);
  if (absl::Status s = args.Parse(argc, argv, 1); !s.ok()) {
    PrintError("similar", s);
    return kExitUsage;
  }
  if (args.help_requested()) {
    std::cout << args.Help();
    return kExitOk;
  }
  const bool by_file = args.Has("file");
  if (by_file ? !args.positional().empty() : args.positional().size() != 1) {
    PrintError("similar", absl::InvalidArgumentError(
                              "expects exactly one of a PART_ID argument and --file MODEL"));
    return kExitUsage;
  }
  if (!args.Get("db") || args.Get("db")->empty()) {
    PrintError("similar", absl::InvalidArgumentError("--db FILE is required"));
    return kExitUsage;
  }
  SimilarQuery query;
  if (args.Has("faces")) {
    absl::StatusOr<std::vector<int32_t>> faces = ParseFaces(*args.Get("faces"));
    if (!faces.ok()) {
      PrintError("similar", faces.status());
      return kExitUsage;
    }
    query.faces = *faces;
  }
  absl::StatusOr<int64_t> top = args.GetInt("top", 10, 1, 1000);
  absl::StatusOr<double> min_score = args.GetDouble("min-score", 0.0, 0.0, 1.0);
  absl::StatusOr<int64_t> candidates = args.GetInt("candidates", 20, 1, 10000);
  absl::StatusOr<MirroredMode> mirrored = ParseMirrored(args.GetOr("mirrored", "include"));
  for (const absl::Status& s :
       {top.status(), min_score.status(), candidates.status(), mirrored.status()})
    if (!s.ok()) {
      PrintError("similar", s);
      return kExitUsage;
    }
  query.top_k = static_cast<int32_t>(*top);
  query.min_score = *min_score;
  query.mirrored = *mirrored;

  SqliteStoreOptions so;
  so.read_only = true;
  so.create = false;
  absl::StatusOr<std::unique_ptr<SqliteStore>> store = SqliteStore::Open(*args.Get("db"), so);
  if (!store.ok()) {
    PrintError("similar", absl::Status(store.status().code(),
                                       absl::StrCat(*args.Get("db"), ": ",
                                                    store.status().message())));
    return kExitFailure;
  }
  PartRecord uploaded;
  if (by_file) {
    SamplingOptions sampling = StoreSampling(**store, args);
    for (const char* o : {"spacing", "target-points", "pairing-samples", "seed"})
      if (args.Has(o)) {
        absl::StatusOr<SamplingOptions> given = GetSamplingOptions(args);
        if (!given.ok()) {
          PrintError("similar", given.status());
          return kExitUsage;
        }
        sampling = *given;
        break;
      }
    absl::StatusOr<PartRecord> sampled = SampleFile(*args.Get("file"), sampling);
    if (!sampled.ok()) {
      PrintError("similar", sampled.status());
      return kExitFailure;
    }
    uploaded = *std::move(sampled);
    uploaded.source_path = *args.Get("file");
    query.uploaded = &uploaded;
  } else {
    query.part_id = args.positional()[0];
  }
  SimilarOptions options;
  options.verify_candidates = static_cast<int32_t>(*candidates);
  absl::StatusOr<std::unique_ptr<SimilarSearch>> search =
      OpenSimilarSearch(**store, *args.Get("db"), options);
  if (!search.ok()) {
    PrintError("similar", search.status());
    return kExitFailure;
  }
  absl::StatusOr<SimilarResponse> response = (*search)->Find(query, **store);
  if (!response.ok()) {
    PrintError("similar", response.status());
    return absl::IsInvalidArgument(response.status()) ? kExitUsage : kExitFailure;
  }
  if (args.Has("json")) {
    std::cout << SimilarResponseJson(*response).dump(2) << "\n";
    return kExitOk;
  }
  std::cout << absl::StrFormat(
      "query %s%s: %d results (ranking %.1f ms, verification %.0f ms)\n",
      by_file ? *args.Get("file") : query.part_id,
      query.faces.empty() ? "" : absl::StrCat(" faces ", absl::StrJoin(response->faces, ",")),
      response->results.size(), response->rank_ms, response->verify_ms);
  for (const SimilarResult& r : response->results) {
    std::cout << absl::StrFormat(
        "%3d  %-32s score %.3f  %-16s%s cover %.3f/%.3f  rms %.2g mm\n", r.rank, r.part_id,
        r.score, std::string(IsometryClassName(r.cls)), r.mirrored ? " (mirrored)" : "",
        r.coverage_query, r.coverage_candidate, r.rms_deviation);
    std::vector<std::string> m;
    for (const FaceMatch& f : r.matches)
      m.push_back(absl::StrCat("[", absl::StrJoin(f.query_faces, ","), "]->[",
                               absl::StrJoin(f.candidate_faces, ","), "]"));
    if (!m.empty()) std::cout << "     faces " << absl::StrJoin(m, " ") << "\n";
  }
  return kExitOk;
}

int RunDuplicates(int argc, char** argv) {
  Args args("isodex duplicates", "isodex duplicates --db FILE [--min-coverage 0.98] [--json]",
            "Groups of near-identical parts of a store (moved copies, and mirror images,\n"
            "flagged), for vault clean-up: parts whose descriptors are near are verified\n"
            "pairwise; two parts are near-identical when each covers at least\n"
            "--min-coverage of the other.");
  args.Option("db", "FILE", "the store (isodex index --db FILE)");
  args.Option("min-coverage", "X", "coverage both ways, in [0, 1]", "0.98");
  args.Flag("json", "print isodex.duplicates/1 JSON");
  if (absl::Status s = args.Parse(argc, argv, 1); !s.ok()) {
    PrintError("duplicates", s);
    return kExitUsage;
  }
  if (args.help_requested()) {
    std::cout << args.Help();
    return kExitOk;
  }
  if (!args.positional().empty()) {
    PrintError("duplicates", absl::InvalidArgumentError("takes no positional argument"));
    return kExitUsage;
  }
  if (!args.Get("db") || args.Get("db")->empty()) {
    PrintError("duplicates", absl::InvalidArgumentError("--db FILE is required"));
    return kExitUsage;
  }
  absl::StatusOr<double> cov = args.GetDouble("min-coverage", 0.98, 0.0, 1.0);
  if (!cov.ok()) {
    PrintError("duplicates", cov.status());
    return kExitUsage;
  }
  SqliteStoreOptions so;
  so.read_only = true;
  so.create = false;
  absl::StatusOr<std::unique_ptr<SqliteStore>> store = SqliteStore::Open(*args.Get("db"), so);
  if (!store.ok()) {
    PrintError("duplicates", absl::Status(store.status().code(),
                                          absl::StrCat(*args.Get("db"), ": ",
                                                       store.status().message())));
    return kExitFailure;
  }
  DuplicateOptions options;
  options.min_coverage = *cov;
  absl::StatusOr<std::vector<DuplicateGroup>> groups =
      FindDuplicates(**store, *args.Get("db"), options);
  if (!groups.ok()) {
    PrintError("duplicates", groups.status());
    return kExitFailure;
  }
  if (args.Has("json")) {
    nlohmann::json gj = nlohmann::json::array();
    for (const DuplicateGroup& g : *groups) {
      nlohmann::json members = nlohmann::json::array();
      for (const DuplicateMember& m : g.members)
        members.push_back({{"part_id", m.part_id},
                           {"mirrored", m.mirrored},
                           {"class", std::string(IsometryClassName(m.cls))},
                           {"coverage", m.coverage}});
      gj.push_back({{"members", members}});
    }
    std::cout << nlohmann::json{{"schema", "isodex.duplicates/1"}, {"groups", gj}}.dump(2)
              << "\n";
    return kExitOk;
  }
  std::cout << groups->size() << " groups of near-identical parts\n";
  for (size_t i = 0; i < groups->size(); ++i) {
    std::vector<std::string> names;
    for (const DuplicateMember& m : (*groups)[i].members)
      names.push_back(m.mirrored ? absl::StrCat(m.part_id, " (mirrored)") : m.part_id);
    std::cout << "group " << i + 1 << ": " << absl::StrJoin(names, ", ") << "\n";
  }
  return kExitOk;
}

}  // namespace isodex::cli

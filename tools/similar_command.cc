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
#include "core/status_macros.h"
#include "indexer/detect_file.h"
#include "query/similar_search.h"
#include "storage/open_store.h"
#include "tools/args.h"
#include "tools/command_status.h"
#include "tools/commands.h"
#include "tools/isolated_model.h"
#include "tools/detection_json.h"
#include "tools/model_input.h"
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

namespace {

Args SimilarArgs() {
  Args args("isodex similar",
            "isodex similar (PART_ID | --file MODEL) --db DB [--faces 3,4,7] [--top K]\n"
            "                      [--min-score X] [--mirrored include|exclude|only] [--json]",
            "Finds the stored parts that share patches with a part: candidates ranked by\n"
            "pose-invariant descriptors, then verified by pairing, voting and region growing\n"
            "between the two nets. Each result gives the isometry query -> candidate and its\n"
            "class (mirrored: an indirect isometry, a left/right-hand part), the matched faces,\n"
            "the coverage of both parts and the RMS deviation (mm). The store is only read:\n"
            "a --file model is not added to it.");
  args.Positional("PART_ID", "a part of the store (or --file MODEL)");
  args.Option("db", "DB", "the store (isodex index --db DB): SQLite file or postgresql:// URI");
  args.Option("file", "MODEL", "query with a model file that is not in the store");
  AddWorkerOptions(args, "with --file: give up on reading MODEL after S seconds (a worker reads it)");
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
  return args;
}

// The query's options (not its part or model) and the candidates to verify.
absl::StatusOr<std::pair<SimilarQuery, SimilarOptions>> GetSimilarQuery(const Args& args) {
  SimilarQuery query;
  if (args.Has("faces")) {
    absl::StatusOr<std::vector<int32_t>> faces = ParseFaces(*args.Get("faces"));
    if (!faces.ok()) return AsUsageError(faces.status());
    query.faces = *faces;
  }
  absl::StatusOr<int64_t> top = args.GetInt("top", 10, 1, 1000);
  absl::StatusOr<double> min_score = args.GetDouble("min-score", 0.0, 0.0, 1.0);
  absl::StatusOr<int64_t> candidates = args.GetInt("candidates", 20, 1, 10000);
  absl::StatusOr<MirroredMode> mirrored = ParseMirrored(args.GetOr("mirrored", "include"));
  ISODEX_RETURN_IF_ERROR(AsUsageError(FirstError(
      {top.status(), min_score.status(), candidates.status(), mirrored.status()})));
  query.top_k = static_cast<int32_t>(*top);
  query.min_score = *min_score;
  query.mirrored = *mirrored;
  SimilarOptions options;
  options.verify_candidates = static_cast<int32_t>(*candidates);
  return std::make_pair(query, options);
}

// The store, read-only; errors name the database.
absl::StatusOr<std::unique_ptr<PartStore>> OpenReadOnly(const std::string& db) {
  OpenStoreOptions so;
  so.read_only = true;
  so.create = false;
  absl::StatusOr<std::unique_ptr<PartStore>> store = OpenPartStore(db, so);
  if (!store.ok())
    return absl::Status(store.status().code(),
                        absl::StrCat(StoreDisplayName(db), ": ", store.status().message()));
  return store;
}

// The --file model, sampled as the store's parts were unless sampling
// options are given.
absl::StatusOr<PartRecord> SampleQueryFile(const Args& args, PartStore& store) {
  SamplingOptions sampling = StoreSampling(store, args);
  for (const char* o : {"spacing", "target-points", "pairing-samples", "seed"})
    if (args.Has(o)) {
      absl::StatusOr<SamplingOptions> given = GetSamplingOptions(args);
      if (!given.ok()) return AsUsageError(given.status());
      sampling = *given;
      break;
    }
  ISODEX_ASSIGN_OR_RETURN(const WorkerLimits limits, GetWorkerLimits(args));
  ISODEX_ASSIGN_OR_RETURN(PartRecord uploaded, SampleInWorker(*args.Get("file"), sampling, limits));
  uploaded.source_path = *args.Get("file");
  return uploaded;
}

std::string SimilarTable(const SimilarResponse& response, const std::string& query_name,
                         bool feature_search) {
  std::ostringstream out;
  out << absl::StrFormat(
      "query %s%s: %d results (ranking %.1f ms, verification %.0f ms)\n", query_name,
      feature_search ? absl::StrCat(" faces ", absl::StrJoin(response.faces, ",")) : "",
      response.results.size(), response.rank_ms, response.verify_ms);
  for (const SimilarResult& r : response.results) {
    out << absl::StrFormat(
        "%3d  %-32s score %.3f  %-16s%s cover %.3f/%.3f  rms %.2g mm\n", r.rank, r.part_id,
        r.score, std::string(IsometryClassName(r.cls)), r.mirrored ? " (mirrored)" : "",
        r.coverage_query, r.coverage_candidate, r.rms_deviation);
    std::vector<std::string> m;
    for (const FaceMatch& f : r.matches)
      m.push_back(absl::StrCat("[", absl::StrJoin(f.query_faces, ","), "]->[",
                               absl::StrJoin(f.candidate_faces, ","), "]"));
    if (!m.empty()) out << "     faces " << absl::StrJoin(m, " ") << "\n";
  }
  return out.str();
}

nlohmann::json DuplicatesJson(const std::vector<DuplicateGroup>& groups) {
  nlohmann::json gj = nlohmann::json::array();
  for (const DuplicateGroup& g : groups) {
    nlohmann::json members = nlohmann::json::array();
    for (const DuplicateMember& m : g.members)
      members.push_back({{"part_id", m.part_id},
                         {"mirrored", m.mirrored},
                         {"class", std::string(IsometryClassName(m.cls))},
                         {"coverage", m.coverage}});
    gj.push_back({{"members", members}});
  }
  return {{"schema", "isodex.duplicates/1"}, {"groups", gj}};
}

}  // namespace

absl::Status RunSimilar(int argc, char** argv) {
  Args args = SimilarArgs();
  if (std::optional<absl::Status> done = ParseOrHelp(args, argc, argv)) return *done;
  const bool by_file = args.Has("file");
  if (by_file ? !args.positional().empty() : args.positional().size() != 1)
    return UsageError("expects exactly one of a PART_ID argument and --file MODEL");
  if (!args.Get("db") || args.Get("db")->empty()) return UsageError("--db DB is required");
  ISODEX_ASSIGN_OR_RETURN(auto settings, GetSimilarQuery(args));
  auto& [query, options] = settings;
  const std::string db = *args.Get("db");
  ISODEX_ASSIGN_OR_RETURN(std::unique_ptr<PartStore> store, OpenReadOnly(db));
  PartRecord uploaded;
  if (by_file) {
    ISODEX_ASSIGN_OR_RETURN(uploaded, SampleQueryFile(args, *store));
    query.uploaded = &uploaded;
  } else {
    query.part_id = args.positional()[0];
  }
  ISODEX_ASSIGN_OR_RETURN(std::unique_ptr<SimilarSearch> search,
                          OpenSimilarSearch(*store, db, options));
  absl::StatusOr<SimilarResponse> response = search->Find(query, *store);
  // A bad face list or an unknown part is the caller's mistake.
  if (absl::IsInvalidArgument(response.status())) return AsUsageError(response.status());
  if (!response.ok()) return response.status();
  if (args.Has("json")) {
    std::cout << SimilarResponseJson(*response).dump(2) << "\n";
    return absl::OkStatus();
  }
  std::cout << SimilarTable(*response, by_file ? *args.Get("file") : query.part_id,
                            !query.faces.empty());
  return absl::OkStatus();
}

absl::Status RunDuplicates(int argc, char** argv) {
  Args args("isodex duplicates", "isodex duplicates --db DB [--min-coverage 0.98] [--json]",
            "Groups of near-identical parts of a store (moved copies, and mirror images,\n"
            "flagged), for vault clean-up: parts whose descriptors are near are verified\n"
            "pairwise; two parts are near-identical when each covers at least\n"
            "--min-coverage of the other.");
  args.Option("db", "DB", "the store (isodex index --db DB): SQLite file or postgresql:// URI");
  args.Option("min-coverage", "X", "coverage both ways, in [0, 1]", "0.98");
  args.Flag("json", "print isodex.duplicates/1 JSON");
  if (std::optional<absl::Status> done = ParseOrHelp(args, argc, argv)) return *done;
  if (!args.positional().empty()) return UsageError("takes no positional argument");
  if (!args.Get("db") || args.Get("db")->empty()) return UsageError("--db DB is required");
  absl::StatusOr<double> cov = args.GetDouble("min-coverage", 0.98, 0.0, 1.0);
  if (!cov.ok()) return AsUsageError(cov.status());
  const std::string db = *args.Get("db");
  ISODEX_ASSIGN_OR_RETURN(std::unique_ptr<PartStore> store, OpenReadOnly(db));
  DuplicateOptions options;
  options.min_coverage = *cov;
  ISODEX_ASSIGN_OR_RETURN(const std::vector<DuplicateGroup> groups,
                          FindDuplicates(*store, db, options));
  if (args.Has("json")) {
    std::cout << DuplicatesJson(groups).dump(2) << "\n";
    return absl::OkStatus();
  }
  std::cout << groups.size() << " groups of near-identical parts\n";
  for (size_t i = 0; i < groups.size(); ++i) {
    std::vector<std::string> names;
    for (const DuplicateMember& m : groups[i].members)
      names.push_back(m.mirrored ? absl::StrCat(m.part_id, " (mirrored)") : m.part_id);
    std::cout << "group " << i + 1 << ": " << absl::StrJoin(names, ", ") << "\n";
  }
  return absl::OkStatus();
}

}  // namespace isodex::cli

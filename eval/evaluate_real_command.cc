// isodex evaluate-real: symmetry and similarity on real model files (issue
// 14). For each original: its copies (moved, mirrored, re-exported), its
// symmetry labels, the originals and copies indexed into one store,
// `similar ORIGINAL --top 5`; then the scores (eval/real_evaluation.h).
// The OpenCASCADE stages run in worker processes (eval/real_stages.h), so
// this process only orchestrates, indexes (through the indexer's own
// workers) and queries.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <set>
#include <thread>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_replace.h"
#include "core/status_macros.h"
#include "eval/answer_cache.h"
#include "eval/commands.h"
#include "eval/real_evaluation.h"
#include "indexer/indexer.h"
#include "indexer/model_work.h"
#include "indexer/progress.h"
#include "indexer/sha256.h"
#include "query/similar_search.h"
#include "storage/open_store.h"
#include "storage/vector_rows.h"
#include "tools/args.h"
#include "tools/command_status.h"
#include "tools/model_input.h"
#include "tools/output.h"

namespace isodex::cli {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double Since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

Args EvaluateRealArgs(const WorkerLimits& limits) {
  Args args("isodex evaluate-real",
            "isodex evaluate-real PATH... --out DIR [--per-family N] [--skip-per-family S]\n"
            "       [--spread] [--limit N] [-j N]\n"
            "       [--contains-queries N] [--json FILE|-] [--angle-tolerance DEG]\n"
            "       [--distance-tolerance F] [--label-points N] [--timeout-per-model S]\n"
            "       [--max-memory-mb M] [sampling options]",
            "Scores symmetry and similarity on real model files (STEP, IGES, BREP; folders\n"
            "walked recursively). For each original: writes its moved, mirrored and\n"
            "re-exported copies with their known transforms (DIR/copies), labels its global\n"
            "symmetry by a geometric check that does not use the detector (DIR/labels),\n"
            "indexes originals and copies into DIR/store.db (part ids: the folder's name and\n"
            "the path under it, extension kept), and runs `similar ORIGINAL --top 5`. Scores:\n"
            "  copies       each copy in the top 3 with the right `mirrored` flag (mirrored\n"
            "               exactly when the copy is a mirror image and the part is chiral:\n"
            "               no mirror plane, rotoreflection, inversion or axis of revolution\n"
            "               in its labels), by family and copy kind, with the misses; and\n"
            "               again with chirality at the flag's 1% margin (no indirect\n"
            "               label element mapping 99% of the surface);\n"
            "  symmetry     label recall (each labelled mirror plane and rotation axis, with\n"
            "               its order, among the elements of the group the detector's\n"
            "               whole-part symmetries generate), exact point-group agreement,\n"
            "               and false generators (a generator of the detected point group\n"
            "               mapping less than 90% of the surface onto itself by the labels'\n"
            "               surface test);\n"
            "  contains     for the Connector_PinHeader_* families among the inputs: a --faces\n"
            "               query with every face of a 1xN header must find the same\n"
            "               variant's 1x(N+1) ... 1x(N+5) in its top 10 (R@10), in\n"
            "               DIR/contains.db (the originals without their copies);\n"
            "  times        per stage.\n"
            "A subset is taken before anything runs: of each family (the immediate\n"
            "subfolder of a PATH), its first S files skipped, then its first N (or N spread\n"
            "evenly over the rest), then the first N of those, in part id order.\n"
            "Copies, labels and index results are kept in DIR and reused when current, and\n"
            "so are the answers of `similar` (DIR/similar-answers.tsv, for the same store\n"
            "content and the same isodex binary), so a rerun only does what changed. Each\n"
            "OpenCASCADE stage runs per model in a worker process under the time and memory\n"
            "limits. Prints the tables on stdout and progress on stderr. Exit 0 when the\n"
            "evaluation ran (models that failed are counted and listed), 1 when it could\n"
            "not, 2 on bad usage.");
  args.Positional("PATH", "a model file or a folder of them (walked recursively)");
  args.Option("out", "DIR", "the work folder: copies, labels, stores (created if missing)");
  args.Option("per-family", "N", "the first N models of each family (0: all)", "0");
  args.Option("skip-per-family", "S",
              "skip the first S models of each family first (a held-out sample: those\n"
              "                          a table was tuned on)",
              "0");
  args.Flag("spread",
            "take the N of each family evenly spread over its models instead of the\n"
            "                          first N");
  args.Option("limit", "N", "then the first N models (0: all)", "0");
  args.Option("j", "N",
              "worker processes at once, and similar queries at once (each on one thread)",
              absl::StrCat(DefaultWorkerCount()));
  args.Option("contains-queries", "N",
              "pin-header contains queries per family (0: none); each indexes its\n"
              "                          query and up to 5 targets",
              "10");
  args.Option("json", "FILE", "also write the scores and every row as JSON (- for stdout)");
  args.Flag("no-reexport", "write only the moved and mirrored copies of each original");
  args.Flag("copies-only",
            "write the copies and DIR/copies.csv (part_id,file_path,kind of every\n"
            "                          original and copy, an `isodex index --part-id` manifest), then stop");
  args.Option("angle-tolerance", "DEG", "a detected element matches a label within this angle",
              "2");
  args.Option("distance-tolerance", "F",
              "... and within F times the diagonal (plane offset, axis lines)", "0.005");
  args.Option("label-points", "N", "net points of the labels' sampling", "30000");
  args.Option("timeout-per-model", "S", "seconds a model may take in a stage (0: none)",
              absl::StrCat(limits.timeout_s));
  args.Option("max-memory-mb", "M", "address space limit of a worker in MiB (0: none)",
              absl::StrCat(limits.max_memory_mb));
  AddSamplingOptions(args);
  return args;
}

struct RealSettings {
  std::vector<std::string> inputs;
  std::string out;
  int32_t per_family = 0, limit = 0, contains_queries = 10, skip_per_family = 0;
  bool copies_only = false, reexport = true, spread = false;
  StageOptions stage;
  SamplingOptions sampling;
  LabelSettings labels;
  ElementTolerances tolerances;
  std::string detector_version;
};

absl::StatusOr<RealSettings> GetRealSettings(const Args& args, const WorkerLimits& limits) {
  if (args.positional().empty()) return UsageError("expects at least one PATH");
  if (!args.Get("out") || args.Get("out")->empty()) return UsageError("--out DIR is required");
  absl::StatusOr<int64_t> per_family = args.GetInt("per-family", 0, 0, 1 << 30);
  absl::StatusOr<int64_t> limit = args.GetInt("limit", 0, 0, 1 << 30);
  absl::StatusOr<int64_t> skip = args.GetInt("skip-per-family", 0, 0, 1 << 30);
  absl::StatusOr<int64_t> workers = args.GetInt("j", DefaultWorkerCount(), 1, 1024);
  absl::StatusOr<int64_t> contains = args.GetInt("contains-queries", 10, 0, 1 << 20);
  absl::StatusOr<double> angle = args.GetDouble("angle-tolerance", 2.0, 0.0, 90.0);
  absl::StatusOr<double> distance = args.GetDouble("distance-tolerance", 0.005, 0.0, 1.0);
  absl::StatusOr<int64_t> points = args.GetInt("label-points", 30000, 100, 10'000'000);
  absl::StatusOr<double> timeout = args.GetDouble("timeout-per-model", limits.timeout_s, 0, 1e9);
  absl::StatusOr<int64_t> memory = args.GetInt("max-memory-mb", limits.max_memory_mb, 0, 1 << 30);
  absl::StatusOr<SamplingOptions> sampling = GetSamplingOptions(args);
  ISODEX_RETURN_IF_ERROR(AsUsageError(FirstError(
      {per_family.status(), limit.status(), skip.status(), workers.status(), contains.status(), angle.status(),
       distance.status(), points.status(), timeout.status(), memory.status(), sampling.status()})));
  RealSettings s;
  s.inputs = args.positional();
  s.out = *args.Get("out");
  s.per_family = static_cast<int32_t>(*per_family);
  s.limit = static_cast<int32_t>(*limit);
  s.skip_per_family = static_cast<int32_t>(*skip);
  s.spread = args.Has("spread");
  s.contains_queries = static_cast<int32_t>(*contains);
  s.copies_only = args.Has("copies-only");
  s.reexport = !args.Has("no-reexport");
  s.stage.workers = static_cast<int32_t>(*workers);
  s.stage.limits.timeout_s = *timeout;
  s.stage.limits.max_memory_mb = *memory;
  // The copies and labels stages write files from their workers.
  s.stage.limits.max_file_bytes = -1;
  s.sampling = *sampling;
  s.labels.target_points = static_cast<int32_t>(*points);
  s.tolerances.angle_deg = *angle;
  s.tolerances.distance = *distance;
  s.detector_version = DetectorConfig(ISODEX_DETECTOR_VERSION, *sampling);
  return s;
}

nlohmann::json SettingsJson(const RealSettings& s, size_t originals) {
  return {{"inputs", s.inputs},
          {"per_family", s.per_family},
          {"skip_per_family", s.skip_per_family},
          {"spread", s.spread},
          {"limit", s.limit},
          {"originals", originals},
          {"contains_queries", s.contains_queries},
          {"detector_version", s.detector_version},
          {"label_points", s.labels.target_points},
          {"label_min_coverage", s.labels.labels.min_coverage},
          {"label_distance_tolerance", s.labels.labels.distance_tolerance}};
}

// "evaluate-real: copies [3/65] kicad/Package_SO/SOIC-8.step (1.2 s)".
void ReportOutcome(const char* stage, size_t done, size_t total, const std::string& id,
                   const StageOutcome& o) {
  const std::string what = o.cached        ? "cached"
                           : o.status.ok() ? absl::StrFormat("%.1f s", o.seconds)
                                           : absl::StrCat("failed: ", o.status.message());
  std::cerr << absl::StrFormat("evaluate-real: %s [%d/%d] %s (%s)\n", stage, done, total, id, what);
}

StageTime TimeOf(const std::vector<StageOutcome>& outcomes, Clock::time_point t0) {
  StageTime t;
  t.wall_s = Since(t0);
  for (const StageOutcome& o : outcomes) {
    t.worker_s += o.seconds;
    if (o.cached) {
      ++t.cached;
    } else {
      ++t.ran;
      t.failed += !o.status.ok();
    }
  }
  return t;
}

// The evaluation's state between stages.
struct RealRun {
  RealSettings settings;
  std::vector<RealModel> originals;
  std::vector<ContainsQuery> contains;
  std::vector<CopiesTruth> truths;  // parallel to originals; empty on error
  std::vector<std::string> truth_paths;
  RealEvaluation eval;
  std::string db, contains_db;
};

std::string CopyPartId(const RealModel& original, const ModelCopy& copy) {
  return absl::StrCat("copies/", original.part_id, ".copies/", copy.file);
}

absl::Status RunCopies(RealRun& run) {
  const auto t0 = Clock::now();
  std::vector<CopiesJob> jobs;
  for (const RealModel& m : run.originals)
    jobs.push_back(
        {m.path, (fs::path(run.settings.out) / "copies" / (m.part_id + ".copies")).string()});
  size_t done = 0;
  ISODEX_ASSIGN_OR_RETURN(const std::vector<StageOutcome> outcomes,
                          WriteCopiesInWorkers(jobs, /*seed=*/1, run.settings.reexport,
                                               run.settings.stage,
                                               [&](size_t i, const StageOutcome& o) {
                                                 ReportOutcome("copies", ++done, jobs.size(),
                                                               run.originals[i].part_id, o);
                                               }));
  run.truths.assign(jobs.size(), CopiesTruth{});
  run.truth_paths.assign(jobs.size(), "");
  for (size_t i = 0; i < jobs.size(); ++i) {
    RealModelRow& row = run.eval.rows[i];
    absl::StatusOr<CopiesTruth> truth = outcomes[i].status.ok()
                                            ? ReadCopiesTruth(CopiesTruthPath(jobs[i]))
                                            : absl::StatusOr<CopiesTruth>(outcomes[i].status);
    if (!truth.ok()) {
      row.copies_error = std::string(truth.status().message());
      continue;
    }
    run.truths[i] = *std::move(truth);
    run.truth_paths[i] = CopiesTruthPath(jobs[i]);
    row.faces = run.truths[i].face_count;
  }
  run.eval.times["copies"] = TimeOf(outcomes, t0);
  return absl::OkStatus();
}

// DIR/copies.csv: the originals and their copies under the part ids the
// evaluation indexes them by, so a store indexed from it is the one the
// evaluation reuses. Prints how many copies were written and which
// originals failed.
absl::Status WriteCopiesManifest(const RealRun& run) {
  std::string csv = "part_id,file_path,kind\n";
  const auto field = [](const std::string& v) {
    return absl::StrCat("\"", absl::StrReplaceAll(v, {{"\"", "\"\""}}), "\"");
  };
  size_t copies = 0, failed = 0;
  for (size_t i = 0; i < run.originals.size(); ++i) {
    const RealModel& m = run.originals[i];
    csv += absl::StrCat(field(m.part_id), ",", field(fs::absolute(m.path).string()),
                        ",original\n");
    if (!run.eval.rows[i].copies_error.empty()) {
      ++failed;
      std::cout << "copies failed: " << m.part_id << ": " << run.eval.rows[i].copies_error << "\n";
      continue;
    }
    for (const ModelCopy& c : run.truths[i].copies) {
      csv += absl::StrCat(field(CopyPartId(m, c)), ",",
                          field(fs::absolute(CopyFilePath(run.truth_paths[i], c)).string()), ",",
                          std::string(CopyKindName(c.kind)), "\n");
      ++copies;
    }
  }
  const std::string path = (fs::path(run.settings.out) / "copies.csv").string();
  ISODEX_RETURN_IF_ERROR(WriteText(path, csv));
  std::cout << absl::StrFormat("%d originals, %d copies, %d originals without copies: %s\n",
                               run.originals.size(), copies, failed, path);
  return absl::OkStatus();
}

// Removes the parts of `store` that are not among `jobs` (an earlier run
// on another subset), so the store holds exactly this run's parts.
absl::Status PruneStore(PartStore& store, const std::vector<ModelJob>& jobs) {
  std::set<std::string> keep;
  for (const ModelJob& j : jobs) keep.insert(j.part_id);
  std::vector<std::string> stale;
  ListOptions lo;
  lo.page_size = kMaxPageSize;
  do {
    ISODEX_ASSIGN_OR_RETURN(const ListPage page, store.List(lo));
    for (const PartSummary& p : page.parts)
      if (!keep.count(p.part_id)) stale.push_back(p.part_id);
    lo.page_token = page.next_page_token;
  } while (!lo.page_token.empty());
  for (const std::string& id : stale) ISODEX_RETURN_IF_ERROR(store.Delete(id));
  return absl::OkStatus();
}

absl::StatusOr<IndexSummary> IndexInto(const std::string& db, const std::vector<ModelJob>& jobs,
                                       const RealSettings& s) {
  ISODEX_ASSIGN_OR_RETURN(std::unique_ptr<PartStore> store, OpenPartStore(db));
  ISODEX_RETURN_IF_ERROR(PruneStore(*store, jobs));
  IndexOptions options;
  options.workers = s.stage.workers;
  options.limits = s.stage.limits;
  options.detector_version = s.detector_version;
  DetectOptions detect;
  detect.seed = s.sampling.seed;
  const bool terminal = ::isatty(STDERR_FILENO) == 1;
  std::cerr << absl::StrFormat("evaluate-real: indexing %d models into %s\n", jobs.size(), db);
  ProgressPrinter progress(stderr, terminal);
  absl::StatusOr<IndexSummary> summary =
      IndexModels(jobs, *store, DetectionWork(s.sampling, detect), options, &progress);
  progress.Finish();
  return summary;
}

StageTime IndexTime(const IndexSummary& s) {
  StageTime t;
  t.wall_s = s.wall_s;
  t.worker_s = s.worker_s;
  t.ran = s.indexed + s.failed;
  t.cached = s.skipped;
  t.failed = s.failed;
  return t;
}

// The originals and their copies into DIR/store.db.
absl::Status RunIndex(RealRun& run) {
  std::vector<ModelJob> jobs;
  for (size_t i = 0; i < run.originals.size(); ++i) {
    jobs.push_back({run.originals[i].part_id, run.originals[i].path, {}});
    for (const ModelCopy& c : run.truths[i].copies)
      jobs.push_back({CopyPartId(run.originals[i], c), CopyFilePath(run.truth_paths[i], c), {}});
  }
  std::sort(jobs.begin(), jobs.end(),
            [](const ModelJob& a, const ModelJob& b) { return a.part_id < b.part_id; });
  ISODEX_ASSIGN_OR_RETURN(const IndexSummary summary, IndexInto(run.db, jobs, run.settings));
  run.eval.times["index"] = IndexTime(summary);
  return absl::OkStatus();
}

// The part of `store` stored current for `sha256` (detector version and
// content), or nullopt.
std::optional<PartSummary> CurrentPart(PartStore& store, const std::string& id,
                                       const std::string& sha256, const std::string& version) {
  absl::StatusOr<PartSummary> p = store.GetSummary(id);
  if (!p.ok() || !StoredResultIsCurrent(*p, sha256, version, /*retry_failed=*/false))
    return std::nullopt;
  return *p;
}

// Puts into `to` the records of `from` for `ids` that `to` lacks (current),
// so a part is detected once for both stores.
absl::Status CopyCurrentRecords(const std::string& from_db, const std::string& to_db,
                                const std::vector<ModelJob>& jobs, const std::string& version) {
  ISODEX_ASSIGN_OR_RETURN(std::unique_ptr<PartStore> from, OpenPartStore(from_db));
  ISODEX_ASSIGN_OR_RETURN(std::unique_ptr<PartStore> to, OpenPartStore(to_db));
  for (const ModelJob& j : jobs) {
    absl::StatusOr<PartSummary> p = from->GetSummary(j.part_id);
    if (!p.ok() || p->source_path != j.path) continue;
    if (!CurrentPart(*from, j.part_id, p->sha256, version) ||
        CurrentPart(*to, j.part_id, p->sha256, version))
      continue;
    ISODEX_ASSIGN_OR_RETURN(const PartRecord r, from->Get(j.part_id));
    ISODEX_RETURN_IF_ERROR(to->Put(r));
  }
  return absl::OkStatus();
}

// The originals and the pin headers of the contains queries, without
// copies, into DIR/contains.db.
absl::Status RunContainsIndex(RealRun& run) {
  if (run.contains.empty()) return absl::OkStatus();
  std::map<std::string, ModelJob> jobs;
  for (const RealModel& m : run.originals) jobs[m.part_id] = {m.part_id, m.path, {}};
  for (const ContainsQuery& q : run.contains) {
    jobs[q.query.part_id] = {q.query.part_id, q.query.path, {}};
    for (const RealModel& t : q.targets) jobs[t.part_id] = {t.part_id, t.path, {}};
  }
  std::vector<ModelJob> list;
  for (const auto& [id, j] : jobs) list.push_back(j);
  {
    ISODEX_ASSIGN_OR_RETURN(std::unique_ptr<PartStore> store, OpenPartStore(run.contains_db));
    ISODEX_RETURN_IF_ERROR(PruneStore(*store, list));
  }
  ISODEX_RETURN_IF_ERROR(
      CopyCurrentRecords(run.db, run.contains_db, list, run.settings.detector_version));
  ISODEX_ASSIGN_OR_RETURN(const IndexSummary summary,
                          IndexInto(run.contains_db, list, run.settings));
  run.eval.times["contains-index"] = IndexTime(summary);
  return absl::OkStatus();
}

// The label jobs of the originals, with the whole-part symmetries of those
// indexed to measure; `records` gets each original's record (or error).
std::vector<LabelJob> LabelJobs(RealRun& run, PartStore& store,
                                std::vector<absl::StatusOr<PartRecord>>& records) {
  std::vector<LabelJob> jobs;
  for (size_t i = 0; i < run.originals.size(); ++i) {
    const RealModel& m = run.originals[i];
    LabelJob job{
        m.path, "", (fs::path(run.settings.out) / "labels" / (m.part_id + ".json")).string(), {}};
    absl::StatusOr<PartRecord> r = store.Get(m.part_id);
    if (r.ok() && r->status != PartStatus::kIndexed)
      r = absl::InternalError(absl::StrCat("not indexed: ", r->error));
    if (r.ok()) {
      job.sha256 = r->sha256;
      const PartSymmetry summary =
          WholePartSymmetry(r->detection.symmetries, r->detection.groups, r->model.diagonal);
      for (const WholePartClaim& c : WholePartClaims(r->detection, summary))
        job.measure.push_back(c.transform);
    } else {
      // Not indexed: labelled all the same (its copies need the labels);
      // a file that cannot be read fails in the labelling, named there.
      job.sha256 = Sha256OfFile(m.path).value_or("");
      run.eval.rows[i].index_error = std::string(r.status().message());
    }
    records.push_back(std::move(r));
    jobs.push_back(std::move(job));
  }
  return jobs;
}

absl::Status RunLabels(RealRun& run) {
  const auto t0 = Clock::now();
  ISODEX_ASSIGN_OR_RETURN(std::unique_ptr<PartStore> store, OpenPartStore(run.db));
  std::vector<absl::StatusOr<PartRecord>> records;
  const std::vector<LabelJob> jobs = LabelJobs(run, *store, records);
  size_t done = 0;
  ISODEX_ASSIGN_OR_RETURN(const std::vector<StageOutcome> outcomes,
                          LabelInWorkers(jobs, run.settings.labels, run.settings.stage,
                                         [&](size_t i, const StageOutcome& o) {
                                           ReportOutcome("labels", ++done, jobs.size(),
                                                         run.originals[i].part_id, o);
                                         }));
  for (size_t i = 0; i < jobs.size(); ++i) {
    RealModelRow& row = run.eval.rows[i];
    std::optional<LabelRecord> labels;
    if (outcomes[i].status.ok()) labels = CurrentLabelRecord(jobs[i], run.settings.labels);
    if (!labels) {
      row.labels_error = outcomes[i].status.ok() ? "the label record does not read back"
                                                 : std::string(outcomes[i].status.message());
      continue;
    }
    row.chiral = IsChiral(labels->labels);
    row.chiral_at_margin = IsChiralAtMargin(labels->labels, FlagMargin());
    if (records[i].ok())
      ScoreSymmetry(*labels, records[i]->detection, records[i]->model.diagonal,
                    run.settings.tolerances, row);
  }
  run.eval.times["labels"] = TimeOf(outcomes, t0);
  return absl::OkStatus();
}

// The answer to `similar ORIGINAL --top 5`, and beyond (kAnswer results):
// with the 20 candidates `isodex similar` verifies, its first 5 are those
// of --top 5, and the rest lets a copy that twins of the original push out
// of the first 5 still be located.
constexpr int32_t kAnswer = 20;
constexpr double kTwinCoverage = 0.98;  // as `isodex duplicates`

absl::StatusOr<std::vector<RankedPart>> SimilarAnswer(const std::string& part_id,
                                                      const SimilarSearch& search,
                                                      PartStore& store, double* ms) {
  SimilarQuery q;
  q.part_id = part_id;
  q.top_k = kAnswer;
  ISODEX_ASSIGN_OR_RETURN(const SimilarResponse r, search.Find(q, store));
  std::vector<RankedPart> answer;
  for (const SimilarResult& s : r.results)
    answer.push_back({s.part_id, s.mirrored, std::min(s.coverage_query, s.coverage_candidate)});
  *ms = r.rank_ms + r.verify_ms;
  return answer;
}

// The copies of original i located in `answer`.
void LocateCopies(const RealRun& run, size_t i, const std::vector<RankedPart>& answer,
                  RealModelRow& row) {
  std::set<std::string> own;
  for (const ModelCopy& c : run.truths[i].copies) own.insert(CopyPartId(run.originals[i], c));
  for (const RankedPart& p : answer)
    if (IsTwin(p, own, kTwinCoverage)) row.twins.push_back(p.part_id);
  for (const ModelCopy& c : run.truths[i].copies) {
    CopyFinding f{run.originals[i].part_id, CopyPartId(run.originals[i], c),
                  run.originals[i].family, c.kind, c.mirrored};
    if (row.labels_error.empty()) {
      f.expected_mirrored = c.mirrored && row.chiral;
      f.expected_mirrored_at_margin = c.mirrored && row.chiral_at_margin;
    }
    LocateCopy(answer, own, kTwinCoverage, f);
    row.copies.push_back(f);
  }
}

// The key of the kept answers (eval/answer_cache.h): the binary that
// answers (its own bytes), the query's options and the stamps of every
// vector chunk of the store (a part's key and rows change when it is
// stored again, so the stamps change with anything a query could read).
absl::StatusOr<std::string> AnswerKey(PartStore& store, const SimilarOptions& options) {
  ISODEX_ASSIGN_OR_RETURN(const std::string binary, Sha256OfFile("/proc/self/exe"));
  Sha256 h;
  h.Update(absl::StrCat("isodex evaluate-real answers 1\n", binary, "\n", kAnswer, " ",
                        options.verify_candidates, "\n"));
  for (int k = 0; k < kVectorKindCount; ++k) {
    ISODEX_ASSIGN_OR_RETURN(const std::vector<ChunkStamp> stamps,
                            store.ListVectorChunks(static_cast<VectorKind>(k)));
    for (const ChunkStamp& c : stamps)
      h.Update(absl::StrCat(k, " ", c.key, " ", c.hash, " ", c.rows, "\n"));
  }
  return h.Hex();
}

// The queries run on -j threads, each with its own store connection and
// one verification thread (so a query's time is that of one core); their
// answers are kept in OUT/similar-answers.tsv and reused by a rerun on the
// same store with the same binary.
absl::Status RunSimilar(RealRun& run) {
  const auto t0 = Clock::now();
  ISODEX_ASSIGN_OR_RETURN(std::unique_ptr<PartStore> store, OpenPartStore(run.db));
  const int32_t threads = std::max(1, run.settings.stage.workers);
  SimilarOptions options;
  options.verify_candidates = 20;  // as `isodex similar`
  options.verify_threads = threads > 1 ? 1 : options.verify_threads;
  ISODEX_ASSIGN_OR_RETURN(std::unique_ptr<SimilarSearch> search,
                          OpenSimilarSearch(*store, run.db, options));
  ISODEX_ASSIGN_OR_RETURN(const std::string key, AnswerKey(*store, options));
  const std::string kept = (fs::path(run.settings.out) / "similar-answers.tsv").string();
  ISODEX_ASSIGN_OR_RETURN(std::unique_ptr<AnswerCache> cache, AnswerCache::Open(kept, key));
  if (cache->loaded() > 0)
    std::cerr << absl::StrFormat("evaluate-real: %d answers kept in %s for this store and binary\n",
                                 cache->loaded(), kept);
  std::vector<std::unique_ptr<PartStore>> stores;
  stores.push_back(std::move(store));
  for (int32_t t = 1; t < threads; ++t) {
    ISODEX_ASSIGN_OR_RETURN(std::unique_ptr<PartStore> s, OpenPartStore(run.db));
    stores.push_back(std::move(s));
  }
  StageTime time;
  std::mutex mu;  // time, the progress lines, the first error
  absl::Status kept_error;
  std::atomic<size_t> next{0};
  size_t done = 0;
  const auto work = [&](PartStore& connection) {
    for (size_t i = next++; i < run.originals.size(); i = next++) {
      RealModelRow& row = run.eval.rows[i];
      const std::string& part = run.originals[i].part_id;
      std::vector<RankedPart> answer;
      bool ran = false, cached = false, failed = false;
      if (row.index_error.empty()) {
        if (std::optional<CachedAnswer> k = cache->Find(part)) {
          answer = std::move(k->parts);
          row.similar_ms = k->ms;
          cached = true;
        } else {
          absl::StatusOr<std::vector<RankedPart>> a =
              SimilarAnswer(part, *search, connection, &row.similar_ms);
          ran = true;
          if (a.ok()) {
            answer = *std::move(a);
            const absl::Status added = cache->Add(part, {row.similar_ms, answer});
            if (!added.ok()) {
              std::lock_guard<std::mutex> lock(mu);
              if (kept_error.ok()) kept_error = added;
            }
          } else {
            failed = true;
            row.index_error = absl::StrCat("similar: ", a.status().message());
          }
        }
      }
      LocateCopies(run, i, answer, row);
      std::lock_guard<std::mutex> lock(mu);
      time.ran += ran;
      time.cached += cached;
      time.failed += failed;
      std::cerr << absl::StrFormat("evaluate-real: similar [%d/%d] %s (%.0f ms%s)\n", ++done,
                                   run.originals.size(), part, row.similar_ms,
                                   cached ? ", kept" : "");
    }
  };
  std::vector<std::thread> pool;
  for (int32_t t = 1; t < threads; ++t) pool.emplace_back(work, std::ref(*stores[t]));
  work(*stores[0]);
  for (std::thread& th : pool) th.join();
  if (!kept_error.ok())
    std::cerr << "evaluate-real: answers not kept: " << kept_error.message() << "\n";
  time.wall_s = Since(t0);
  run.eval.times["similar"] = time;
  return absl::OkStatus();
}

// One contains query: every face of the query part, the top k.
ContainsRow RunContainsQuery(const ContainsQuery& q, const SimilarSearch& search,
                             PartStore& store, int32_t k) {
  ContainsRow row{q.query.part_id, q.query.family, {}, {}, ""};
  for (const RealModel& t : q.targets) row.targets.push_back(t.part_id);
  absl::StatusOr<PartRecord> rec = store.Get(q.query.part_id);
  if (!rec.ok() || rec->status != PartStatus::kIndexed) {
    row.error =
        rec.ok() ? absl::StrCat("not indexed: ", rec->error) : std::string(rec.status().message());
    return row;
  }
  SimilarQuery query;
  query.part_id = q.query.part_id;
  query.top_k = k;
  for (const FaceInfo& f : rec->model.faces) query.faces.push_back(f.index);
  absl::StatusOr<SimilarResponse> r = search.Find(query, store);
  if (!r.ok()) {
    row.error = std::string(r.status().message());
    return row;
  }
  std::vector<std::string> ranked;
  for (const SimilarResult& s : r->results) ranked.push_back(s.part_id);
  for (const std::string& t : row.targets)
    if (RecallAtK(ranked, {t}, k) > 0.0) row.found.push_back(t);
  return row;
}

absl::Status RunContains(RealRun& run) {
  if (run.contains.empty()) return absl::OkStatus();
  const auto t0 = Clock::now();
  ISODEX_ASSIGN_OR_RETURN(std::unique_ptr<PartStore> store, OpenPartStore(run.contains_db));
  SimilarOptions options;
  options.verify_candidates = 20;  // as `isodex similar`
  ISODEX_ASSIGN_OR_RETURN(std::unique_ptr<SimilarSearch> search,
                          OpenSimilarSearch(*store, run.contains_db, options));
  StageTime time;
  for (size_t i = 0; i < run.contains.size(); ++i) {
    ContainsRow row = RunContainsQuery(run.contains[i], *search, *store, run.eval.contains_k);
    ++time.ran;
    time.failed += !row.error.empty();
    std::cerr << absl::StrFormat("evaluate-real: contains [%d/%d] %s (%d/%d)\n", i + 1,
                                 run.contains.size(), row.query, row.found.size(),
                                 row.targets.size());
    run.eval.contains.push_back(std::move(row));
  }
  time.wall_s = Since(t0);
  run.eval.times["contains"] = time;
  return absl::OkStatus();
}

// The inputs, the subset and the contains queries.
absl::Status PrepareRun(const RealSettings& settings, RealRun& run) {
  run.settings = settings;
  ISODEX_ASSIGN_OR_RETURN(const std::vector<RealModel> all, FindRealModels(settings.inputs));
  run.originals = SelectSubset(all, settings.per_family, settings.limit,
                               settings.skip_per_family, settings.spread);
  if (run.originals.empty())
    return absl::NotFoundError("no model file (.step .stp .iges .igs .brep .brp) in the inputs");
  run.contains = PinHeaderQueries(all, settings.contains_queries);
  std::error_code ec;
  fs::create_directories(settings.out, ec);
  if (ec) return absl::UnavailableError(absl::StrCat(settings.out, ": ", ec.message()));
  run.db = (fs::path(settings.out) / "store.db").string();
  run.contains_db = (fs::path(settings.out) / "contains.db").string();
  for (const RealModel& m : run.originals) {
    RealModelRow row;
    row.model = m;
    run.eval.rows.push_back(std::move(row));
  }
  run.eval.tolerances = settings.tolerances;
  run.eval.settings = SettingsJson(settings, run.originals.size());
  std::cerr << absl::StrFormat("evaluate-real: %d originals, %d contains queries, into %s\n",
                               run.originals.size(), run.contains.size(), settings.out);
  return absl::OkStatus();
}

}  // namespace

absl::Status RunEvaluateReal(int argc, char** argv) {
  const WorkerLimits limits;
  Args args = EvaluateRealArgs(limits);
  if (std::optional<absl::Status> done = ParseOrHelp(args, argc, argv)) return *done;
  ISODEX_ASSIGN_OR_RETURN(const RealSettings settings, GetRealSettings(args, limits));
  RealRun run;
  ISODEX_RETURN_IF_ERROR(PrepareRun(settings, run));
  // Every fork (copies, indexing, labels) before the first query: the
  // similarity search starts threads.
  ISODEX_RETURN_IF_ERROR(RunCopies(run));
  if (settings.copies_only) return WriteCopiesManifest(run);
  ISODEX_RETURN_IF_ERROR(RunIndex(run));
  ISODEX_RETURN_IF_ERROR(RunContainsIndex(run));
  ISODEX_RETURN_IF_ERROR(RunLabels(run));
  ISODEX_RETURN_IF_ERROR(RunSimilar(run));
  ISODEX_RETURN_IF_ERROR(RunContains(run));
  std::cout << RealEvaluationTables(run.eval) << std::flush;
  if (args.Has("json"))
    ISODEX_RETURN_IF_ERROR(
        WriteText(*args.Get("json"), RealEvaluationJson(run.eval).dump(1) + "\n"));
  return absl::OkStatus();
}

}  // namespace isodex::cli

// isodex evaluate-mechanical: runs detection (as `isodex detect` does) on
// the mechanical parts written by `isodex generate --family mechanical`
// and/or on OCCT data models with a truth file, and scores the whole-part
// symmetries against the true point groups (eval/mechanical_score.h).
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/detect.h"
#include "core/status_macros.h"
#include "eval/models/mechanical_parts.h"
#include "indexer/detect_file.h"
#include "tools/args.h"
#include "eval/brep_files.h"
#include "eval/commands.h"
#include "tools/command_status.h"
#include "tools/commands.h"
#include "eval/mechanical_score.h"
#include "tools/model_input.h"
#include "tools/output.h"

namespace isodex::cli {
namespace {

namespace fs = std::filesystem;

absl::StatusOr<std::string> ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat(path, ": cannot open"));
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

struct Job {
  std::string name, family, model_path;
  // Generated parts: the parsed truth; OCCT models: the line (the truth
  // needs the model's bounding box).
  bool occt = false;
  ParsedMechanicalTruth truth;
  OcctTruthLine line;
};

nlohmann::json TotalsJson(const FamilyTotals& t) {
  return {{"parts", t.parts},
          {"true_mirrors", t.true_mirrors},
          {"found_mirrors", t.found_mirrors},
          {"true_axes", t.true_axes},
          {"found_axes", t.found_axes},
          {"mirror_recall", t.MirrorRecall()},
          {"axis_recall", t.AxisRecall()},
          {"recall", t.Recall()},
          {"false_symmetries", t.false_symmetries},
          {"parts_with_false", t.parts_with_false},
          {"schoenflies_match", t.schoenflies_match},
          {"validation_truncated", t.truncated},
          {"median_ms", t.MedianMs()},
          {"max_ms", t.MaxMs()}};
}

Args EvaluateMechanicalArgs() {
  Args args("isodex evaluate-mechanical",
            "isodex evaluate-mechanical [DIR] [--occt-truth FILE [--occt-dir D]] [--json FILE|-] "
            "[--verbose]",
            "Runs detection (as 'isodex detect' does) on the mechanical parts in DIR (written\n"
            "by 'isodex generate DIR --family mechanical': NAME.brep + NAME.truth.json) and/or\n"
            "on the models named in an OCCT truth file, and scores the whole-part symmetries\n"
            "(coverage >= --min-coverage, both patches on the same faces) against the true\n"
            "point groups: recall of true mirror planes and rotation axes (an axis of\n"
            "order n is found by a rotation by 360k/n, k coprime to n, about it, by two\n"
            "mirrors composing to one, by a cyclic or\n"
            "dihedral group of order n on it, or by the whole-part summary's principal axis;\n"
            "a continuous axis by a revolution group covering the part), false whole-part\n"
            "symmetries (not in the true group), Schoenflies match of the summary, detect\n"
            "time. One table row per family and one for all parts.");
  args.Positional("DIR", "directory of generated mechanical parts (optional with --occt-truth)");
  args.Option("occt-truth", "FILE",
              "truth file of OCCT data models (tests/data/occt_symmetry_truth.tsv)");
  args.Option("occt-dir", "D", "directory of the models named there", "/usr/share/opencascade/data");
  args.Option("only", "TEXT", "score only the models whose name contains TEXT");
  args.Option("tolerance", "X",
              "isometries agree when they move every corner of the part's bounding cube by\n"
              "                          less than X * diagonal apart", "0.01");
  args.Option("min-coverage", "C",
              "a symmetry is a whole-part one at this coverage (and with both patches\n"
              "                          on the same faces, as the summary rules)",
              "0.985");
  args.Option("clustering", "METHOD", "spectral or meanshift6d", "spectral");
  args.Option("json", "FILE|-", "write per-part and per-family scores as JSON");
  args.Flag("verbose", "list missed and false symmetries of each part on stderr");
  AddSamplingOptions(args);
  return args;
}

struct MechanicalSettings {
  SamplingOptions sampling;
  DetectOptions detect;
  MechanicalScoreOptions score;
  bool verbose = false;
  std::string only;
};

// A usage error for a bad value.
absl::StatusOr<MechanicalSettings> GetMechanicalSettings(const Args& args) {
  absl::StatusOr<SamplingOptions> sampling = GetSamplingOptions(args);
  absl::StatusOr<double> tolerance = args.GetDouble("tolerance", 0.01, 1e-6, 1.0);
  absl::StatusOr<double> min_coverage = args.GetDouble("min-coverage", 0.985, 0.0, 1.0);
  absl::StatusOr<ClusteringMethod> clustering =
      ParseClustering(args.GetOr("clustering", "spectral"));
  ISODEX_RETURN_IF_ERROR(AsUsageError(FirstError(
      {sampling.status(), tolerance.status(), min_coverage.status(), clustering.status()})));
  MechanicalSettings settings;
  settings.sampling = *sampling;
  settings.detect.seed = sampling->seed;
  settings.detect.clustering = *clustering;
  settings.score.tolerance = *tolerance;
  settings.score.min_coverage = *min_coverage;
  settings.verbose = args.Has("verbose");
  settings.only = args.GetOr("only", "");
  return settings;
}

// The generated parts of `dir` (NAME.brep + NAME.truth.json), sorted.
absl::StatusOr<std::vector<Job>> GeneratedJobs(const fs::path& dir) {
  ISODEX_ASSIGN_OR_RETURN(const std::vector<fs::path> models,
                          BrepFiles(dir, "models", "mechanical"));
  std::vector<Job> jobs;
  for (const fs::path& m : models) {
    fs::path truth_path = m;
    truth_path.replace_extension(".truth.json");
    ISODEX_ASSIGN_OR_RETURN(const std::string text, ReadAll(truth_path.string()));
    absl::StatusOr<ParsedMechanicalTruth> truth = ParseMechanicalTruthJson(text);
    if (!truth.ok())
      return absl::InvalidArgumentError(
          absl::StrCat(truth_path.string(), ": ", truth.status().message()));
    Job job;
    job.name = m.stem().string();
    job.family = truth->family;
    job.model_path = m.string();
    job.truth = *truth;
    jobs.push_back(job);
  }
  return jobs;
}

// The models of an OCCT truth file, found in `dir`.
absl::StatusOr<std::vector<Job>> OcctJobs(const std::string& truth_file, const fs::path& dir) {
  ISODEX_ASSIGN_OR_RETURN(const std::string text, ReadAll(truth_file));
  absl::StatusOr<std::vector<OcctTruthLine>> lines = ParseOcctTruth(text);
  if (!lines.ok())
    return absl::InvalidArgumentError(absl::StrCat(truth_file, ": ", lines.status().message()));
  std::vector<Job> jobs;
  for (const OcctTruthLine& line : *lines) {
    Job job;
    job.name = line.model;
    job.family = "occt";
    job.model_path = (dir / line.model).string();
    job.occt = true;
    job.line = line;
    jobs.push_back(job);
  }
  return jobs;
}

nlohmann::json PartScoreJson(const PartScore& s, size_t faces) {
  return {{"name", s.name},
          {"family", s.family},
          {"faces", faces},
          {"true_schoenflies", s.true_schoenflies},
          {"found_schoenflies", s.found_schoenflies},
          {"true_mirrors", s.true_mirrors},
          {"found_mirrors", s.found_mirrors},
          {"true_axes", s.true_axes},
          {"found_axes", s.found_axes},
          {"whole_part", s.whole_part},
          {"false_symmetries", s.false_symmetries},
          {"validation_truncated", s.truncated},
          {"notes", s.notes},
          {"ms", s.detect_ms}};
}

// Detects one part and scores it; prints a line (and with --verbose its
// notes) on stderr and adds its JSON to `parts`.
absl::StatusOr<PartScore> ScoreJob(const Job& job, const MechanicalSettings& settings,
                                   nlohmann::json& parts) {
  const auto t0 = std::chrono::steady_clock::now();
  absl::StatusOr<PartRecord> record =
      DetectFile(job.model_path, settings.sampling, settings.detect);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  if (!record.ok()) return record.status();
  const ModelInfo& info = record->model;
  MechanicalTruth truth = job.truth.truth;
  Vec3 center = job.truth.center;
  double diagonal = job.truth.diagonal;
  if (job.occt) {
    // An OCCT model's truth is placed by its bounding box.
    center = info.bbox.Center();
    diagonal = info.diagonal;
    ISODEX_ASSIGN_OR_RETURN(truth, OcctTruth(job.line, center, diagonal));
  }
  PartScore s = ScoreMechanical(job.name, job.family, truth, record->detection, center, diagonal,
                                settings.score);
  s.detect_ms = ms;
  std::cerr << absl::StrFormat(
      "  %-28s %-8s true %-7s found %-7s mirrors %d/%d axes %d/%d false %d  %.0f ms%s\n",
      s.name, s.family, s.true_schoenflies, s.found_schoenflies, s.found_mirrors,
      s.true_mirrors, s.found_axes, s.true_axes, s.false_symmetries, ms,
      s.truncated ? " (validation truncated)" : "");
  if (settings.verbose)
    for (const std::string& n : s.notes) std::cerr << "      " << n << "\n";
  parts.push_back(PartScoreJson(s, info.faces.size()));
  return s;
}

// The table, one row per family and one for all parts; the families' JSON.
std::pair<std::string, nlohmann::json> FamilyTable(const std::vector<PartScore>& scores) {
  const std::map<std::string, FamilyTotals> totals = Totals(scores);
  std::ostringstream out;
  out << "| family | parts | mirrors found/true | axes found/true | recall | false (parts) | "
         "Schoenflies match | detect median s | max s |\n";
  out << "|---|---|---|---|---|---|---|---|---|\n";
  nlohmann::json families;
  auto row = [&](const std::string& name, const FamilyTotals& t) {
    out << absl::StrFormat("| %s | %d | %d/%d | %d/%d | %.3f | %d (%d) | %d/%d | %.1f | %.1f |\n",
                           name, t.parts, t.found_mirrors, t.true_mirrors, t.found_axes,
                           t.true_axes, t.Recall(), t.false_symmetries, t.parts_with_false,
                           t.schoenflies_match, t.parts, t.MedianMs() / 1000, t.MaxMs() / 1000);
    families[name] = TotalsJson(t);
  };
  for (const auto& [name, t] : totals)
    if (name != "all") row(name, t);
  row("all", totals.at("all"));
  return {out.str(), families};
}

// The parts to score: those of DIR, then those of --occt-truth.
absl::StatusOr<std::vector<Job>> MechanicalJobs(const Args& args) {
  std::vector<Job> jobs;
  if (!args.positional().empty()) {
    ISODEX_ASSIGN_OR_RETURN(jobs, GeneratedJobs(args.positional()[0]));
  }
  if (auto truth_file = args.Get("occt-truth")) {
    ISODEX_ASSIGN_OR_RETURN(
        std::vector<Job> occt,
        OcctJobs(*truth_file, args.GetOr("occt-dir", "/usr/share/opencascade/data")));
    jobs.insert(jobs.end(), occt.begin(), occt.end());
  }
  return jobs;
}

}  // namespace

absl::Status RunEvaluateMechanical(int argc, char** argv) {
  Args args = EvaluateMechanicalArgs();
  if (std::optional<absl::Status> done = ParseOrHelp(args, argc, argv)) return *done;
  if (args.positional().size() > 1 || (args.positional().empty() && !args.Has("occt-truth")))
    return UsageError("expects one DIR argument and/or --occt-truth FILE");
  ISODEX_ASSIGN_OR_RETURN(const MechanicalSettings settings, GetMechanicalSettings(args));
  ISODEX_ASSIGN_OR_RETURN(const std::vector<Job> jobs, MechanicalJobs(args));
  std::vector<PartScore> scores;
  nlohmann::json parts = nlohmann::json::array();
  for (const Job& job : jobs) {
    if (!settings.only.empty() && job.name.find(settings.only) == std::string::npos) continue;
    ISODEX_ASSIGN_OR_RETURN(PartScore s, ScoreJob(job, settings, parts));
    scores.push_back(std::move(s));
  }
  if (scores.empty()) return absl::InvalidArgumentError("no model to score");
  const auto [table, families] = FamilyTable(scores);
  if (auto target = args.Get("json")) {
    const nlohmann::json j = {{"schema", "isodex.evaluate-mechanical/1"},
                              {"tolerance", settings.score.tolerance},
                              {"min_coverage", settings.score.min_coverage},
                              {"families", families},
                              {"parts", parts}};
    ISODEX_RETURN_IF_ERROR(WriteText(*target, j.dump(2) + "\n"));
    if (*target == "-") return absl::OkStatus();
  }
  std::cout << table;
  return absl::OkStatus();
}

}  // namespace isodex::cli

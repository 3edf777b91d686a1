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
#include "eval/models/mechanical_parts.h"
#include "indexer/detect_file.h"
#include "tools/args.h"
#include "eval/commands.h"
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

}  // namespace

int RunEvaluateMechanical(int argc, char** argv) {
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
  if (absl::Status s = args.Parse(argc, argv, 1); !s.ok()) {
    PrintError("evaluate-mechanical", s);
    return kExitUsage;
  }
  if (args.help_requested()) {
    std::cout << args.Help();
    return kExitOk;
  }
  if (args.positional().size() > 1 || (args.positional().empty() && !args.Has("occt-truth"))) {
    PrintError("evaluate-mechanical", absl::InvalidArgumentError(
                                          "expects one DIR argument and/or --occt-truth FILE"));
    return kExitUsage;
  }
  absl::StatusOr<SamplingOptions> sampling = GetSamplingOptions(args);
  absl::StatusOr<double> tolerance = args.GetDouble("tolerance", 0.01, 1e-6, 1.0);
  absl::StatusOr<double> min_coverage = args.GetDouble("min-coverage", 0.985, 0.0, 1.0);
  absl::StatusOr<ClusteringMethod> clustering =
      ParseClustering(args.GetOr("clustering", "spectral"));
  for (const absl::Status& s :
       {sampling.status(), tolerance.status(), min_coverage.status(), clustering.status()})
    if (!s.ok()) {
      PrintError("evaluate-mechanical", s);
      return kExitUsage;
    }
  DetectOptions options;
  options.seed = sampling->seed;
  options.clustering = *clustering;
  MechanicalScoreOptions score_options;
  score_options.tolerance = *tolerance;
  score_options.min_coverage = *min_coverage;
  const bool verbose = args.Has("verbose");
  const std::string only = args.GetOr("only", "");

  std::vector<Job> jobs;
  if (!args.positional().empty()) {
    const fs::path dir = args.positional()[0];
    std::vector<fs::path> models;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir, ec))
      if (e.path().extension() == ".brep") models.push_back(e.path());
    if (ec || models.empty()) {
      PrintError("evaluate-mechanical",
                 absl::InvalidArgumentError(absl::StrCat(
                     dir.string(), ": no .brep models (run isodex generate ", dir.string(),
                     " --family mechanical)")));
      return kExitFailure;
    }
    std::sort(models.begin(), models.end());
    for (const fs::path& m : models) {
      fs::path truth_path = m;
      truth_path.replace_extension(".truth.json");
      absl::StatusOr<std::string> text = ReadAll(truth_path.string());
      if (!text.ok()) {
        PrintError("evaluate-mechanical", text.status());
        return kExitFailure;
      }
      absl::StatusOr<ParsedMechanicalTruth> truth = ParseMechanicalTruthJson(*text);
      if (!truth.ok()) {
        PrintError("evaluate-mechanical",
                   absl::InvalidArgumentError(absl::StrCat(truth_path.string(), ": ",
                                                           truth.status().message())));
        return kExitFailure;
      }
      Job job;
      job.name = m.stem().string();
      job.family = truth->family;
      job.model_path = m.string();
      job.truth = *truth;
      jobs.push_back(job);
    }
  }
  if (auto truth_file = args.Get("occt-truth")) {
    absl::StatusOr<std::string> text = ReadAll(*truth_file);
    if (!text.ok()) {
      PrintError("evaluate-mechanical", text.status());
      return kExitFailure;
    }
    absl::StatusOr<std::vector<OcctTruthLine>> lines = ParseOcctTruth(*text);
    if (!lines.ok()) {
      PrintError("evaluate-mechanical", absl::InvalidArgumentError(absl::StrCat(
                                            *truth_file, ": ", lines.status().message())));
      return kExitFailure;
    }
    const fs::path dir = args.GetOr("occt-dir", "/usr/share/opencascade/data");
    for (const OcctTruthLine& line : *lines) {
      Job job;
      job.name = line.model;
      job.family = "occt";
      job.model_path = (dir / line.model).string();
      job.occt = true;
      job.line = line;
      jobs.push_back(job);
    }
  }

  std::vector<PartScore> scores;
  nlohmann::json parts = nlohmann::json::array();
  for (const Job& job : jobs) {
    if (!only.empty() && job.name.find(only) == std::string::npos) continue;
    const auto t0 = std::chrono::steady_clock::now();
    absl::StatusOr<PartRecord> record = DetectFile(job.model_path, *sampling, options);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (!record.ok()) {
      PrintError("evaluate-mechanical", record.status());
      return kExitFailure;
    }
    const ModelInfo& info = record->model;
    const Detection* d = &record->detection;
    MechanicalTruth truth;
    Vec3 center;
    double diagonal;
    if (job.occt) {
      center = info.bbox.Center();
      diagonal = info.diagonal;
      absl::StatusOr<MechanicalTruth> t = OcctTruth(job.line, center, diagonal);
      if (!t.ok()) {
        PrintError("evaluate-mechanical", t.status());
        return kExitFailure;
      }
      truth = *t;
    } else {
      truth = job.truth.truth;
      center = job.truth.center;
      diagonal = job.truth.diagonal;
    }
    PartScore s = ScoreMechanical(job.name, job.family, truth, *d, center, diagonal, score_options);
    s.detect_ms = ms;
    std::cerr << absl::StrFormat(
        "  %-28s %-8s true %-7s found %-7s mirrors %d/%d axes %d/%d false %d  %.0f ms%s\n",
        s.name, s.family, s.true_schoenflies, s.found_schoenflies, s.found_mirrors,
        s.true_mirrors, s.found_axes, s.true_axes, s.false_symmetries, ms,
        s.truncated ? " (validation truncated)" : "");
    if (verbose)
      for (const std::string& n : s.notes) std::cerr << "      " << n << "\n";
    parts.push_back({{"name", s.name},
                     {"family", s.family},
                     {"faces", info.faces.size()},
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
                     {"ms", ms}});
    scores.push_back(std::move(s));
  }
  if (scores.empty()) {
    PrintError("evaluate-mechanical", absl::InvalidArgumentError("no model to score"));
    return kExitFailure;
  }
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
  if (auto target = args.Get("json")) {
    const nlohmann::json j = {{"schema", "isodex.evaluate-mechanical/1"},
                              {"tolerance", *tolerance},
                              {"min_coverage", *min_coverage},
                              {"families", families},
                              {"parts", parts}};
    if (absl::Status s = WriteText(*target, j.dump(2) + "\n"); !s.ok()) {
      PrintError("evaluate-mechanical", s);
      return kExitFailure;
    }
    if (*target == "-") return kExitOk;
  }
  std::cout << out.str();
  return kExitOk;
}

}  // namespace isodex::cli

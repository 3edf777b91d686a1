// isodex evaluate: runs detection on the ground-truth scenes written by
// `isodex generate --family truth` and scores it: precision, recall and F1
// per class, for exact and approximate scenes, false symmetries on
// negatives, and the adjusted Rand index of the vote clusters against the
// true transforms.
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "core/clustering.h"
#include "core/detect.h"
#include "core/status_macros.h"
#include "indexer/detect_file.h"
#include "tools/args.h"
#include "eval/brep_files.h"
#include "eval/commands.h"
#include "tools/command_status.h"
#include "tools/commands.h"
#include "tools/model_input.h"
#include "tools/output.h"

namespace isodex::cli {
namespace {

namespace fs = std::filesystem;

struct Truth {
  IsometryClass cls;
  RigidTransform transform;
  double coverage;
};

absl::StatusOr<std::vector<Truth>> ReadTruth(const std::string& path, std::string* family,
                                             std::string* variant) {
  std::ifstream in(path);
  if (!in) return absl::NotFoundError(absl::StrCat(path, ": cannot open"));
  nlohmann::json j;
  try {
    in >> j;
    *family = j.at("family").get<std::string>();
    *variant = j.value("flipped", false)   ? (j.value("step", false) ? "flipped-step" : "flipped")
               : j.at("approximate").get<bool>() ? "approx"
                                                 : "exact";
    std::vector<Truth> out;
    for (const auto& s : j.at("symmetries")) {
      Truth t;
      const std::string name = s.at("class").get<std::string>();
      bool known = false;
      for (int c = 0; c < kIsometryClassCount; ++c)
        if (IsometryClassName(static_cast<IsometryClass>(c)) == name) {
          t.cls = static_cast<IsometryClass>(c);
          known = true;
        }
      if (!known) return absl::InvalidArgumentError(absl::StrCat(path, ": unknown class ", name));
      const auto& m = s.at("matrix");
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) t.transform.rotation(r, c) = m.at(r).at(c).get<double>();
        t.transform.translation(r) = m.at(r).at(3).get<double>();
      }
      t.coverage = s.at("coverage").get<double>();
      out.push_back(t);
    }
    return out;
  } catch (const std::exception& e) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": not a truth file: ", e.what()));
  }
}

// The scorer's rule: same class, and the transform or its inverse moves
// every bounding-box corner to within `tolerance` * diagonal of where the
// true one moves it.
bool Matches(const Symmetry& s, const Truth& t, const Box3& box, double tolerance) {
  if (s.params.cls != t.cls) return false;
  const double limit = tolerance * box.Diagonal();
  return TransformDiscrepancy(s.transform, t.transform, box) <= limit ||
         TransformDiscrepancy(s.transform.Inverse(), t.transform, box) <= limit;
}

struct Counts {
  int reported = 0, reported_right = 0, truths = 0, found = 0, found_covered = 0;
};

double Ratio(int a, int b) { return b == 0 ? 1.0 : static_cast<double>(a) / b; }
double F1(double p, double r) { return p + r == 0 ? 0.0 : 2 * p * r / (p + r); }

Args EvaluateArgs() {
  Args args("isodex evaluate", "isodex evaluate DIR [--clustering spectral|meanshift6d] [--json FILE|-]",
            "Scores detection against the ground truth of the scenes in DIR (written by\n"
            "'isodex generate DIR --family truth'): per class precision, recall and F1\n"
            "for exact, approximate and flipped scenes, symmetries reported on negatives, coverage\n"
            "found over coverage true, adjusted Rand index of the vote clusters.");
  args.Positional("DIR", "directory of NAME.brep + NAME.truth.json scenes");
  args.Option("clustering", "METHOD", "spectral or meanshift6d", "spectral");
  args.Option("tolerance", "X", "corner tolerance of a match, fraction of the diagonal", "0.02");
  args.Option("json", "FILE|-", "write the scores as JSON");
  args.Flag("verbose", "list the false, missed and under-covered symmetries of each scene on stderr");
  AddSamplingOptions(args);
  return args;
}

struct EvaluateSettings {
  SamplingOptions sampling;
  DetectOptions detect;
  std::string clustering;  // its name, for the output
  double tolerance = 0;
  bool verbose = false;
};

// A usage error for a bad value.
absl::StatusOr<EvaluateSettings> GetEvaluateSettings(const Args& args) {
  absl::StatusOr<SamplingOptions> sampling = GetSamplingOptions(args);
  absl::StatusOr<double> tolerance = args.GetDouble("tolerance", 0.02, 1e-6, 1.0);
  ISODEX_RETURN_IF_ERROR(AsUsageError(FirstError({sampling.status(), tolerance.status()})));
  EvaluateSettings settings;
  settings.sampling = *sampling;
  settings.detect.seed = sampling->seed;
  settings.clustering = args.GetOr("clustering", "spectral");
  absl::StatusOr<ClusteringMethod> clustering = ParseClustering(settings.clustering);
  if (!clustering.ok()) return AsUsageError(clustering.status());
  settings.detect.clustering = *clustering;
  settings.tolerance = *tolerance;
  settings.verbose = args.Has("verbose");
  return settings;
}

// The scores summed over the scenes.
struct Tally {
  // counts[variant][class]; variant "exact" / "approx" / "flipped" /
  // "flipped-step".
  std::map<std::string, std::map<std::string, Counts>> counts;
  int negatives = 0, negative_reports = 0, truncated = 0;
  double ari_sum = 0, ari_true_sum = 0;
  int ari_n = 0, ari_true_n = 0;
  nlohmann::json per_scene = nlohmann::json::array();
};

// Precision: each reported symmetry matches some truth.
void ScorePrecision(const std::vector<Symmetry>& found, const std::vector<Truth>& truth,
                    const Box3& box, double spacing, const EvaluateSettings& settings,
                    std::map<std::string, Counts>& counts) {
  for (const Symmetry& s : found) {
    Counts& c = counts[std::string(IsometryClassName(s.params.cls))];
    ++c.reported;
    bool right = false;
    for (const Truth& t : truth)
      if (Matches(s, t, box, settings.tolerance)) {
        right = true;
        break;
      }
    c.reported_right += right;
    if (!right && settings.verbose)
      std::cerr << absl::StrFormat("    false: #%d %s, faces [%s] -> [%s], coverage %.3f, rms %.3g h, support %d\n",
                                   s.id, IsometryClassName(s.params.cls),
                                   absl::StrJoin(s.patch_a.faces, ","), absl::StrJoin(s.patch_b.faces, ","),
                                   s.coverage, s.rms_deviation / spacing, s.support);
  }
}

// Recall: each truth is matched by a reported symmetry; covered when it
// also has at least 0.7 of the true coverage.
void ScoreRecall(const std::vector<Symmetry>& found, const std::vector<Truth>& truth,
                 const Box3& box, const EvaluateSettings& settings,
                 std::map<std::string, Counts>& counts) {
  for (const Truth& t : truth) {
    Counts& c = counts[std::string(IsometryClassName(t.cls))];
    ++c.truths;
    double best = -1;
    for (const Symmetry& s : found)
      if (Matches(s, t, box, settings.tolerance)) best = std::max(best, s.coverage);
    if (best >= 0) ++c.found;
    if (best >= 0.7 * t.coverage) ++c.found_covered;
    if (settings.verbose && best < 0.7 * t.coverage)
      std::cerr << absl::StrFormat("    %s: %s, true coverage %.3f, found %.3f\n",
                                   best < 0 ? "missed" : "undercovered", IsometryClassName(t.cls),
                                   t.coverage, std::max(0.0, best));
  }
}

// ARI over the votes: true label = the true symmetry mapping a to b (or
// b to a) within one net spacing, else -1.
void ScoreVoteClusters(const DetectTrace& trace, const SampleNet& net,
                       const std::vector<Truth>& truth, Tally& tally) {
  std::vector<int> truth_labels, found_labels;
  for (size_t v = 0; v < trace.votes.size(); ++v) {
    const Vec3& pa = net.points[trace.votes[v].a].position;
    const Vec3& pb = net.points[trace.votes[v].b].position;
    int label = -1;
    for (size_t k = 0; k < truth.size() && label < 0; ++k) {
      const RigidTransform& t = truth[k].transform;
      if ((t.Apply(pa) - pb).norm() <= net.spacing || (t.Apply(pb) - pa).norm() <= net.spacing)
        label = static_cast<int>(k);
    }
    truth_labels.push_back(label);
    found_labels.push_back(trace.cluster_of_vote[v]);
  }
  tally.ari_sum += AdjustedRandIndex(truth_labels, found_labels);
  ++tally.ari_n;
  // The same over the true-image votes only: are the votes of each true
  // transform in one cluster, and those of different ones apart?
  std::vector<int> true_only, found_true_only;
  for (size_t v = 0; v < truth_labels.size(); ++v)
    if (truth_labels[v] >= 0) {
      true_only.push_back(truth_labels[v]);
      found_true_only.push_back(found_labels[v]);
    }
  if (!true_only.empty()) {
    tally.ari_true_sum += AdjustedRandIndex(true_only, found_true_only);
    ++tally.ari_true_n;
  }
}

// Detects one scene and adds its scores; prints a line on stderr.
absl::Status ScoreScene(const fs::path& brep, const EvaluateSettings& settings, Tally& tally) {
  fs::path truth_path = brep;
  truth_path.replace_extension(".truth.json");
  std::string family;
  std::string variant;
  ISODEX_ASSIGN_OR_RETURN(const std::vector<Truth> truth,
                          ReadTruth(truth_path.string(), &family, &variant));
  DetectTrace trace;
  SampleNet net;
  DetectFileExtras extras;
  extras.trace = &trace;
  extras.net = &net;
  ISODEX_ASSIGN_OR_RETURN(const PartRecord record,
                          DetectFile(brep.string(), settings.sampling, settings.detect, extras));
  const Detection& d = record.detection;
  const double ms = d.timings.pair_ms + d.timings.cluster_ms + d.timings.validate_ms;
  if (d.validation_truncated) ++tally.truncated;
  if (family == "negative") {
    ++tally.negatives;
    tally.negative_reports += static_cast<int>(d.symmetries.size());
  }
  std::map<std::string, Counts>& counts = tally.counts[variant];
  ScorePrecision(d.symmetries, truth, record.model.bbox, net.spacing, settings, counts);
  ScoreRecall(d.symmetries, truth, record.model.bbox, settings, counts);
  if (!truth.empty()) ScoreVoteClusters(trace, net, truth, tally);
  tally.per_scene.push_back({{"scene", brep.stem().string()},
                             {"reported", d.symmetries.size()},
                             {"truths", truth.size()},
                             {"validation_truncated", d.validation_truncated},
                             {"ms", ms}});
  std::cerr << absl::StrFormat("  %-32s %3zu reported, %zu true, %.0f ms\n", brep.stem().string(),
                               d.symmetries.size(), truth.size(), ms);
  return absl::OkStatus();
}

// The table of `isodex evaluate` and its JSON.
struct EvaluateOutput {
  nlohmann::json json;
  std::string text;
};

EvaluateOutput ScoreTable(const Tally& tally, const std::string& clustering) {
  EvaluateOutput o;
  nlohmann::json& j = o.json;
  j["schema"] = "isodex.evaluate/1";
  j["clustering"] = clustering;
  std::ostringstream out;
  out << "clustering: " << clustering << "\n";
  out << absl::StrFormat("| %-7s | %-16s | %9s | %6s | %9s | %6s | %6s | %10s |\n", "scenes", "class",
                         "reported", "P", "true", "R", "F1", "R(cov>=.7)");
  out << "|---|---|---|---|---|---|---|---|\n";
  for (const auto& [variant, by_class] : tally.counts) {
    Counts total;
    for (const auto& [cls, c] : by_class) {
      const double p = Ratio(c.reported_right, c.reported), r = Ratio(c.found, c.truths);
      out << absl::StrFormat("| %-7s | %-16s | %9d | %6.3f | %9d | %6.3f | %6.3f | %10.3f |\n", variant,
                             cls, c.reported, p, c.truths, r, F1(p, r), Ratio(c.found_covered, c.truths));
      j["scores"][variant][cls] = {{"reported", c.reported}, {"precision", p}, {"true", c.truths},
                                   {"recall", r}, {"f1", F1(p, r)},
                                   {"recall_covered", Ratio(c.found_covered, c.truths)}};
      total.reported += c.reported;
      total.reported_right += c.reported_right;
      total.truths += c.truths;
      total.found += c.found;
      total.found_covered += c.found_covered;
    }
    const double p = Ratio(total.reported_right, total.reported), r = Ratio(total.found, total.truths);
    out << absl::StrFormat("| %-7s | %-16s | %9d | %6.3f | %9d | %6.3f | %6.3f | %10.3f |\n", variant,
                           "all", total.reported, p, total.truths, r, F1(p, r),
                           Ratio(total.found_covered, total.truths));
    j["scores"][variant]["all"] = {{"precision", p}, {"recall", r}, {"f1", F1(p, r)}};
  }
  o.text = out.str();
  return o;
}

// Adds the negatives, the budget and the adjusted Rand indices.
void AddSceneTotals(const Tally& tally, EvaluateOutput& o) {
  std::ostringstream out;
  const double ari = tally.ari_n ? tally.ari_sum / tally.ari_n : 0.0;
  out << absl::StrFormat("negatives: %d scenes, %d symmetries reported\n", tally.negatives,
                         tally.negative_reports);
  out << absl::StrFormat("scenes where validation's work budget ran out: %d\n", tally.truncated);
  const double ari_true = tally.ari_true_n ? tally.ari_true_sum / tally.ari_true_n : 0.0;
  out << absl::StrFormat("adjusted Rand index of vote clusters vs true transforms: %.3f (all votes, "
                         "others one group), %.3f (true-image votes only)\n",
                         ari, ari_true);
  o.text += out.str();
  o.json["negatives"] = {{"scenes", tally.negatives}, {"reported", tally.negative_reports}};
  o.json["adjusted_rand_index"] = ari;
  o.json["adjusted_rand_index_true_votes"] = ari_true;
  o.json["scenes"] = tally.per_scene;
}

}  // namespace

absl::Status RunEvaluate(int argc, char** argv) {
  Args args = EvaluateArgs();
  if (std::optional<absl::Status> done = ParseOrHelp(args, argc, argv)) return *done;
  if (args.positional().size() != 1) return UsageError("expects exactly one DIR argument");
  ISODEX_ASSIGN_OR_RETURN(const EvaluateSettings settings, GetEvaluateSettings(args));
  ISODEX_ASSIGN_OR_RETURN(const std::vector<fs::path> scenes, BrepFiles(args.positional()[0], "scenes", "truth"));
  Tally tally;
  for (const fs::path& brep : scenes) ISODEX_RETURN_IF_ERROR(ScoreScene(brep, settings, tally));
  EvaluateOutput output = ScoreTable(tally, settings.clustering);
  AddSceneTotals(tally, output);
  if (auto target = args.Get("json")) {
    ISODEX_RETURN_IF_ERROR(WriteText(*target, output.json.dump(2) + "\n"));
    if (*target == "-") return absl::OkStatus();
  }
  std::cout << output.text;
  return absl::OkStatus();
}

}  // namespace isodex::cli

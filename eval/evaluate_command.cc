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
#include "indexer/detect_file.h"
#include "tools/args.h"
#include "eval/commands.h"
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
                                             bool* approximate) {
  std::ifstream in(path);
  if (!in) return absl::NotFoundError(absl::StrCat(path, ": cannot open"));
  nlohmann::json j;
  try {
    in >> j;
    *family = j.at("family").get<std::string>();
    *approximate = j.at("approximate").get<bool>();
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

}  // namespace

int RunEvaluate(int argc, char** argv) {
  Args args("isodex evaluate", "isodex evaluate DIR [--clustering spectral|meanshift6d] [--json FILE|-]",
            "Scores detection against the ground truth of the scenes in DIR (written by\n"
            "'isodex generate DIR --family truth'): per class precision, recall and F1\n"
            "for exact and approximate scenes, symmetries reported on negatives, coverage\n"
            "found over coverage true, adjusted Rand index of the vote clusters.");
  args.Positional("DIR", "directory of NAME.brep + NAME.truth.json scenes");
  args.Option("clustering", "METHOD", "spectral or meanshift6d", "spectral");
  args.Option("tolerance", "X", "corner tolerance of a match, fraction of the diagonal", "0.02");
  args.Option("json", "FILE|-", "write the scores as JSON");
  args.Flag("verbose", "list the false, missed and under-covered symmetries of each scene on stderr");
  AddSamplingOptions(args);
  if (absl::Status s = args.Parse(argc, argv, 1); !s.ok()) {
    PrintError("evaluate", s);
    return kExitUsage;
  }
  if (args.help_requested()) {
    std::cout << args.Help();
    return kExitOk;
  }
  if (args.positional().size() != 1) {
    PrintError("evaluate", absl::InvalidArgumentError("expects exactly one DIR argument"));
    return kExitUsage;
  }
  absl::StatusOr<SamplingOptions> sampling = GetSamplingOptions(args);
  absl::StatusOr<double> tolerance = args.GetDouble("tolerance", 0.02, 1e-6, 1.0);
  for (const absl::Status& s : {sampling.status(), tolerance.status()})
    if (!s.ok()) {
      PrintError("evaluate", s);
      return kExitUsage;
    }
  DetectOptions options;
  options.seed = sampling->seed;
  const std::string method = args.GetOr("clustering", "spectral");
  absl::StatusOr<ClusteringMethod> clustering = ParseClustering(method);
  if (!clustering.ok()) {
    PrintError("evaluate", clustering.status());
    return kExitUsage;
  }
  options.clustering = *clustering;
  const bool verbose = args.Has("verbose");
  const fs::path dir = args.positional()[0];
  std::vector<fs::path> scenes;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.path().extension() == ".brep") scenes.push_back(e.path());
  if (ec || scenes.empty()) {
    PrintError("evaluate", absl::InvalidArgumentError(
                               absl::StrCat(dir.string(), ": no .brep scenes (run isodex generate ",
                                            dir.string(), " --family truth)")));
    return kExitFailure;
  }
  std::sort(scenes.begin(), scenes.end());

  // counts[variant][class]; variant "exact" / "approx".
  std::map<std::string, std::map<std::string, Counts>> counts;
  int negatives = 0, negative_reports = 0, truncated = 0;
  double ari_sum = 0, ari_true_sum = 0;
  int ari_n = 0, ari_true_n = 0;
  nlohmann::json per_scene = nlohmann::json::array();
  for (const fs::path& brep : scenes) {
    fs::path truth_path = brep;
    truth_path.replace_extension(".truth.json");
    std::string family;
    bool approximate = false;
    absl::StatusOr<std::vector<Truth>> truth = ReadTruth(truth_path.string(), &family, &approximate);
    if (!truth.ok()) {
      PrintError("evaluate", truth.status());
      return kExitFailure;
    }
    DetectTrace trace;
    SampleNet net;
    DetectFileExtras extras;
    extras.trace = &trace;
    extras.net = &net;
    absl::StatusOr<PartRecord> record = DetectFile(brep.string(), *sampling, options, extras);
    if (!record.ok()) {
      PrintError("evaluate", record.status());
      return kExitFailure;
    }
    const ModelInfo& info = record->model;
    const Detection* d = &record->detection;
    const StageTimings& timings = d->timings;
    const double ms = timings.pair_ms + timings.cluster_ms + timings.validate_ms;
    const std::string variant = approximate ? "approx" : "exact";
    if (d->validation_truncated) ++truncated;
    if (family == "negative") {
      ++negatives;
      negative_reports += static_cast<int>(d->symmetries.size());
    }
    // Precision: each reported symmetry matches some truth.
    for (const Symmetry& s : d->symmetries) {
      Counts& c = counts[variant][std::string(IsometryClassName(s.params.cls))];
      ++c.reported;
      bool right = false;
      for (const Truth& t : *truth)
        if (Matches(s, t, info.bbox, *tolerance)) {
          right = true;
          break;
        }
      c.reported_right += right;
      if (!right && verbose)
        std::cerr << absl::StrFormat("    false: #%d %s, faces [%s] -> [%s], coverage %.3f, rms %.3g h, support %d\n",
                                     s.id, IsometryClassName(s.params.cls),
                                     absl::StrJoin(s.patch_a.faces, ","), absl::StrJoin(s.patch_b.faces, ","),
                                     s.coverage, s.rms_deviation / net.spacing, s.support);
    }
    // Recall: each truth is matched by a reported symmetry; covered when it
    // also has at least 0.7 of the true coverage.
    for (const Truth& t : *truth) {
      Counts& c = counts[variant][std::string(IsometryClassName(t.cls))];
      ++c.truths;
      double best = -1;
      for (const Symmetry& s : d->symmetries)
        if (Matches(s, t, info.bbox, *tolerance)) best = std::max(best, s.coverage);
      if (best >= 0) ++c.found;
      if (best >= 0.7 * t.coverage) ++c.found_covered;
      if (verbose && best < 0.7 * t.coverage)
        std::cerr << absl::StrFormat("    %s: %s, true coverage %.3f, found %.3f\n",
                                     best < 0 ? "missed" : "undercovered", IsometryClassName(t.cls),
                                     t.coverage, std::max(0.0, best));
    }
    // ARI over the votes: true label = the true symmetry mapping a to b (or
    // b to a) within one net spacing, else -1.
    if (!truth->empty()) {
      std::vector<int> truth_labels, found_labels;
      for (size_t v = 0; v < trace.votes.size(); ++v) {
        const Vec3& pa = net.points[trace.votes[v].a].position;
        const Vec3& pb = net.points[trace.votes[v].b].position;
        int label = -1;
        for (size_t k = 0; k < truth->size() && label < 0; ++k) {
          const RigidTransform& t = (*truth)[k].transform;
          if ((t.Apply(pa) - pb).norm() <= net.spacing ||
              (t.Apply(pb) - pa).norm() <= net.spacing)
            label = static_cast<int>(k);
        }
        truth_labels.push_back(label);
        found_labels.push_back(trace.cluster_of_vote[v]);
      }
      ari_sum += AdjustedRandIndex(truth_labels, found_labels);
      ++ari_n;
      // The same over the true-image votes only: are the votes of each true
      // transform in one cluster, and those of different ones apart?
      std::vector<int> true_only, found_true_only;
      for (size_t v = 0; v < truth_labels.size(); ++v)
        if (truth_labels[v] >= 0) {
          true_only.push_back(truth_labels[v]);
          found_true_only.push_back(found_labels[v]);
        }
      if (!true_only.empty()) {
        ari_true_sum += AdjustedRandIndex(true_only, found_true_only);
        ++ari_true_n;
      }
    }
    per_scene.push_back({{"scene", brep.stem().string()},
                         {"reported", d->symmetries.size()},
                         {"truths", truth->size()},
                         {"validation_truncated", d->validation_truncated},
                         {"ms", ms}});
    std::cerr << absl::StrFormat("  %-32s %3zu reported, %zu true, %.0f ms\n", brep.stem().string(),
                                 d->symmetries.size(), truth->size(), ms);
  }

  nlohmann::json j;
  j["schema"] = "isodex.evaluate/1";
  j["clustering"] = method;
  std::ostringstream out;
  out << "clustering: " << method << "\n";
  out << absl::StrFormat("| %-7s | %-16s | %9s | %6s | %9s | %6s | %6s | %10s |\n", "scenes", "class",
                         "reported", "P", "true", "R", "F1", "R(cov>=.7)");
  out << "|---|---|---|---|---|---|---|---|\n";
  for (const auto& [variant, by_class] : counts) {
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
  const double ari = ari_n ? ari_sum / ari_n : 0.0;
  out << absl::StrFormat("negatives: %d scenes, %d symmetries reported\n", negatives, negative_reports);
  out << absl::StrFormat("scenes where validation's work budget ran out: %d\n", truncated);
  const double ari_true = ari_true_n ? ari_true_sum / ari_true_n : 0.0;
  out << absl::StrFormat("adjusted Rand index of vote clusters vs true transforms: %.3f (all votes, "
                         "others one group), %.3f (true-image votes only)\n",
                         ari, ari_true);
  j["negatives"] = {{"scenes", negatives}, {"reported", negative_reports}};
  j["adjusted_rand_index"] = ari;
  j["adjusted_rand_index_true_votes"] = ari_true;
  j["scenes"] = per_scene;
  if (auto target = args.Get("json")) {
    if (absl::Status s = WriteText(*target, j.dump(2) + "\n"); !s.ok()) {
      PrintError("evaluate", s);
      return kExitFailure;
    }
    if (*target == "-") return kExitOk;
  }
  std::cout << out.str();
  return kExitOk;
}

}  // namespace isodex::cli

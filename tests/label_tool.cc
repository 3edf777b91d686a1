// label_symmetry_tool: symmetry labels (eval/label_model.h) of model files,
// one tab-separated line each, for running the labels over a corpus by
// hand (not part of ctest; the lead wires a subcommand later).
//
//   label_symmetry_tool [--json DIR] [--tests MIN] [--coverage C]
//                       [--tolerance T] [--points N] [--refine] FILE...
//
// Columns: file, point group, mirrors, axes (order, 0 = continuous),
// rotoreflections, inversion, samples, candidates, read/sample/label ms,
// failed faces, the smallest coverage of a kept element. --json writes
// DIR/<file name>.labels.json; --tests MIN prints every test with exact
// coverage >= MIN after the line (slow); --refine sets LabelOptions::refine.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "eval/label_model.h"
#include "eval/symmetry_labels_json.h"

namespace {

std::string Dir(const isodex::Vec3& d) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "%.4f,%.4f,%.4f", d.x(), d.y(), d.z());
  return buf;
}

int Usage() {
  std::fprintf(stderr,
               "usage: label_symmetry_tool [--json DIR] [--tests MIN] [--coverage C] "
               "[--tolerance T] [--points N] [--refine] FILE...\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  isodex::LabelModelOptions options;
  std::string json_dir;
  double tests_min = -1.0;
  std::vector<std::string> files;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> const char* { return i + 1 < argc ? argv[++i] : nullptr; };
    if (a == "--json" || a == "--tests" || a == "--coverage" || a == "--tolerance" ||
        a == "--points") {
      const char* v = value();
      if (!v) return Usage();
      if (a == "--json") json_dir = v;
      if (a == "--tests") tests_min = std::atof(v);
      if (a == "--coverage") options.labels.min_coverage = std::atof(v);
      if (a == "--tolerance") options.labels.distance_tolerance = std::atof(v);
      if (a == "--points") options.target_points = std::atoi(v);
    } else if (a == "--refine") {
      options.labels.refine = true;
    } else if (!a.empty() && a[0] == '-') {
      return Usage();
    } else {
      files.push_back(a);
    }
  }
  if (files.empty()) return Usage();
  options.labels.record_tests = tests_min >= 0.0;
  int failures = 0;
  for (const std::string& f : files) {
    isodex::LabelModelStats stats;
    absl::StatusOr<isodex::SymmetryLabels> labels = isodex::LabelModelFile(f, options, &stats);
    if (!labels.ok()) {
      std::printf("%s\tERROR\t%s\n", f.c_str(), std::string(labels.status().message()).c_str());
      ++failures;
      continue;
    }
    std::string axes, roto;
    for (const isodex::LabelAxis& a : labels->axes)
      axes += (axes.empty() ? "" : " ") + std::to_string(a.order) + "@" + Dir(a.direction);
    for (const isodex::LabelAxis& a : labels->rotoreflections)
      roto += (roto.empty() ? "" : " ") + std::to_string(a.order) + "@" + Dir(a.direction);
    double weakest = 1.0;
    for (const isodex::LabelMirror& m : labels->mirrors) weakest = std::min(weakest, m.coverage);
    for (const isodex::LabelAxis& a : labels->axes) weakest = std::min(weakest, a.coverage);
    std::printf(
        "%s\t%s\tm=%zu\taxes=[%s]\tS=[%s]\tinv=%d\tn=%d\tcand=%d\t%.0f/%.0f/%.0f ms\tfailed=%d"
        "\tweakest=%.4f\n",
        f.c_str(), labels->schoenflies.c_str(), labels->mirrors.size(), axes.c_str(), roto.c_str(),
        labels->inversion ? 1 : 0, labels->samples, labels->candidates, stats.read_ms,
        stats.sample_ms, stats.label_ms, stats.failed_faces, weakest);
    for (const isodex::LabelTest& t : labels->tests)
      if (t.coverage >= tests_min)
        std::printf("  %-14s %s %8.3f deg  coverage %.4f\n", t.kind.c_str(),
                    Dir(t.direction).c_str(), t.angle_deg, t.coverage);
    std::fflush(stdout);
    if (!json_dir.empty()) {
      const std::string name = f.substr(f.find_last_of('/') + 1);
      std::ofstream out(json_dir + "/" + name + ".labels.json");
      out << isodex::SymmetryLabelsJson(*labels);
    }
  }
  return failures ? 1 : 0;
}

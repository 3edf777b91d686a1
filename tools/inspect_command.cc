// isodex inspect: read a model, sample it, and summarise faces, net and
// signatures (human-readable and JSON).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "absl/strings/str_format.h"
#include "core/occt/brep_model.h"
#include "core/occt/sampler.h"
#include "tools/args.h"
#include "tools/model_input.h"
#include "tools/commands.h"
#include "tools/output.h"

namespace isodex::cli {
int RunInspect(int argc, char** argv) {
  Args args("isodex inspect",
            "isodex inspect MODEL [--json FILE|-] [--spacing H] [--pairing-samples N] "
            "[--seed S]",
            "Reads a STEP, IGES or BREP model, builds its sample net and signatures,\n"
            "and prints a summary: faces by surface type, area, bounding box, net\n"
            "size, pairing subset, umbilic fraction, curvature ranges, time per stage.");
  args.Positional("MODEL", "model file (.step/.stp, .iges/.igs, .brep/.brp)");
  args.Option("json", "FILE|-", "also write the summary as JSON to FILE, or to stdout with -"
              " (the text summary is then not printed)");
  AddSamplingOptions(args);
  if (absl::Status s = args.Parse(argc, argv, 1); !s.ok()) {
    PrintError("inspect", s);
    return kExitUsage;
  }
  if (args.help_requested()) {
    std::cout << args.Help();
    return kExitOk;
  }
  if (args.positional().size() != 1) {
    PrintError("inspect", absl::InvalidArgumentError(
                              "expects exactly one MODEL argument (see isodex inspect --help)"));
    return kExitUsage;
  }
  absl::StatusOr<SamplingOptions> options = GetSamplingOptions(args);
  if (!options.ok()) {
    PrintError("inspect", options.status());
    return kExitUsage;
  }
  absl::StatusOr<SampledModel> sampled = ReadAndSample(args.positional()[0], *options);
  if (!sampled.ok()) {
    PrintError("inspect", sampled.status());
    return kExitFailure;
  }
  const SampleNet* net = &sampled->net;
  const SamplingStats& stats = sampled->stats;
  const ModelInfo& info = sampled->model.info();

  std::map<std::string, int> by_type;
  for (const FaceInfo& f : info.faces) by_type[std::string(SurfaceTypeName(f.surface))]++;
  int64_t umbilic = 0, cross_links = 0;
  double k1_min = 0, k1_max = 0, k2_min = 0, k2_max = 0;
  bool any = false;
  for (int32_t i = 0; i < net->size(); ++i) {
    const SamplePoint& p = net->points[i];
    cross_links += net->LinkEnd(i) - net->CrossLinkBegin(i);
    if (p.umbilic) {
      ++umbilic;
      continue;
    }
    if (!any) {
      k1_min = k1_max = p.k1;
      k2_min = k2_max = p.k2;
      any = true;
    }
    k1_min = std::min(k1_min, p.k1);
    k1_max = std::max(k1_max, p.k1);
    k2_min = std::min(k2_min, p.k2);
    k2_max = std::max(k2_max, p.k2);
  }
  const double umbilic_fraction =
      net->size() > 0 ? static_cast<double>(umbilic) / net->size() : 0.0;
  const double read_ms = sampled->read_ms, sample_ms = sampled->sample_ms;

  nlohmann::json j;
  j["schema"] = "isodex.inspect/1";
  j["model"] = ModelJson(info);
  j["model"]["source_unit"] = info.source_unit;
  j["model"]["unit_to_mm"] = info.unit_to_mm;
  j["model"]["adjacent_face_pairs"] = info.adjacency.size();
  j["faces_by_type"] = by_type;
  nlohmann::json faces = nlohmann::json::array();
  for (const FaceInfo& f : info.faces)
    faces.push_back({{"index", f.index},
                     {"surface", std::string(SurfaceTypeName(f.surface))},
                     {"reversed", f.reversed},
                     {"area", f.area},
                     {"bbox", BoxJson(f.bbox)},
                     {"points", f.index < static_cast<int>(net->face_count.size())
                                    ? net->face_count[f.index]
                                    : 0}});
  j["face_list"] = faces;
  j["net"] = {{"spacing", net->spacing},
              {"points", net->size()},
              {"pairing_points", net->pairing.size()},
              {"umbilic_fraction", umbilic_fraction},
              {"cross_face_links", cross_links / 2},
              {"grid_cells", stats.cells},
              {"failed_faces", stats.failed_faces}};
  j["curvature"] = {{"k1", {k1_min, k1_max}}, {"k2", {k2_min, k2_max}}};
  j["timings_ms"] = {{"read", read_ms},
                     {"grid", stats.grid_ms},
                     {"evaluate", stats.eval_ms},
                     {"link", stats.link_ms},
                     {"sample", sample_ms},
                     {"total", read_ms + sample_ms}};

  if (auto target_path = args.Get("json")) {
    if (absl::Status s = WriteText(*target_path, j.dump(2) + "\n"); !s.ok()) {
      PrintError("inspect", s);
      return kExitFailure;
    }
    if (*target_path == "-") return kExitOk;
  }
  std::ostringstream out;
  out << absl::StrFormat("%s (%s, unit %s)\n", info.path, ModelFormatName(info.format),
                         info.source_unit);
  out << absl::StrFormat("  faces        %zu:", info.faces.size());
  for (const auto& [type, n] : by_type) out << " " << type << " " << n;
  out << "\n";
  out << absl::StrFormat("  area         %.6g mm^2\n", info.area);
  out << absl::StrFormat("  bbox         [%.6g %.6g %.6g] - [%.6g %.6g %.6g], diagonal %.6g mm\n",
                         info.bbox.min.x(), info.bbox.min.y(), info.bbox.min.z(),
                         info.bbox.max.x(), info.bbox.max.y(), info.bbox.max.z(),
                         info.diagonal);
  out << absl::StrFormat("  net          %d points at h = %.4g mm, %lld cross-face links\n",
                         net->size(), net->spacing, static_cast<long long>(cross_links / 2));
  out << absl::StrFormat("  pairing      %zu points (seed %llu)\n", net->pairing.size(),
                         static_cast<unsigned long long>(options->seed));
  out << absl::StrFormat("  umbilic      %.1f%% of the net\n", 100.0 * umbilic_fraction);
  if (any)
    out << absl::StrFormat("  curvature    k1 in [%.4g, %.4g], k2 in [%.4g, %.4g] (1/mm)\n",
                           k1_min, k1_max, k2_min, k2_max);
  if (stats.failed_faces > 0)
    out << absl::StrFormat("  warning      %d faces could not be evaluated\n",
                           stats.failed_faces);
  out << absl::StrFormat(
      "  time         read %.1f ms, grid %.1f ms, evaluate %.1f ms, link %.1f ms\n", read_ms,
      stats.grid_ms, stats.eval_ms, stats.link_ms);
  std::cout << out.str();
  return kExitOk;
}

}  // namespace isodex::cli

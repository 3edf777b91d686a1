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
#include "core/status_macros.h"
#include "tools/args.h"
#include "tools/model_input.h"
#include "tools/command_status.h"
#include "tools/commands.h"
#include "tools/isolated_model.h"
#include "tools/output.h"

namespace isodex::cli {
namespace {

Args InspectArgs() {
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
  AddWorkerOptions(args);
  return args;
}

// What inspect says about a sampled model beyond its description.
struct NetSummary {
  std::map<std::string, int> faces_by_type;
  int64_t umbilic = 0, cross_links = 0;  // cross_links counts each link twice
  double umbilic_fraction = 0;
  bool any_curvature = false;  // false when every point is umbilic
  double k1_min = 0, k1_max = 0, k2_min = 0, k2_max = 0;
};

NetSummary SummariseNet(const ModelInfo& info, const SampleNet& net) {
  NetSummary n;
  for (const FaceInfo& f : info.faces) n.faces_by_type[std::string(SurfaceTypeName(f.surface))]++;
  for (int32_t i = 0; i < net.size(); ++i) {
    const SamplePoint& p = net.points[i];
    n.cross_links += net.LinkEnd(i) - net.CrossLinkBegin(i);
    if (p.umbilic) {
      ++n.umbilic;
      continue;
    }
    if (!n.any_curvature) {
      n.k1_min = n.k1_max = p.k1;
      n.k2_min = n.k2_max = p.k2;
      n.any_curvature = true;
    }
    n.k1_min = std::min(n.k1_min, p.k1);
    n.k1_max = std::max(n.k1_max, p.k1);
    n.k2_min = std::min(n.k2_min, p.k2);
    n.k2_max = std::max(n.k2_max, p.k2);
  }
  n.umbilic_fraction = net.size() > 0 ? static_cast<double>(n.umbilic) / net.size() : 0.0;
  return n;
}

// The isodex.inspect/1 JSON.
nlohmann::json InspectJson(const SampledModel& sampled, const NetSummary& n) {
  const ModelInfo& info = sampled.model.info();
  const SampleNet& net = sampled.net;
  const SamplingStats& stats = sampled.stats;
  nlohmann::json j;
  j["schema"] = "isodex.inspect/1";
  j["model"] = ModelJson(info);
  j["model"]["source_unit"] = info.source_unit;
  j["model"]["unit_to_mm"] = info.unit_to_mm;
  j["model"]["adjacent_face_pairs"] = info.adjacency.size();
  j["faces_by_type"] = n.faces_by_type;
  nlohmann::json faces = nlohmann::json::array();
  for (const FaceInfo& f : info.faces)
    faces.push_back({{"index", f.index},
                     {"surface", std::string(SurfaceTypeName(f.surface))},
                     {"reversed", f.reversed},
                     {"area", f.area},
                     {"bbox", BoxJson(f.bbox)},
                     {"points", f.index < static_cast<int>(net.face_count.size())
                                    ? net.face_count[f.index]
                                    : 0}});
  j["face_list"] = faces;
  j["net"] = {{"spacing", net.spacing},
              {"points", net.size()},
              {"pairing_points", net.pairing.size()},
              {"umbilic_fraction", n.umbilic_fraction},
              {"cross_face_links", n.cross_links / 2},
              {"grid_cells", stats.cells},
              {"failed_faces", stats.failed_faces}};
  j["curvature"] = {{"k1", {n.k1_min, n.k1_max}}, {"k2", {n.k2_min, n.k2_max}}};
  const double read_ms = sampled.read_ms, sample_ms = sampled.sample_ms;
  j["timings_ms"] = {{"read", read_ms},
                     {"grid", stats.grid_ms},
                     {"evaluate", stats.eval_ms},
                     {"link", stats.link_ms},
                     {"sample", sample_ms},
                     {"total", read_ms + sample_ms}};
  return j;
}

// The text summary.
std::string InspectSummary(const SampledModel& sampled, const NetSummary& n, uint64_t seed) {
  const ModelInfo& info = sampled.model.info();
  const SampleNet& net = sampled.net;
  const SamplingStats& stats = sampled.stats;
  std::ostringstream out;
  out << absl::StrFormat("%s (%s, unit %s)\n", info.path, ModelFormatName(info.format),
                         info.source_unit);
  out << absl::StrFormat("  faces        %zu:", info.faces.size());
  for (const auto& [type, count] : n.faces_by_type) out << " " << type << " " << count;
  out << "\n";
  out << absl::StrFormat("  area         %.6g mm^2\n", info.area);
  out << absl::StrFormat("  bbox         [%.6g %.6g %.6g] - [%.6g %.6g %.6g], diagonal %.6g mm\n",
                         info.bbox.min.x(), info.bbox.min.y(), info.bbox.min.z(),
                         info.bbox.max.x(), info.bbox.max.y(), info.bbox.max.z(),
                         info.diagonal);
  out << absl::StrFormat("  net          %d points at h = %.4g mm, %lld cross-face links\n",
                         net.size(), net.spacing, static_cast<long long>(n.cross_links / 2));
  out << absl::StrFormat("  pairing      %zu points (seed %llu)\n", net.pairing.size(),
                         static_cast<unsigned long long>(seed));
  out << absl::StrFormat("  umbilic      %.1f%% of the net\n", 100.0 * n.umbilic_fraction);
  if (n.any_curvature)
    out << absl::StrFormat("  curvature    k1 in [%.4g, %.4g], k2 in [%.4g, %.4g] (1/mm)\n",
                           n.k1_min, n.k1_max, n.k2_min, n.k2_max);
  if (stats.failed_faces > 0)
    out << absl::StrFormat("  warning      %d faces could not be evaluated\n",
                           stats.failed_faces);
  out << absl::StrFormat(
      "  time         read %.1f ms, grid %.1f ms, evaluate %.1f ms, link %.1f ms\n",
      sampled.read_ms, stats.grid_ms, stats.eval_ms, stats.link_ms);
  return out.str();
}

}  // namespace

absl::Status RunInspect(int argc, char** argv) {
  Args args = InspectArgs();
  if (std::optional<absl::Status> done = ParseOrHelp(args, argc, argv)) return *done;
  if (args.positional().size() != 1)
    return UsageError("expects exactly one MODEL argument (see isodex inspect --help)");
  absl::StatusOr<SamplingOptions> options = GetSamplingOptions(args);
  if (!options.ok()) return AsUsageError(options.status());
  ISODEX_ASSIGN_OR_RETURN(const WorkerLimits limits, GetWorkerLimits(args));
  // Read and summarised in a worker; the summary comes back.
  const SamplingOptions sampling = *options;
  ISODEX_ASSIGN_OR_RETURN(
      const nlohmann::json out,
      RunJsonInWorker(
          args.positional()[0],
          [&sampling](const std::string& path) -> absl::StatusOr<nlohmann::json> {
            ISODEX_ASSIGN_OR_RETURN(const SampledModel sampled, ReadAndSample(path, sampling));
            const NetSummary summary = SummariseNet(sampled.model.info(), sampled.net);
            return nlohmann::json{{"json", InspectJson(sampled, summary)},
                                  {"text", InspectSummary(sampled, summary, sampling.seed)}};
          },
          limits));
  if (auto target_path = args.Get("json")) {
    ISODEX_RETURN_IF_ERROR(WriteText(*target_path, out["json"].dump(2) + "\n"));
    if (*target_path == "-") return absl::OkStatus();
  }
  std::cout << out["text"].get<std::string>();
  return absl::OkStatus();
}

}  // namespace isodex::cli

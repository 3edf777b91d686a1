// isodex detect: the symmetries of one model (isodex.detect/1 JSON).
#include <cmath>
#include <iostream>
#include <sstream>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "core/detect.h"
#include "core/part_symmetry.h"
#include "core/status_macros.h"
#include "indexer/detect_file.h"
#include "tools/args.h"
#include "tools/command_status.h"
#include "tools/commands.h"
#include "tools/isolated_model.h"
#include "tools/detection_json.h"
#include "tools/model_input.h"
#include "tools/output.h"

namespace isodex::cli {

std::string DescribeSymmetry(const Symmetry& s) {
  const IsometryParams& p = s.params;
  std::string what;
  const double deg = p.angle * 180.0 / M_PI;
  auto v = [](const Vec3& x) { return absl::StrFormat("(%.4g, %.4g, %.4g)", x.x(), x.y(), x.z()); };
  switch (p.cls) {
    case IsometryClass::kRotation:
      what = absl::StrFormat("%.2f deg about %s through %s", deg, v(p.axis_direction), v(p.axis_point));
      break;
    case IsometryClass::kScrew:
      what = absl::StrFormat("%.2f deg about %s through %s, shift %s", deg, v(p.axis_direction),
                             v(p.axis_point), v(p.translation));
      break;
    case IsometryClass::kTranslation:
      what = absl::StrFormat("by %s (%.4g mm)", v(p.translation), p.translation.norm());
      break;
    case IsometryClass::kReflection:
      what = absl::StrFormat("plane normal %s through %s", v(p.plane_normal), v(p.plane_point));
      break;
    case IsometryClass::kGlideReflection:
      what = absl::StrFormat("plane normal %s through %s, glide %s", v(p.plane_normal),
                             v(p.plane_point), v(p.translation));
      break;
    case IsometryClass::kRotoreflection:
      what = absl::StrFormat("%.2f deg about %s, fixed point %s", deg, v(p.axis_direction),
                             v(p.axis_point));
      break;
    default:
      break;
  }
  return absl::StrFormat("#%d %s %s\n     faces [%s] -> [%s], coverage %.1f%%, rms %.3g mm, "
                         "support %d",
                         s.id, IsometryClassName(p.cls), what, absl::StrJoin(s.patch_a.faces, ","),
                         absl::StrJoin(s.patch_b.faces, ","), 100 * s.coverage, s.rms_deviation,
                         s.support);
}

namespace {

Args DetectArgs() {
  Args args("isodex detect",
            "isodex detect MODEL [--json FILE|-] [--seed S] [--spacing H] [--pairing-samples N] "
            "[--clustering spectral|meanshift6d]",
            "Finds the model's symmetries: pairs of surface patches related by a rotation,\n"
            "translation, screw, reflection, glide reflection or rotoreflection, and the\n"
            "symmetry groups they form (cyclic, dihedral, linear patterns, mirrors).\n"
            "Prints a summary; --json writes the isodex.detect/1 JSON.");
  args.Positional("MODEL", "model file (.step/.stp, .iges/.igs, .brep/.brp)");
  args.Option("json", "FILE|-", "write isodex.detect/1 JSON to FILE, or to stdout with -");
  args.Option("clustering", "METHOD",
              "spectral (per isometry class, the paper) or meanshift6d (Mitra 2006 baseline)",
              "spectral");
  AddOrientationOption(args);
  args.Flag("no-timings", "write every timing as 0 (byte-identical JSON for the same seed)");
  AddSamplingOptions(args);
  AddWorkerOptions(args);
  return args;
}

// The summary `isodex detect` prints without --json -.
std::string DetectSummary(const ModelInfo& info, const Detection& detection) {
  const StageTimings& t = detection.timings;
  std::ostringstream out;
  out << absl::StrFormat("%s: %zu faces, %d net points, %zu symmetries, %zu groups (%.0f ms)\n",
                         info.path, info.faces.size(), detection.net_points,
                         detection.symmetries.size(), detection.groups.size(), t.total_ms);
  for (const Symmetry& s : detection.symmetries) out << "  " << DescribeSymmetry(s) << "\n";
  for (const SymmetryGroup& g : detection.groups)
    out << absl::StrFormat("  group %s order %d: symmetries [%s]\n", GroupTypeName(g.type),
                           g.order, absl::StrJoin(g.members, ","));
  if (detection.validation_truncated)
    out << "  note: validation's work budget ran out; smaller clusters were not validated\n";
  const PartSymmetry whole =
      WholePartSymmetry(detection.symmetries, detection.groups, info.diagonal);
  out << absl::StrFormat("  whole part: %s (generators [%s], coverage %.1f%%)\n",
                         whole.schoenflies, absl::StrJoin(whole.generators, ","),
                         100 * whole.coverage);
  out << absl::StrFormat(
      "  time: read %.0f ms, sample %.0f ms, pair %.0f ms, cluster %.0f ms, validate %.0f ms\n",
      t.read_ms, t.sample_ms, t.pair_ms, t.cluster_ms, t.validate_ms);
  return out.str();
}

}  // namespace

absl::Status RunDetect(int argc, char** argv) {
  Args args = DetectArgs();
  if (std::optional<absl::Status> done = ParseOrHelp(args, argc, argv)) return *done;
  if (args.positional().size() != 1) return UsageError("expects exactly one MODEL argument");
  absl::StatusOr<SamplingOptions> sampling = GetSamplingOptions(args);
  if (!sampling.ok()) return AsUsageError(sampling.status());
  absl::StatusOr<ClusteringMethod> clustering =
      ParseClustering(args.GetOr("clustering", "spectral"));
  absl::StatusOr<OrientationMethod> orientation =
      ParseOrientation(args.GetOr("orientation", "combined"));
  ISODEX_RETURN_IF_ERROR(AsUsageError(FirstError({clustering.status(), orientation.status()})));
  DetectOptions options;
  options.seed = sampling->seed;
  options.clustering = *clustering;
  options.votes.orientation.method = *orientation;

  ISODEX_ASSIGN_OR_RETURN(const WorkerLimits limits, GetWorkerLimits(args));
  ISODEX_ASSIGN_OR_RETURN(const PartRecord record,
                          DetectInWorker(args.positional()[0], *sampling, options, limits));
  if (auto target = args.Get("json")) {
    const nlohmann::json j =
        DetectionJson(record.model, record.detection, !args.Has("no-timings"));
    ISODEX_RETURN_IF_ERROR(WriteText(*target, j.dump(2) + "\n"));
    if (*target == "-") return absl::OkStatus();
  }
  std::cout << DetectSummary(record.model, record.detection);
  return absl::OkStatus();
}

}  // namespace isodex::cli

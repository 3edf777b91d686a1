// isodex votes: the cloud of isometry votes of a model, per class, for
// plotting and debugging (issue: detection I).
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <iostream>
#include <sstream>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/status_macros.h"
#include "core/votes.h"
#include "tools/args.h"
#include "tools/command_status.h"
#include "tools/commands.h"
#include "tools/isolated_model.h"
#include "tools/model_input.h"
#include "tools/output.h"

namespace isodex::cli {
namespace {

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

constexpr double kDeg = 180.0 / M_PI;

nlohmann::json VoteJson(const Vote& v) {
  const IsometryParams& p = v.params;
  nlohmann::json j = {{"class", std::string(IsometryClassName(p.cls))}, {"a", v.a}, {"b", v.b}};
  switch (p.cls) {
    case IsometryClass::kRotation:
    case IsometryClass::kScrew:
    case IsometryClass::kRotoreflection:
      j["axis"] = {{"point", Vec3Json(p.axis_point)}, {"direction", Vec3Json(p.axis_direction)}};
      j["angle_deg"] = p.angle * kDeg;
      break;
    case IsometryClass::kReflection:
    case IsometryClass::kGlideReflection:
      j["plane"] = {{"point", Vec3Json(p.plane_point)}, {"normal", Vec3Json(p.plane_normal)}};
      break;
    default:
      break;
  }
  if (p.cls == IsometryClass::kTranslation || p.cls == IsometryClass::kScrew ||
      p.cls == IsometryClass::kGlideReflection)
    j["translation"] = Vec3Json(p.translation);
  j["orientation_residual"] = v.orientation_residual;
  return j;
}

Args VotesArgs() {
  Args args("isodex votes",
            "isodex votes MODEL [--json FILE|-] [--all] [--orientation geometric|ring] ...",
            "Pairs the model's sample points by curvature signature, orients their\n"
            "frames, and classifies each pair's isometry into the five classes.\n"
            "Prints per class the number of votes and summary statistics; with --json,\n"
            "the same as JSON, and with --all every vote (class, parameters, the two\n"
            "net point ids).");
  args.Positional("MODEL", "model file (.step/.stp, .iges/.igs, .brep/.brp)");
  args.Option("json", "FILE|-", "write JSON to FILE, or to stdout with -");
  args.Flag("all", "with --json: include every vote");
  AddOrientationOption(args);
  args.Option("tolerance", "X", "relative curvature tolerance of pairing", "0.05");
  args.Option("max-partners", "N", "partners per pairing point at most", "20");
  AddSamplingOptions(args);
  AddWorkerOptions(args);
  return args;
}

struct VotesSettings {
  SamplingOptions sampling;
  VoteOptions votes;
};

absl::StatusOr<VotesSettings> GetVotesSettings(const Args& args) {
  absl::StatusOr<SamplingOptions> sampling = GetSamplingOptions(args);
  VoteOptions options;
  auto tolerance = args.GetDouble("tolerance", options.pairing.relative_tolerance, 1e-6, 1.0);
  auto partners = args.GetInt("max-partners", options.pairing.max_partners_per_point, 1, 10000);
  ISODEX_RETURN_IF_ERROR(
      AsUsageError(FirstError({sampling.status(), tolerance.status(), partners.status()})));
  options.pairing.relative_tolerance = *tolerance;
  options.pairing.max_partners_per_point = static_cast<int32_t>(*partners);
  absl::StatusOr<OrientationMethod> orientation =
      ParseOrientation(args.GetOr("orientation", "combined"));
  if (!orientation.ok()) return AsUsageError(orientation.status());
  options.orientation.method = *orientation;
  if (args.Has("all") && !args.Has("json")) return UsageError("--all needs --json");
  return VotesSettings{*sampling, options};
}

// The isodex.votes/1 JSON (without the votes themselves) and the table.
struct VotesOutput {
  nlohmann::json json;
  std::string text;
};

VotesOutput DescribeVotes(const SampledModel& sampled, const std::vector<Vote>& votes,
                          const std::string& orientation, double vote_ms) {
  const ModelInfo& info = sampled.model.info();
  std::array<std::vector<const Vote*>, kIsometryClassCount> by_class;
  for (const Vote& v : votes) by_class[static_cast<int>(v.params.cls)].push_back(&v);
  VotesOutput o;
  nlohmann::json& j = o.json;
  j["schema"] = "isodex.votes/1";
  j["model"] = ModelJson(info);
  j["net"] = {{"points", sampled.net.size()},
              {"pairing_points", sampled.net.pairing.size()},
              {"spacing", sampled.net.spacing}};
  j["orientation"] = orientation;
  j["votes"] = votes.size();
  nlohmann::json classes = nlohmann::json::array();
  std::ostringstream text;
  text << absl::StrFormat("%s: %zu votes from %zu pairing points (%.1f ms)\n", info.path,
                          votes.size(), sampled.net.pairing.size(), vote_ms);
  text << absl::StrFormat("  %-17s %8s %7s %14s %16s %14s\n", "class", "votes", "share",
                          "median angle", "median shift/D", "median resid.");
  for (int c = 1; c < kIsometryClassCount; ++c) {
    const auto& list = by_class[c];
    std::vector<double> angles, shifts, residuals;
    for (const Vote* v : list) {
      angles.push_back(v->params.angle * kDeg);
      shifts.push_back(v->params.translation.norm() / info.diagonal);
      residuals.push_back(v->orientation_residual);
    }
    const std::string name(IsometryClassName(static_cast<IsometryClass>(c)));
    const double share = votes.empty() ? 0.0 : static_cast<double>(list.size()) / votes.size();
    classes.push_back({{"class", name},
                       {"votes", list.size()},
                       {"share", share},
                       {"median_angle_deg", Median(angles)},
                       {"median_shift_over_diagonal", Median(shifts)},
                       {"median_orientation_residual", Median(residuals)}});
    text << absl::StrFormat("  %-17s %8zu %6.1f%% %13.2f° %16.4f %14.3g\n", name, list.size(),
                            100 * share, Median(angles), Median(shifts), Median(residuals));
  }
  j["classes"] = classes;
  j["timings_ms"] = {{"read", sampled.read_ms}, {"sample", sampled.sample_ms},
                     {"pair", vote_ms}};
  o.text = text.str();
  return o;
}

// The votes of a sampled model, described: {"json": isodex.votes/1 (with
// every vote when `all`), "text": the table}.
nlohmann::json DescribeModelVotes(const SampledModel& sampled, const VoteOptions& options,
                                  const std::string& orientation, bool all) {
  const ModelInfo& info = sampled.model.info();
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<Vote> votes =
      ComputeVotesWithin(sampled.net, info.centroid, info.diagonal, options);
  const double vote_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  VotesOutput output = DescribeVotes(sampled, votes, orientation, vote_ms);
  if (all) {
    nlohmann::json every = nlohmann::json::array();
    for (const Vote& v : votes) every.push_back(VoteJson(v));
    output.json["all_votes"] = every;
  }
  return {{"json", output.json}, {"text", output.text}};
}

}  // namespace

absl::Status RunVotes(int argc, char** argv) {
  Args args = VotesArgs();
  if (std::optional<absl::Status> done = ParseOrHelp(args, argc, argv)) return *done;
  if (args.positional().size() != 1) return UsageError("expects exactly one MODEL argument");
  ISODEX_ASSIGN_OR_RETURN(const VotesSettings settings, GetVotesSettings(args));
  ISODEX_ASSIGN_OR_RETURN(const WorkerLimits limits, GetWorkerLimits(args));
  const std::string orientation = args.GetOr("orientation", "combined");
  const bool all = args.Has("all");
  // Read, paired and described in a worker; the description comes back.
  ISODEX_ASSIGN_OR_RETURN(
      const nlohmann::json out,
      RunJsonInWorker(
          args.positional()[0],
          [&](const std::string& path) -> absl::StatusOr<nlohmann::json> {
            ISODEX_ASSIGN_OR_RETURN(const SampledModel sampled,
                                    ReadAndSample(path, settings.sampling));
            return DescribeModelVotes(sampled, settings.votes, orientation, all);
          },
          limits));
  VotesOutput output{out["json"], out["text"].get<std::string>()};
  if (auto target = args.Get("json")) {
    ISODEX_RETURN_IF_ERROR(WriteText(*target, output.json.dump(2) + "\n"));
    if (*target == "-") return absl::OkStatus();
  }
  std::cout << output.text;
  return absl::OkStatus();
}

}  // namespace isodex::cli

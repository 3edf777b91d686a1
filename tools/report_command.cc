// isodex report, export, render: pictures of a detection. The input is a
// model file (read, sampled and detected here, as isodex detect does) or a
// part of a database (its stored detection; the source file is re-read for
// the tessellation and must be unchanged).
#include <fstream>
#include <iostream>
#include <sstream>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/detect.h"
#include "core/occt/tessellation.h"
#include "core/status_macros.h"
#include "indexer/sha256.h"
#include "storage/sqlite_store.h"
#include "tools/args.h"
#include "tools/chromium.h"
#include "tools/command_status.h"
#include "tools/commands.h"
#include "tools/gltf_export.h"
#include "tools/isolated_model.h"
#include "tools/model_input.h"
#include "tools/output.h"
#include "tools/picture_input.h"
#include "tools/report_html.h"
#include "tools/report_scene.h"

namespace isodex::cli {
namespace {

bool IsHtml(const std::string& path) {
  return absl::EndsWithIgnoreCase(path, ".html") || absl::EndsWithIgnoreCase(path, ".htm");
}

absl::Status WriteBytes(const std::string& path, const std::string& bytes) {
  return WriteText(path, bytes);
}

// Parses and checks the common arguments; the status to end the command
// with on help or bad usage.
std::optional<absl::Status> ParsePictureArgs(Args& args, int argc, char** argv,
                                             bool html_allowed) {
  if (std::optional<absl::Status> done = ParseOrHelp(args, argc, argv)) return done;
  if (args.positional().size() != 1)
    return UsageError(html_allowed ? "expects exactly one MODEL, PART_ID or REPORT.html"
                                   : "expects exactly one MODEL or PART_ID");
  if (args.Has("similar") && !args.Has("db"))
    return UsageError("--similar needs a stored part: PART_ID --db DB");
  if (!args.Get("output") || args.Get("output")->empty())
    return UsageError("-o/--output FILE is required");
  return std::nullopt;
}

// `timeout_help` as AddWorkerOptions.
void AddInputOptions(Args& args, const std::string& timeout_help = "") {
  args.Option("output", "FILE", "the file to write (also -o FILE)");
  args.Option("db", "DB", "read PART_ID's stored detection from this database (SQLite file or postgresql:// URI)");
  args.Option("deflection", "REL", "mesh chordal deflection relative to the model's diagonal",
              "0.002");
  args.Option("clustering", "METHOD", "as isodex detect (model files only)", "spectral");
  args.Option("shown-coverage", "F",
              "the overview draws the groups and symmetries covering at least this\n"
              "                          fraction of the area (the rest is listed, collapsed by type)",
              "0.1");
  args.Option("shown-max", "N", "and at most this many of them, by coverage", "8");
  args.Flag("show-all", "draw every group and symmetry in the overview");
  AddOrientationOption(args);
  AddSamplingOptions(args);
  AddWorkerOptions(args, timeout_help);
}

// Everything after the options: the input, its detection, mesh and scene.
// A usage error for a bad option value.
absl::StatusOr<Picture> LoadFromArgs(const Args& args) {
  PictureOptions options;
  absl::StatusOr<SamplingOptions> sampling = GetSamplingOptions(args);
  absl::StatusOr<double> deflection = args.GetDouble("deflection", 0.002, 1e-5, 0.2);
  absl::StatusOr<ClusteringMethod> clustering =
      ParseClustering(args.GetOr("clustering", "spectral"));
  absl::StatusOr<OrientationMethod> orientation =
      ParseOrientation(args.GetOr("orientation", "combined"));
  absl::StatusOr<double> shown_coverage = args.GetDouble("shown-coverage", 0.1, 0.0, 1.0);
  absl::StatusOr<int64_t> shown_max = args.GetInt("shown-max", 8, 0, 1000);
  absl::StatusOr<WorkerLimits> limits = GetWorkerLimits(args);
  ISODEX_RETURN_IF_ERROR(AsUsageError(
      FirstError({sampling.status(), deflection.status(), clustering.status(),
                  orientation.status(), shown_coverage.status(), shown_max.status(),
                  limits.status()})));
  options.overview.min_coverage = *shown_coverage;
  options.overview.max_shown = static_cast<int32_t>(*shown_max);
  options.overview.show_all = args.Has("show-all");
  options.sampling = *sampling;
  options.limits = *limits;
  options.detect.seed = sampling->seed;
  options.detect.clustering = *clustering;
  options.detect.votes.orientation.method = *orientation;
  options.tessellation.relative_deflection = *deflection;
  const std::string& input = args.positional()[0];
  if (auto db = args.Get("db")) return LoadStoredPicture(*db, input, options);
  return LoadModelPicture(input, options);
}

// Reads -o as an alias of --output.
std::vector<char*> WithOutputAlias(int argc, char** argv, std::vector<std::string>& storage) {
  storage.assign(argv, argv + argc);
  for (std::string& a : storage)
    if (a == "-o") a = "--output";
  std::vector<char*> out;
  for (std::string& a : storage) out.push_back(a.data());
  out.push_back(nullptr);
  return out;
}

}  // namespace

absl::Status RunReport(int argc, char** argv) {
  Args args("isodex report",
            "isodex report (MODEL | PART_ID --db DB) -o REPORT.html [--similar [--top K]] "
            "[options]",
            "Writes one self-contained HTML file showing the tessellated model. It leads with\n"
            "the whole part's point group (\"C_s: one mirror plane\") and its generators, then\n"
            "draws the groups and symmetries covering most of the part, by coverage (mirror\n"
            "planes cut to the part's box, rotation axes, translation arrows), labels placed\n"
            "apart; the side table lists them and everything else, collapsed by type and\n"
            "drawn on demand; clicking a row highlights it in 3-D. The JavaScript it needs\n"
            "(three.js from Debian's libjs-three) is embedded: it opens without network.\n"
            "A MODEL file is detected here (as isodex detect); a PART_ID uses the detection\n"
            "stored by isodex index and re-reads its unchanged source file for the mesh.");
  args.Positional("MODEL|PART_ID", "model file (.step/.stp, .iges/.igs, .brep/.brp) or part id");
  AddInputOptions(args);
  AddSimilarOptions(args);
  std::vector<std::string> storage;
  std::vector<char*> av = WithOutputAlias(argc, argv, storage);
  if (std::optional<absl::Status> done = ParsePictureArgs(args, argc, av.data(), false))
    return *done;
  ISODEX_ASSIGN_OR_RETURN(const Picture picture, LoadFromArgs(args));
  ISODEX_ASSIGN_OR_RETURN(const WorkerLimits limits, GetWorkerLimits(args));
  ISODEX_ASSIGN_OR_RETURN(const nlohmann::json report, BuildReport(args, picture, limits));
  const std::string html = ReportHtml(report);
  const std::string out = *args.Get("output");
  ISODEX_RETURN_IF_ERROR(WriteText(out, html));
  std::cout << absl::StrFormat("%s: %zu faces, %d triangles, %zu symmetries, %zu groups -> %s "
                               "(%.2f MB)\n",
                               picture.name, picture.info.faces.size(),
                               picture.mesh.TriangleCount(), picture.detection.symmetries.size(),
                               picture.detection.groups.size(), out, html.size() / 1e6);
  return absl::OkStatus();
}

absl::Status RunExport(int argc, char** argv) {
  Args args("isodex export", "isodex export (MODEL | PART_ID --db DB) -o MODEL.glb [options]",
            "Writes binary glTF 2.0: the tessellated model, one primitive per face (its\n"
            "extras name the face), each face's material the colour of its patch (as in\n"
            "isodex report), and the isodex.detect/1 JSON with the face colouring in\n"
            "scenes[0].extras.isodex. Positions are mm; the root node scales to metres and\n"
            "turns Z-up into glTF's Y-up.");
  args.Positional("MODEL|PART_ID", "model file or part id");
  AddInputOptions(args);
  std::vector<std::string> storage;
  std::vector<char*> av = WithOutputAlias(argc, argv, storage);
  if (std::optional<absl::Status> done = ParsePictureArgs(args, argc, av.data(), false))
    return *done;
  ISODEX_ASSIGN_OR_RETURN(const Picture picture, LoadFromArgs(args));
  const std::string glb = WriteGlb(picture.info, picture.detection, picture.mesh, picture.scene);
  const std::string out = *args.Get("output");
  ISODEX_RETURN_IF_ERROR(WriteBytes(out, glb));
  std::cout << absl::StrFormat("%s: %zu faces, %d triangles, %zu colours -> %s (%.2f MB)\n",
                               picture.name, picture.info.faces.size(),
                               picture.mesh.TriangleCount(), picture.scene.declared_colors.size(),
                               out, glb.size() / 1e6);
  return absl::OkStatus();
}

namespace {

Args RenderArgs() {
  Args args("isodex render",
            "isodex render (MODEL | PART_ID --db DB | REPORT.html) -o VIEW.png [--width W] "
            "[--height H] [--no-legend] [--select N] [options]",
            "A PNG snapshot of the report's 3-D view (the report of MODEL or PART_ID, made\n"
            "as isodex report does, or an existing REPORT.html), taken by headless Chromium\n"
            "(Debian's chromium package; WebGL on SwiftShader, no GPU or display needed).");
  args.Positional("MODEL|PART_ID|REPORT.html", "model file, part id or a report from isodex report");
  AddInputOptions(args,
                  "give up on reading the model (in a worker process) and on the browser\n"
                  "                          after S seconds each");
  AddSimilarOptions(args);
  args.Option("width", "W", "picture width in pixels", "1200");
  args.Option("height", "H", "picture height in pixels", "900");
  args.Flag("no-legend", "leave out the overlay naming the model and its symmetries");
  args.Option("select", "N", "highlight symmetry N instead of the overview");
  args.Option("chromium", "PATH", "the browser binary", "$ISODEX_CHROMIUM, else chromium on PATH");
  return args;
}

// The browser's options, and the symmetry to highlight (-1: none). A usage
// error for a bad value; the error of FindChromium when there is no browser.
absl::StatusOr<std::pair<ChromiumOptions, int64_t>> GetRenderOptions(const Args& args) {
  absl::StatusOr<int64_t> width = args.GetInt("width", 1200, 16, 8192);
  absl::StatusOr<int64_t> height = args.GetInt("height", 900, 16, 8192);
  absl::StatusOr<int64_t> select = args.GetInt("select", -1, -1, INT32_MAX);
  absl::StatusOr<double> timeout = args.GetDouble("timeout", kDefaultModelTimeoutS, 1, 86400);
  ISODEX_RETURN_IF_ERROR(AsUsageError(
      FirstError({width.status(), height.status(), select.status(), timeout.status()})));
  ChromiumOptions browser;
  browser.width = static_cast<int>(*width);
  browser.height = static_cast<int>(*height);
  browser.timeout_s = *timeout;
  browser.binary = args.GetOr("chromium", "");
  ISODEX_RETURN_IF_ERROR(FindChromium(browser.binary).status());
  return std::make_pair(browser, *select);
}

// Writes the report of the input (a model or a stored part) beside the
// picture, for the browser to open; returns its path.
absl::StatusOr<std::string> WriteRenderPage(const Args& args) {
  ISODEX_ASSIGN_OR_RETURN(const Picture picture, LoadFromArgs(args));
  ISODEX_ASSIGN_OR_RETURN(const WorkerLimits limits, GetWorkerLimits(args));
  ISODEX_ASSIGN_OR_RETURN(const nlohmann::json report, BuildReport(args, picture, limits));
  const std::string page = *args.Get("output") + ".report.html";
  ISODEX_RETURN_IF_ERROR(WriteText(page, ReportHtml(report)));
  return page;
}

// An existing REPORT.html must hold a report.
absl::Status CheckReportPage(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat(path, ": cannot open the report"));
  std::ostringstream text;
  text << in.rdbuf();
  if (absl::StatusOr<nlohmann::json> j = ReportJsonFromHtml(text.str()); !j.ok())
    return absl::InvalidArgumentError(absl::StrCat(path, ": ", j.status().message()));
  return absl::OkStatus();
}

}  // namespace

absl::Status RunRender(int argc, char** argv) {
  Args args = RenderArgs();
  std::vector<std::string> storage;
  std::vector<char*> av = WithOutputAlias(argc, argv, storage);
  if (std::optional<absl::Status> done = ParsePictureArgs(args, argc, av.data(), true))
    return *done;
  ISODEX_ASSIGN_OR_RETURN(const auto options, GetRenderOptions(args));
  const auto& [browser, select] = options;

  const std::string& input = args.positional()[0];
  std::string page = input;
  std::string temp_page;
  if (!IsHtml(input) || args.Has("db")) {
    ISODEX_ASSIGN_OR_RETURN(temp_page, WriteRenderPage(args));
    page = temp_page;
  } else {
    ISODEX_RETURN_IF_ERROR(CheckReportPage(input));
  }
  std::string url = FileUrl(page) + "#render";
  if (!args.Has("no-legend")) url += "&legend";
  if (select >= 0) url += absl::StrCat("&select=", select);
  const absl::Status shot = ChromiumScreenshot(url, *args.Get("output"), browser);
  if (!temp_page.empty()) std::remove(temp_page.c_str());
  ISODEX_RETURN_IF_ERROR(shot);
  std::cout << absl::StrFormat("%s -> %s (%dx%d)\n", input, *args.Get("output"), browser.width,
                               browser.height);
  return absl::OkStatus();
}

}  // namespace isodex::cli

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
#include "indexer/sha256.h"
#include "storage/sqlite_store.h"
#include "tools/args.h"
#include "tools/chromium.h"
#include "tools/commands.h"
#include "tools/gltf_export.h"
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

// Parses and checks the common arguments; the exit code on help or error.
std::optional<int> ParsePictureArgs(Args& args, const std::string& command, int argc, char** argv,
                                    bool html_allowed) {
  if (absl::Status s = args.Parse(argc, argv, 1); !s.ok()) {
    PrintError(command, s);
    return kExitUsage;
  }
  if (args.help_requested()) {
    std::cout << args.Help();
    return kExitOk;
  }
  if (args.positional().size() != 1) {
    PrintError(command, absl::InvalidArgumentError(
                            html_allowed ? "expects exactly one MODEL, PART_ID or REPORT.html"
                                         : "expects exactly one MODEL or PART_ID"));
    return kExitUsage;
  }
  if (args.Has("similar") && !args.Has("db")) {
    PrintError(command,
               absl::InvalidArgumentError("--similar needs a stored part: PART_ID --db FILE"));
    return kExitUsage;
  }
  if (!args.Get("output") || args.Get("output")->empty()) {
    PrintError(command, absl::InvalidArgumentError("-o/--output FILE is required"));
    return kExitUsage;
  }
  return std::nullopt;
}

void AddInputOptions(Args& args) {
  args.Option("output", "FILE", "the file to write (also -o FILE)");
  args.Option("db", "FILE", "read PART_ID's stored detection from this database");
  args.Option("deflection", "REL", "mesh chordal deflection relative to the model's diagonal",
              "0.002");
  args.Option("clustering", "METHOD", "as isodex detect (model files only)", "spectral");
  AddOrientationOption(args);
  AddSamplingOptions(args);
}

// Everything after the options: the input, its detection, mesh and scene.
absl::StatusOr<Picture> LoadFromArgs(const Args& args, bool* usage_error) {
  *usage_error = false;
  PictureOptions options;
  absl::StatusOr<SamplingOptions> sampling = GetSamplingOptions(args);
  absl::StatusOr<double> deflection = args.GetDouble("deflection", 0.002, 1e-5, 0.2);
  absl::StatusOr<ClusteringMethod> clustering =
      ParseClustering(args.GetOr("clustering", "spectral"));
  absl::StatusOr<OrientationMethod> orientation =
      ParseOrientation(args.GetOr("orientation", "combined"));
  for (const absl::Status& s :
       {sampling.status(), deflection.status(), clustering.status(), orientation.status()})
    if (!s.ok()) {
      *usage_error = true;
      return s;
    }
  options.sampling = *sampling;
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

int RunReport(int argc, char** argv) {
  Args args("isodex report",
            "isodex report (MODEL | PART_ID --db FILE) -o REPORT.html [--similar [--top K]] "
            "[options]",
            "Writes one self-contained HTML file showing the tessellated model with each\n"
            "symmetry's two patches in a pair of colours, mirror planes as translucent quads,\n"
            "rotation axes as lines labelled with their order and translations as arrows, and\n"
            "a side table of the symmetries and groups (class, parameters, coverage, RMS\n"
            "deviation); clicking a row highlights it in 3-D. The JavaScript it needs\n"
            "(three.js from Debian's libjs-three) is embedded: it opens without network.\n"
            "A MODEL file is detected here (as isodex detect); a PART_ID uses the detection\n"
            "stored by isodex index and re-reads its unchanged source file for the mesh.");
  args.Positional("MODEL|PART_ID", "model file (.step/.stp, .iges/.igs, .brep/.brp) or part id");
  AddInputOptions(args);
  AddSimilarOptions(args);
  std::vector<std::string> storage;
  std::vector<char*> av = WithOutputAlias(argc, argv, storage);
  if (auto code = ParsePictureArgs(args, "report", argc, av.data(), false)) return *code;
  bool usage = false;
  absl::StatusOr<Picture> picture = LoadFromArgs(args, &usage);
  if (!picture.ok()) {
    PrintError("report", picture.status());
    return usage ? kExitUsage : kExitFailure;
  }
  absl::StatusOr<nlohmann::json> report = BuildReport(args, *picture, &usage);
  if (!report.ok()) {
    PrintError("report", report.status());
    return usage ? kExitUsage : kExitFailure;
  }
  const std::string html = ReportHtml(*report);
  const std::string out = *args.Get("output");
  if (absl::Status s = WriteText(out, html); !s.ok()) {
    PrintError("report", s);
    return kExitFailure;
  }
  std::cout << absl::StrFormat("%s: %zu faces, %d triangles, %zu symmetries, %zu groups -> %s "
                               "(%.2f MB)\n",
                               picture->name, picture->info.faces.size(),
                               picture->mesh.TriangleCount(), picture->detection.symmetries.size(),
                               picture->detection.groups.size(), out, html.size() / 1e6);
  return kExitOk;
}

int RunExport(int argc, char** argv) {
  Args args("isodex export", "isodex export (MODEL | PART_ID --db FILE) -o MODEL.glb [options]",
            "Writes binary glTF 2.0: the tessellated model, one primitive per face (its\n"
            "extras name the face), each face's material the colour of its patch (as in\n"
            "isodex report), and the isodex.detect/1 JSON with the face colouring in\n"
            "scenes[0].extras.isodex. Positions are mm; the root node scales to metres and\n"
            "turns Z-up into glTF's Y-up.");
  args.Positional("MODEL|PART_ID", "model file or part id");
  AddInputOptions(args);
  std::vector<std::string> storage;
  std::vector<char*> av = WithOutputAlias(argc, argv, storage);
  if (auto code = ParsePictureArgs(args, "export", argc, av.data(), false)) return *code;
  bool usage = false;
  absl::StatusOr<Picture> picture = LoadFromArgs(args, &usage);
  if (!picture.ok()) {
    PrintError("export", picture.status());
    return usage ? kExitUsage : kExitFailure;
  }
  const std::string glb =
      WriteGlb(picture->info, picture->detection, picture->mesh, picture->scene);
  const std::string out = *args.Get("output");
  if (absl::Status s = WriteBytes(out, glb); !s.ok()) {
    PrintError("export", s);
    return kExitFailure;
  }
  std::cout << absl::StrFormat("%s: %zu faces, %d triangles, %zu colours -> %s (%.2f MB)\n",
                               picture->name, picture->info.faces.size(),
                               picture->mesh.TriangleCount(), picture->scene.declared_colors.size(),
                               out, glb.size() / 1e6);
  return kExitOk;
}

int RunRender(int argc, char** argv) {
  Args args("isodex render",
            "isodex render (MODEL | PART_ID --db FILE | REPORT.html) -o VIEW.png [--width W] "
            "[--height H] [--no-legend] [--select N] [options]",
            "A PNG snapshot of the report's 3-D view (the report of MODEL or PART_ID, made\n"
            "as isodex report does, or an existing REPORT.html), taken by headless Chromium\n"
            "(Debian's chromium package; WebGL on SwiftShader, no GPU or display needed).");
  args.Positional("MODEL|PART_ID|REPORT.html", "model file, part id or a report from isodex report");
  AddInputOptions(args);
  AddSimilarOptions(args);
  args.Option("width", "W", "picture width in pixels", "1200");
  args.Option("height", "H", "picture height in pixels", "900");
  args.Flag("no-legend", "leave out the overlay naming the model and its symmetries");
  args.Option("select", "N", "highlight symmetry N instead of the overview");
  args.Option("chromium", "PATH", "the browser binary", "$ISODEX_CHROMIUM, else chromium on PATH");
  args.Option("timeout", "S", "give up on the browser after S seconds", "120");
  std::vector<std::string> storage;
  std::vector<char*> av = WithOutputAlias(argc, argv, storage);
  if (auto code = ParsePictureArgs(args, "render", argc, av.data(), true)) return *code;
  ChromiumOptions browser;
  absl::StatusOr<int64_t> width = args.GetInt("width", 1200, 16, 8192);
  absl::StatusOr<int64_t> height = args.GetInt("height", 900, 16, 8192);
  absl::StatusOr<int64_t> select = args.GetInt("select", -1, -1, INT32_MAX);
  absl::StatusOr<double> timeout = args.GetDouble("timeout", 120, 1, 3600);
  for (const absl::Status& s : {width.status(), height.status(), select.status(), timeout.status()})
    if (!s.ok()) {
      PrintError("render", s);
      return kExitUsage;
    }
  browser.width = static_cast<int>(*width);
  browser.height = static_cast<int>(*height);
  browser.timeout_s = *timeout;
  browser.binary = args.GetOr("chromium", "");
  if (absl::StatusOr<std::string> found = FindChromium(browser.binary); !found.ok()) {
    PrintError("render", found.status());
    return kExitFailure;
  }

  const std::string& input = args.positional()[0];
  std::string page = input;
  std::string temp_page;
  if (!IsHtml(input) || args.Has("db")) {
    bool usage = false;
    absl::StatusOr<Picture> picture = LoadFromArgs(args, &usage);
    if (!picture.ok()) {
      PrintError("render", picture.status());
      return usage ? kExitUsage : kExitFailure;
    }
    absl::StatusOr<nlohmann::json> report = BuildReport(args, *picture, &usage);
    if (!report.ok()) {
      PrintError("render", report.status());
      return usage ? kExitUsage : kExitFailure;
    }
    temp_page = *args.Get("output") + ".report.html";
    if (absl::Status s = WriteText(temp_page, ReportHtml(*report)); !s.ok()) {
      PrintError("render", s);
      return kExitFailure;
    }
    page = temp_page;
  } else {
    std::ifstream in(input, std::ios::binary);
    if (!in) {
      PrintError("render", absl::NotFoundError(absl::StrCat(input, ": cannot open the report")));
      return kExitFailure;
    }
    std::ostringstream text;
    text << in.rdbuf();
    if (absl::StatusOr<nlohmann::json> j = ReportJsonFromHtml(text.str()); !j.ok()) {
      PrintError("render", absl::InvalidArgumentError(absl::StrCat(input, ": ", j.status().message())));
      return kExitFailure;
    }
  }
  std::string url = FileUrl(page) + "#render";
  if (!args.Has("no-legend")) url += "&legend";
  if (*select >= 0) url += absl::StrCat("&select=", *select);
  const absl::Status shot = ChromiumScreenshot(url, *args.Get("output"), browser);
  if (!temp_page.empty()) std::remove(temp_page.c_str());
  if (!shot.ok()) {
    PrintError("render", shot);
    return kExitFailure;
  }
  std::cout << absl::StrFormat("%s -> %s (%dx%d)\n", input, *args.Get("output"), browser.width,
                               browser.height);
  return kExitOk;
}

}  // namespace isodex::cli

#include "tools/report_html.h"

#include "absl/strings/str_cat.h"
#include "absl/strings/str_replace.h"
#include "tools/detection_json.h"
#include "tools/embedded_js.h"
#include "tools/model_input.h"

namespace isodex::cli {
namespace {

// Installed before any other script: errors and console.error calls are
// written into the page, where a headless browser's DOM dump shows them.
constexpr char kErrorCapture[] = R"js(
(function () {
  function record(text) {
    var pre = document.getElementById('isodex-errors');
    if (!pre) { window.__isodexPending = (window.__isodexPending || []).concat([text]); return; }
    pre.textContent += text + '\n';
    pre.hidden = false;
  }
  window.__isodexRecord = record;
  window.addEventListener('error', function (e) {
    record('error: ' + (e.message || e.type) + (e.filename ? ' (' + e.filename + ':' + e.lineno + ')' : ''));
  });
  window.addEventListener('unhandledrejection', function (e) { record('unhandled rejection: ' + e.reason); });
  var original = console.error;
  console.error = function () {
    record('console.error: ' + Array.prototype.join.call(arguments, ' '));
    return original.apply(console, arguments);
  };
})();
)js";

constexpr char kStyle[] = R"css(
html, body { margin: 0; height: 100%; font: 13px/1.35 sans-serif; color: #222; }
body { display: flex; }
#view { position: relative; flex: 1 1 auto; min-width: 0; height: 100%; }
#canvas { display: block; width: 100%; height: 100%; }
#side { flex: 0 0 46%; max-width: 760px; height: 100%; overflow: auto; padding: 0 12px;
        box-sizing: border-box; border-left: 1px solid #ccc; background: #fafafa; }
h1 { font-size: 16px; margin: 12px 0 2px; word-break: break-all; }
h2 { font-size: 14px; margin: 14px 0 4px; }
table { border-collapse: collapse; width: 100%; }
th, td { text-align: left; padding: 2px 4px; border-bottom: 1px solid #e2e2e2; vertical-align: top; }
th { background: #eee; position: sticky; top: 0; }
tbody tr { cursor: pointer; }
tbody tr:hover { background: #eef4ff; }
tbody tr.selected { background: #ffe9a8; }
td.num { text-align: right; white-space: nowrap; }
td.params, td.faces { font-size: 11px; word-break: break-all; }
.swatch { display: inline-block; width: 12px; height: 12px; margin-right: 2px;
          border: 1px solid #555; vertical-align: middle; }
.hint, .none { color: #666; }
#legend { display: none; position: absolute; left: 8px; top: 8px; padding: 6px 8px; z-index: 3;
          max-width: 40%; box-sizing: border-box; background: rgba(255,255,255,0.9);
          border: 1px solid #ccc; font-size: 13px; }
#legend div { white-space: nowrap; overflow: hidden; text-overflow: ellipsis; }
#legend .title { font-weight: bold; margin-bottom: 2px; }
#legend .lead { margin-bottom: 2px; white-space: normal; }
#labels, #leaders { position: absolute; left: 0; top: 0; pointer-events: none; }
#labels { right: 0; bottom: 0; overflow: hidden; z-index: 2; }
#leaders { z-index: 1; }
#leaders line { stroke-width: 1.2; }
.label { position: absolute; padding: 1px 4px; font: bold 13px/1.25 sans-serif; white-space: nowrap;
         background: rgba(255,255,255,0.88); border: 1px solid; border-radius: 3px; }
.label.strong { font-size: 15px; }
.label.caption { border: none; color: #202020; text-align: center; overflow: hidden;
                 text-overflow: ellipsis; box-sizing: border-box; padding: 2px 4px; }
.label.caption.mirrored { color: #b00000; }
#lead { padding: 4px 6px; border: 1px solid #ddd; background: #fff; }
#lead.clickable { cursor: pointer; }
#lead.selected { background: #ffe9a8; }
.lead-title { font-size: 14px; }
details.collapsed { margin: 2px 0; }
details.collapsed summary { cursor: pointer; }
details > table { margin: 2px 0 6px 16px; width: calc(100% - 16px); }
.draw-all { display: block; margin: 2px 0 4px; }
body.render #side { display: none; }
body.legend #legend { display: block; }
#isodex-errors { position: absolute; bottom: 0; left: 0; margin: 0; color: #b00; background: #fff; }
)css";

}  // namespace

nlohmann::json ReportPartJson(const std::string& name, const ModelInfo& info,
                              const Detection& detection, const ModelMesh& mesh,
                              const ReportScene& scene) {
  nlohmann::json detect = DetectionJson(info, detection, /*with_timings=*/true);
  const Vec3 center = info.bbox.IsEmpty() ? info.centroid : info.bbox.Center();
  return {{"name", name},
          {"model", detect["model"]},
          {"detection", detect},
          {"mesh", MeshJson(mesh)},
          {"scene", SceneJson(scene)},
          {"view",
           {{"center", Vec3Json(center)},
            {"radius", 0.5 * info.diagonal},
            {"box", BoxJson(info.bbox)}}}};
}

nlohmann::json ReportJson(const std::string& title, nlohmann::json parts) {
  return {{"schema", "isodex.report/1"},
          {"title", title},
          {"parts", std::move(parts)},
          {"similar", nullptr}};
}

namespace {

std::string EscapeHtml(const std::string& s) {
  return absl::StrReplaceAll(s, {{"&", "&amp;"}, {"<", "&lt;"}, {">", "&gt;"}, {"\"", "&quot;"}});
}

constexpr char kDataOpen[] = "<script type=\"application/json\" id=\"isodex-data\">";

}  // namespace

std::string ReportHtml(const nlohmann::json& report) {
  // JSON inside <script>: "</" must not appear (it could close the
  // element); "<\/" is the same JSON string.
  const std::string data = absl::StrReplaceAll(
      report.dump(-1, ' ', /*ensure_ascii=*/false, nlohmann::json::error_handler_t::replace),
      {{"</", "<\\/"}, {"<!--", "<\\u0021--"}});
  const std::string title = EscapeHtml(report.value("title", std::string("isodex report")));
  std::string html;
  html.reserve(data.size() + ThreeJs().size() + OrbitControlsJs().size() + 32768);
  absl::StrAppend(&html, "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n",
                  "<title>", title, "</title>\n",
                  "<meta name=\"generator\" content=\"isodex report\">\n",
                  "<script>", kErrorCapture, "</script>\n<style>", kStyle, "</style>\n",
                  "</head>\n<body data-state=\"loading\">\n");
  absl::StrAppend(
      &html,
      "<div id=\"view\"><canvas id=\"canvas\"></canvas><svg id=\"leaders\"></svg>"
      "<div id=\"labels\"></div><div id=\"legend\"></div>",
      "<pre id=\"isodex-errors\" hidden></pre></div>\n",
      "<aside id=\"side\">\n<h1 id=\"model-name\"></h1>\n<div id=\"model-info\" class=\"hint\"></div>\n",
      "<p class=\"hint\">Drag to orbit, wheel to zoom, right-drag to pan. Click a row to "
      "highlight it; click it again for the overview.</p>\n",
      "<section id=\"similar-section\" hidden><h2>Similar parts</h2>\n<table><thead><tr>"
      "<th>rank</th><th>part</th><th>score</th><th>mirror</th><th>matched</th></tr></thead>"
      "<tbody id=\"matches\"></tbody></table></section>\n",
      "<h2>Whole part</h2>\n<div id=\"lead\"></div>\n",
      "<h2 id=\"shown-title\">Drawn</h2>\n<table><thead><tr><th>#</th><th>colour</th><th>what</th>"
      "<th>coverage</th></tr></thead><tbody id=\"shown\"></tbody></table>\n",
      "<h2>Also found, by type</h2>\n<div id=\"collapsed\"></div>\n",
      "<details><summary id=\"all-symmetries-title\">All symmetries</summary>\n<table><thead><tr>"
      "<th>id</th><th>colours</th><th>class</th><th>parameters</th><th>faces</th><th>coverage</th>"
      "<th>RMS mm</th></tr></thead><tbody id=\"symmetries\"></tbody></table></details>\n",
      "<details><summary id=\"all-groups-title\">All groups</summary>\n<table><thead><tr>"
      "<th>id</th><th>type</th><th>parameters</th><th>members</th><th>coverage</th></tr></thead>"
      "<tbody id=\"groups\"></tbody></table></details>\n",
      "</aside>\n");
  absl::StrAppend(&html, kDataOpen, data, "</script>\n");
  absl::StrAppend(&html, "<!-- three.js r111 (MIT licence, Copyright 2010-2019 three.js "
                         "authors), from Debian libjs-three: ",
                  EscapeHtml(std::string(ThreeJsSource())), " -->\n<script>");
  html.append(ThreeJs());
  html.append("</script>\n<script>");
  html.append(OrbitControlsJs());
  html.append("</script>\n<script>");
  html.append(ReportLabelsJs());
  html.append("</script>\n<script>");
  html.append(ReportAppJs());
  html.append("</script>\n</body>\n</html>\n");
  return html;
}

absl::StatusOr<nlohmann::json> ReportJsonFromHtml(const std::string& html) {
  const size_t start = html.find(kDataOpen);
  if (start == std::string::npos)
    return absl::InvalidArgumentError("not an isodex report (no isodex-data element)");
  const size_t begin = start + sizeof(kDataOpen) - 1;
  const size_t end = html.find("</script>", begin);
  if (end == std::string::npos) return absl::InvalidArgumentError("truncated isodex report");
  nlohmann::json j = nlohmann::json::parse(html.substr(begin, end - begin), nullptr,
                                           /*allow_exceptions=*/false);
  if (j.is_discarded() || j.value("schema", "") != "isodex.report/1")
    return absl::InvalidArgumentError("the report's isodex-data is not isodex.report/1 JSON");
  return j;
}

}  // namespace isodex::cli

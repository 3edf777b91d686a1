// The self-contained HTML report (isodex report): the isodex.report/1 JSON
// of one or more parts plus the viewer script and the three.js it needs,
// all in one file that opens without network access.
#ifndef ISODEX_TOOLS_REPORT_HTML_H_
#define ISODEX_TOOLS_REPORT_HTML_H_

#include <nlohmann/json.hpp>
#include <string>

#include "absl/status/statusor.h"
#include "core/detection.h"
#include "core/model_info.h"
#include "core/occt/tessellation.h"
#include "tools/report_scene.h"

namespace isodex::cli {

// One part of a report: {"name", "model", "detection" (isodex.detect/1),
// "mesh" (MeshJson), "scene" (SceneJson), "view": {"center", "radius",
// "box"} (the box, its centre and half its diagonal, mm)}. --similar adds
// to a match "caption", "mirrored" and "pose" (a column-major 4x4 placing
// it in the query's frame) with "view" in that frame.
nlohmann::json ReportPartJson(const std::string& name, const ModelInfo& info,
                              const Detection& detection, const ModelMesh& mesh,
                              const ReportScene& scene);

// {"schema": "isodex.report/1", "title", "parts": [...], "similar": null}.
nlohmann::json ReportJson(const std::string& title, nlohmann::json parts);

// The HTML page for `report` (ReportJson). The viewer records JavaScript
// errors in <pre id="isodex-errors"> and sets data-state="rendered" on
// <body> once the 3-D view is drawn (what the browser test reads).
std::string ReportHtml(const nlohmann::json& report);

// The isodex.report/1 JSON embedded in a report page; InvalidArgument when
// the page has none.
absl::StatusOr<nlohmann::json> ReportJsonFromHtml(const std::string& html);

}  // namespace isodex::cli

#endif  // ISODEX_TOOLS_REPORT_HTML_H_

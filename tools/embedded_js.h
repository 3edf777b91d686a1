// The JavaScript libraries the HTML report embeds, taken from Debian's
// libjs-three at build time (three.js r111, MIT licence, and its
// OrbitControls example): the files' bytes are assembled into the binary
// (.incbin), so a report never needs the network or /usr/share at view time.
#ifndef ISODEX_TOOLS_EMBEDDED_JS_H_
#define ISODEX_TOOLS_EMBEDDED_JS_H_

#include <string_view>

namespace isodex::cli {

std::string_view ThreeJs();          // three.min.js
std::string_view OrbitControlsJs();  // examples/js/controls/OrbitControls.js
std::string_view ThreeJsSource();    // the file the bytes came from
std::string_view ReportAppJs();      // tools/report_app.js, the report's viewer
std::string_view ReportLabelsJs();   // tools/report_labels.js, its label placement

}  // namespace isodex::cli

#endif  // ISODEX_TOOLS_EMBEDDED_JS_H_

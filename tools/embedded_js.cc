#include "tools/embedded_js.h"

// ISODEX_THREE_JS, ISODEX_ORBIT_CONTROLS_JS, ISODEX_REPORT_APP_JS and
// ISODEX_REPORT_LABELS_JS are absolute paths set by tools/CMakeLists.txt
// (libjs-three's files found in /usr/share/javascript/three, and
// tools/report_app.js, tools/report_labels.js).
#define ISODEX_INCBIN(name, path)                      \
  asm(".section .rodata\n"                              \
      ".balign 16\n"                                    \
      ".global " #name "_begin\n" #name "_begin:\n"     \
      ".incbin \"" path "\"\n"                          \
      ".global " #name "_end\n" #name "_end:\n"         \
      ".byte 0\n"                                       \
      ".previous\n")

ISODEX_INCBIN(isodex_three_js, ISODEX_THREE_JS);
ISODEX_INCBIN(isodex_orbit_js, ISODEX_ORBIT_CONTROLS_JS);
ISODEX_INCBIN(isodex_app_js, ISODEX_REPORT_APP_JS);
ISODEX_INCBIN(isodex_labels_js, ISODEX_REPORT_LABELS_JS);

extern "C" const char isodex_three_js_begin[], isodex_three_js_end[];
extern "C" const char isodex_orbit_js_begin[], isodex_orbit_js_end[];
extern "C" const char isodex_app_js_begin[], isodex_app_js_end[];
extern "C" const char isodex_labels_js_begin[], isodex_labels_js_end[];

namespace isodex::cli {

std::string_view ThreeJs() {
  return std::string_view(isodex_three_js_begin, isodex_three_js_end - isodex_three_js_begin);
}
std::string_view OrbitControlsJs() {
  return std::string_view(isodex_orbit_js_begin, isodex_orbit_js_end - isodex_orbit_js_begin);
}
std::string_view ThreeJsSource() { return ISODEX_THREE_JS; }
std::string_view ReportAppJs() {
  return std::string_view(isodex_app_js_begin, isodex_app_js_end - isodex_app_js_begin);
}

std::string_view ReportLabelsJs() {
  return std::string_view(isodex_labels_js_begin, isodex_labels_js_end - isodex_labels_js_begin);
}

}  // namespace isodex::cli

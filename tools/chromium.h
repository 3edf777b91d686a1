// Headless Chromium (Debian's chromium package) for isodex render and the
// browser test: a screenshot of a page, or the page's DOM after its
// scripts ran. WebGL runs on SwiftShader (software), so no GPU or display
// is needed. Each run has its own temporary profile and a wall-clock
// limit; the browser's whole process group is killed past it.
#ifndef ISODEX_TOOLS_CHROMIUM_H_
#define ISODEX_TOOLS_CHROMIUM_H_

#include <string>

#include "absl/status/statusor.h"

namespace isodex::cli {

struct ChromiumOptions {
  std::string binary;  // empty: $ISODEX_CHROMIUM, else chromium, chromium-browser on PATH
  int width = 1200, height = 900;
  double timeout_s = 120.0;
};

// The browser to run: NotFound (saying which package to install) when
// there is none.
absl::StatusOr<std::string> FindChromium(const std::string& requested);

// Saves a PNG screenshot of `url` (file://...) to `png_path`.
absl::Status ChromiumScreenshot(const std::string& url, const std::string& png_path,
                                const ChromiumOptions& options);

// The serialised DOM of `url` after its load event (--dump-dom).
absl::StatusOr<std::string> ChromiumDumpDom(const std::string& url,
                                            const ChromiumOptions& options);

// "file://" + the absolute path (percent-encoding what a URL needs).
std::string FileUrl(const std::string& path);

}  // namespace isodex::cli

#endif  // ISODEX_TOOLS_CHROMIUM_H_

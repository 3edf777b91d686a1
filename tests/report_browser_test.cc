// A real browser opens a generated report: headless Chromium (Debian's
// chromium, WebGL on SwiftShader) loads the HTML of the demo's mirror pair
// with no JavaScript error recorded in the page, and `isodex render`'s
// screenshot of the 3-D view is not blank and shows every patch colour the
// report declares (and not a colour it does not use).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "tests/util/png_reader.h"
#include "tests/util/files.h"
#include "tests/util/report_fixtures.h"
#include "tools/chromium.h"
#include "tools/commands.h"
#include "tools/report_html.h"

namespace isodex {
namespace {

namespace fs = std::filesystem;

struct Color {
  int r, g, b;
};
Color ParseHex(const std::string& hex) {
  return {std::stoi(hex.substr(1, 2), nullptr, 16), std::stoi(hex.substr(3, 2), nullptr, 16),
          std::stoi(hex.substr(5, 2), nullptr, 16)};
}

// Pixels showing colour `c` under the report's lighting (ambient plus a
// head light: the colour scaled by 0.45..1), within a few levels.
int CountShaded(const testing::Image& image, Color c) {
  const double cc = c.r * c.r + c.g * c.g + c.b * c.b;
  int n = 0;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      const uint8_t* p = image.Pixel(x, y);
      const double s = (p[0] * c.r + p[1] * c.g + p[2] * c.b) / cc;
      if (s < 0.4 || s > 1.03) continue;
      const double dr = p[0] - s * c.r, dg = p[1] - s * c.g, db = p[2] - s * c.b;
      if (std::abs(dr) <= 6 && std::abs(dg) <= 6 && std::abs(db) <= 6) ++n;
    }
  return n;
}

class ReportBrowserTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::MakeTempDir("browser");
    ASSERT_FALSE(dir_.empty());
    const std::string model = testing::WriteShape(testing::MirrorPair(), dir_ + "/pair.brep");
    absl::StatusOr<cli::Picture> p = cli::LoadModelPicture(model, testing::FastOptions());
    ASSERT_TRUE(p.ok()) << p.status();
    ASSERT_GE(p->detection.symmetries.size(), 1u);
    html_ = dir_ + "/report.html";
    std::ofstream(html_) << cli::ReportHtml(cli::PictureReport(*p));
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string dir_, html_;
};

TEST_F(ReportBrowserTest, OpensWithoutErrorsAndShowsThePatchColours) {
  ASSERT_TRUE(cli::FindChromium("").ok()) << cli::FindChromium("").status();
  cli::ChromiumOptions browser;
  browser.width = 900;
  browser.height = 700;
  // 1. The page's scripts ran to the end, recording no error.
  absl::StatusOr<std::string> dom = cli::ChromiumDumpDom(cli::FileUrl(html_) + "#render", browser);
  ASSERT_TRUE(dom.ok()) << dom.status();
  EXPECT_TRUE(absl::StrContains(*dom, "data-state=\"rendered\"")) << dom->substr(0, 2000);
  std::smatch errors;
  ASSERT_TRUE(std::regex_search(*dom, errors,
                                std::regex("<pre id=\"isodex-errors\"[^>]*>([^<]*)</pre>")));
  EXPECT_EQ(errors[1].str(), "") << "JavaScript errors in the report";
  // The side table lists the symmetries (normal mode).
  absl::StatusOr<std::string> full = cli::ChromiumDumpDom(cli::FileUrl(html_), browser);
  ASSERT_TRUE(full.ok()) << full.status();
  EXPECT_TRUE(absl::StrContains(*full, "data-symmetry=\"0\""));
  EXPECT_TRUE(absl::StrContains(*full, "reflection"));

  // 2. isodex render: a screenshot of the bare 3-D view.
  const std::string png = dir_ + "/view.png";
  std::vector<std::string> args = {"render", html_, "-o", png, "--width", "900",
                                   "--height", "700", "--no-legend"};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  const absl::Status rendered = cli::RunRender(static_cast<int>(argv.size()), argv.data());
  ASSERT_TRUE(rendered.ok()) << rendered;
  absl::StatusOr<testing::Image> image = testing::ReadPng(png);
  ASSERT_TRUE(image.ok()) << image.status();
  EXPECT_EQ(image->width, 900);
  EXPECT_EQ(image->height, 700);
  int drawn = 0;
  for (size_t i = 0; i + 2 < image->rgb.size(); i += 3)
    if (image->rgb[i] < 245 || image->rgb[i + 1] < 245 || image->rgb[i + 2] < 245) ++drawn;
  const int total = image->width * image->height;
  EXPECT_GT(drawn, total / 20) << "the view is (nearly) blank";

  absl::StatusOr<nlohmann::json> report = cli::ReportJsonFromHtml(testing::ReadAll(html_));
  ASSERT_TRUE(report.ok()) << report.status();
  const nlohmann::json declared = (*report)["parts"][0]["scene"]["declared_colors"];
  ASSERT_EQ(declared.size(), 2u);  // face 0 and face 1 in the pair's two colours
  for (const auto& hex : declared) {
    const int n = CountShaded(*image, ParseHex(hex.get<std::string>()));
    std::cout << hex.get<std::string>() << ": " << n << " pixels\n";
    EXPECT_GT(n, total / 200) << "declared colour " << hex << " not in the picture";
  }
  // A colour of the palette the overview does not use is absent.
  const Color unused = ParseHex("#2ca02c");  // green, symmetry 2's colour
  for (const auto& hex : declared) ASSERT_NE(hex.get<std::string>(), "#2ca02c");
  EXPECT_LT(CountShaded(*image, unused), total / 2000);
}

TEST_F(ReportBrowserTest, RenderRejectsAFileThatIsNotAReport) {
  const std::string fake = dir_ + "/fake.html";
  std::ofstream(fake) << "<html><body>hello</body></html>";
  std::vector<std::string> args = {"render", fake, "-o", dir_ + "/x.png"};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  EXPECT_EQ(cli::ExitCode(cli::RunRender(static_cast<int>(argv.size()), argv.data())),
            cli::kExitFailure);
  EXPECT_FALSE(fs::exists(dir_ + "/x.png"));
}

}  // namespace
}  // namespace isodex

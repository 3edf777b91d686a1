// A real browser opens reports: headless Chromium (Debian's chromium,
// WebGL on SwiftShader) loads the HTML of the demo's mirror pair with no
// JavaScript error recorded in the page, and `isodex render`'s screenshot
// of the 3-D view is not blank and shows every patch colour the report
// declares (and not a colour it does not use). On real models (OCCT
// samples, corpus models when present; issue 19): the whole part's point
// group is in the page text, no two label boxes overlap (their screen
// rectangles, as the page measured them), at most 8 items covering >= 10%
// are drawn and only their planes, and no error is recorded; with
// --similar on moved, mirrored and re-exported copies of a real part, each
// part is framed in its own cell, the captions do not overlap, and matched
// faces have the colours of their query faces.
#include <gtest/gtest.h>

#include <array>
#include <filesystem>
#include <functional>
#include <fstream>
#include <regex>
#include <sstream>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_replace.h"
#include "absl/strings/str_split.h"
#include "core/occt/brep_model.h"
#include "core/occt/tessellation.h"
#include "eval/models/copies_truth.h"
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

// --- real models ---

struct Rect {
  double x = 0, y = 0, w = 0, h = 0;
  std::string what;
};

// "x y w h" -> Rect.
std::optional<Rect> ParseRect(const std::string& text, const std::string& what) {
  std::vector<std::string> f = absl::StrSplit(text, ' ', absl::SkipEmpty());
  Rect r;
  r.what = what;
  if (f.size() != 4 || !absl::SimpleAtod(f[0], &r.x) || !absl::SimpleAtod(f[1], &r.y) ||
      !absl::SimpleAtod(f[2], &r.w) || !absl::SimpleAtod(f[3], &r.h))
    return std::nullopt;
  return r;
}

bool Overlap(const Rect& a, const Rect& b) {
  const double w = std::min(a.x + a.w, b.x + b.w) - std::max(a.x, b.x);
  const double h = std::min(a.y + a.h, b.y + b.h) - std::max(a.y, b.y);
  return w > 0.5 && h > 0.5;
}

std::string Attribute(const std::string& tag, const std::string& name) {
  std::smatch m;
  if (std::regex_search(tag, m, std::regex(" " + name + "=\"([^\"]*)\""))) return m[1].str();
  return "";
}

struct Label {
  std::string text;
  std::optional<Rect> rect;  // none: dropped
  bool caption = false;
};

// The page's labels (<div class="label ...">text</div>) with their rects.
std::vector<Label> Labels(const std::string& dom) {
  std::vector<Label> out;
  const std::string open = "<div class=\"label";
  for (size_t at = dom.find(open); at != std::string::npos; at = dom.find(open, at + 1)) {
    const size_t tag_end = dom.find('>', at);
    const size_t close = dom.find("</div>", tag_end);
    if (tag_end == std::string::npos || close == std::string::npos) break;
    const std::string tag = " " + dom.substr(at + 5, tag_end - at - 5);
    Label l;
    l.text = dom.substr(tag_end + 1, close - tag_end - 1);
    l.caption = absl::StrContains(Attribute(tag, "class"), "caption");
    if (Attribute(tag, "data-dropped").empty()) l.rect = ParseRect(Attribute(tag, "data-rect"), l.text);
    out.push_back(l);
  }
  return out;
}

// The opening tag of the element with id `id` (or of <body>).
std::string OpeningTag(const std::string& dom, const std::string& id) {
  const size_t at = id == "body" ? dom.find("<body") : dom.find(" id=\"" + id + "\"");
  if (at == std::string::npos) return "";
  const size_t start = dom.rfind('<', at);
  const size_t end = dom.find('>', at);
  return end == std::string::npos ? "" : dom.substr(start, end - start + 1);
}

// `dom` without the elements `tag` (their content too).
std::string WithoutElements(const std::string& dom, const std::string& tag) {
  std::string out;
  size_t from = 0;
  for (size_t at = dom.find("<" + tag, from); at != std::string::npos;
       at = dom.find("<" + tag, from)) {
    out += dom.substr(from, at - from);
    const size_t end = dom.find("</" + tag + ">", at);
    if (end == std::string::npos) return out;
    from = end + tag.size() + 3;
  }
  return out + dom.substr(from);
}

// The text of the page without its scripts (the report's data is JSON in
// a script element), styles and tags, entities decoded.
std::string PageText(const std::string& dom) {
  const std::string t = WithoutElements(WithoutElements(dom, "script"), "style");
  std::string text;
  bool in_tag = false;
  for (char c : t) {
    if (c == '<') in_tag = true;
    else if (c == '>') in_tag = false;
    else if (!in_tag) text.push_back(c);
  }
  return absl::StrReplaceAll(text, {{"&lt;", "<"}, {"&gt;", ">"}, {"&amp;", "&"}, {"&nbsp;", " "}});
}

std::string ErrorsIn(const std::string& dom) {
  std::smatch errors;
  if (!std::regex_search(dom, errors, std::regex("<pre id=\"isodex-errors\"[^>]*>([^<]*)</pre>")))
    return "no isodex-errors element";
  return errors[1].str();
}

// Real models: OCCT samples, and corpus models when the corpus is there.
std::vector<std::string> RealModels() {
  std::vector<std::string> models = {"/usr/share/opencascade/data/occ/bottle.brep",
                                     "/usr/share/opencascade/data/occ/Pump_Nut.brep"};
  const std::string corpus = ISODEX_SOURCE_DIR "/../shared/corpus";
  for (const char* name : {"ocpviewer-profile-4040.step", "pythonocc-io1-ug-214-flange.stp"})
    if (fs::exists(corpus + "/" + name)) models.push_back(corpus + "/" + name);
  return models;
}

// No two of `rects` overlap, and each lies in the view.
void ExpectApart(const std::vector<Rect>& rects, double width, double height) {
  for (size_t i = 0; i < rects.size(); ++i) {
    const Rect& a = rects[i];
    EXPECT_GE(a.x, -1) << a.what;
    EXPECT_GE(a.y, -1) << a.what;
    EXPECT_LE(a.x + a.w, width + 1) << a.what;
    EXPECT_LE(a.y + a.h, height + 1) << a.what;
    for (size_t j = i + 1; j < rects.size(); ++j)
      EXPECT_FALSE(Overlap(a, rects[j]))
          << "'" << a.what << "' (" << a.x << " " << a.y << " " << a.w << " " << a.h << ") and '"
          << rects[j].what << "' (" << rects[j].x << " " << rects[j].y << " " << rects[j].w << " "
          << rects[j].h << ")";
  }
}

class RealModelBrowserTest : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    ASSERT_TRUE(fs::exists(GetParam())) << GetParam();
    dir_ = testing::MakeTempDir("browser-real");
    absl::StatusOr<cli::Picture> p = cli::LoadModelPicture(GetParam(), testing::FastOptions());
    ASSERT_TRUE(p.ok()) << p.status();
    html_ = dir_ + "/report.html";
    report_ = cli::PictureReport(*p);
    std::ofstream(html_) << cli::ReportHtml(report_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string dir_, html_;
  nlohmann::json report_;
};

TEST_P(RealModelBrowserTest, LeadsWithThePointGroupAndKeepsLabelsApart) {
  cli::ChromiumOptions browser;
  browser.width = 900;
  browser.height = 560;
  absl::StatusOr<std::string> dom =
      cli::ChromiumDumpDom(cli::FileUrl(html_) + "#render&legend", browser);
  ASSERT_TRUE(dom.ok()) << dom.status();
  const std::string body = OpeningTag(*dom, "body");
  ASSERT_TRUE(absl::StrContains(body, "data-state=\"rendered\"")) << body;
  EXPECT_EQ(ErrorsIn(*dom), "") << "JavaScript errors in the report";

  // The whole part's point group, as detect computes it, in the page text.
  const nlohmann::json& part = report_["parts"][0];
  const std::string schoenflies = part["detection"]["part_symmetry"]["schoenflies"];
  const nlohmann::json& overview = part["scene"]["overview"];
  const std::string lead = schoenflies + ": " + overview["lead"]["words"].get<std::string>();
  std::cout << GetParam() << ": " << lead << "\n";
  EXPECT_TRUE(absl::StrContains(PageText(*dom), lead)) << lead;

  // No two label boxes (and the legend) overlap; the lead's labels are there.
  std::vector<Rect> rects;
  std::vector<std::string> texts;
  int dropped = 0;
  for (const Label& l : Labels(*dom)) {
    texts.push_back(l.text);
    if (l.rect) rects.push_back(*l.rect);
    else ++dropped;
  }
  const std::optional<Rect> legend = ParseRect(Attribute(OpeningTag(*dom, "legend"), "data-rect"), "legend");
  ASSERT_TRUE(legend.has_value());
  rects.push_back(*legend);
  std::cout << "  " << rects.size() - 1 << " labels placed, " << dropped << " dropped\n";
  ExpectApart(rects, browser.width, browser.height);
  for (const auto& e : overview["lead"]["elements"]) {
    const std::string label = e["label"];
    if (!label.empty()) {
      EXPECT_NE(std::find(texts.begin(), texts.end(), label), texts.end()) << label;
    }
  }

  // Drawn: the items isodex ranked as shown, at most 8, each covering >= 10%;
  // an item covering that much and not drawn has a reason; only the drawn
  // items' planes (and the lead's) are drawn.
  std::vector<std::string> drawn = absl::StrSplit(Attribute(body, "data-drawn"), ' ', absl::SkipEmpty());
  std::map<std::string, nlohmann::json> items;
  for (const auto& it : overview["items"]) items[it["key"].get<std::string>()] = it;
  std::vector<std::string> expected;
  for (const auto& k : overview["shown"]) expected.push_back(overview["items"][k.get<int>()]["key"]);
  EXPECT_EQ(drawn, expected);
  EXPECT_LE(drawn.size(), 8u);
  int planes = 0;
  for (const auto& e : overview["lead"]["elements"]) planes += e["kind"] == "plane";
  for (const std::string& key : drawn) {
    ASSERT_TRUE(items.count(key)) << key;
    EXPECT_GE(items[key]["coverage"].get<double>(), 0.10) << key;
    for (const auto& e : items[key]["elements"]) planes += e["kind"] == "plane";
  }
  for (const auto& [key, it] : items)
    if (it["coverage"].get<double>() >= 0.10 &&
        std::find(drawn.begin(), drawn.end(), key) == drawn.end()) {
      const std::string state = it["state"];
      EXPECT_TRUE(state == "in_lead" || state == "same_element" || state == "same_source" ||
                  (state == "beyond_limit" && drawn.size() == 8u))
          << key << " " << state;
    }
  EXPECT_EQ(Attribute(body, "data-planes"), std::to_string(planes));
}

INSTANTIATE_TEST_SUITE_P(OcctAndCorpus, RealModelBrowserTest, ::testing::ValuesIn(RealModels()),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                           std::string name = fs::path(info.param).stem().string();
                           for (char& c : name)
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return name;
                         });

// The side table of a real part: the point group first, the rest collapsed
// by type, every symmetry still in the full table; labels apart.
TEST(RealModelSideTableTest, ListsTheLeadThenTheRestCollapsedByType) {
  const std::string model = "/usr/share/opencascade/data/occ/bottle.brep";
  const std::string dir = testing::MakeTempDir("browser-side");
  absl::StatusOr<cli::Picture> p = cli::LoadModelPicture(model, testing::FastOptions());
  ASSERT_TRUE(p.ok()) << p.status();
  const nlohmann::json report = cli::PictureReport(*p);
  const std::string html = dir + "/report.html";
  std::ofstream(html) << cli::ReportHtml(report);
  cli::ChromiumOptions browser;
  browser.width = 1400;
  browser.height = 900;
  absl::StatusOr<std::string> dom = cli::ChromiumDumpDom(cli::FileUrl(html), browser);
  ASSERT_TRUE(dom.ok()) << dom.status();
  EXPECT_EQ(ErrorsIn(*dom), "");
  const std::string text = PageText(*dom);
  const nlohmann::json& overview = report["parts"][0]["scene"]["overview"];
  EXPECT_TRUE(absl::StrContains(text, overview["lead"]["schoenflies"].get<std::string>() + ": " +
                                          overview["lead"]["words"].get<std::string>()));
  ASSERT_FALSE(overview["collapsed"].empty());
  for (const auto& k : overview["collapsed"])
    EXPECT_TRUE(absl::StrContains(text, k["text"].get<std::string>() + " (" +
                                            k["detail"].get<std::string>() + ")"))
        << k["text"];
  EXPECT_TRUE(absl::StrContains(
      text, absl::StrCat("All symmetries (", p->detection.symmetries.size(), ")")));
  for (const Symmetry& s : p->detection.symmetries)
    EXPECT_TRUE(absl::StrContains(*dom, absl::StrCat("data-symmetry=\"", s.id, "\""))) << s.id;
  std::vector<Rect> rects;
  for (const Label& l : Labels(*dom))
    if (l.rect) rects.push_back(*l.rect);
  EXPECT_FALSE(rects.empty());
  ExpectApart(rects, browser.width, browser.height);

  // On demand (#show=all, as the "draw all of them" box): every item not
  // in the lead is drawn, and the labels stay apart (more of them dropped).
  absl::StatusOr<std::string> all = cli::ChromiumDumpDom(cli::FileUrl(html) + "#render&legend&show=all", browser);
  ASSERT_TRUE(all.ok()) << all.status();
  EXPECT_EQ(ErrorsIn(*all), "");
  size_t not_in_lead = 0;
  for (const auto& it : overview["items"]) not_in_lead += it["state"] != "in_lead";
  const std::vector<std::string> drawn =
      absl::StrSplit(Attribute(OpeningTag(*all, "body"), "data-drawn"), ' ', absl::SkipEmpty());
  EXPECT_EQ(drawn.size(), not_in_lead);
  rects.clear();
  int dropped = 0;
  for (const Label& l : Labels(*all)) {
    if (l.rect) rects.push_back(*l.rect);
    else ++dropped;
  }
  std::cout << "show=all: " << drawn.size() << " items drawn, " << rects.size() << " labels placed, "
            << dropped << " dropped\n";
  ExpectApart(rects, browser.width, browser.height);
  std::error_code ec;
  fs::remove_all(dir, ec);
}

// --- --similar on copies of a real part ---

std::vector<Vec3> FaceCentroidsOf(const std::string& path) {
  absl::StatusOr<BrepModel> model = BrepModel::Read(path);
  if (!model.ok()) return {};
  absl::StatusOr<ModelMesh> mesh = TessellateModel(*model, TessellationOptions{});
  if (!mesh.ok()) return {};
  return cli::FaceCentroids(*mesh, Vec3::Zero());
}

std::vector<Rect> Cells(const std::string& body) {
  std::vector<Rect> cells;
  for (absl::string_view c : absl::StrSplit(Attribute(body, "data-cells"), ';', absl::SkipEmpty()))
    if (std::optional<Rect> r = ParseRect(std::string(c), "cell")) cells.push_back(*r);
  return cells;
}

// The hue histogram (12 bins) of the coloured pixels in `r` (not grey:
// channel spread > 40), normalised; and the box of the pixels not white.
struct CellPixels {
  std::array<double, 12> hues{};
  int x0 = 1 << 30, y0 = 1 << 30, x1 = -1, y1 = -1;
};
CellPixels PixelsIn(const testing::Image& image, const Rect& r) {
  CellPixels out;
  double n = 0;
  for (int y = static_cast<int>(r.y); y < static_cast<int>(r.y + r.h) && y < image.height; ++y)
    for (int x = static_cast<int>(r.x); x < static_cast<int>(r.x + r.w) && x < image.width; ++x) {
      const uint8_t* p = image.Pixel(x, y);
      const int hi = std::max({p[0], p[1], p[2]}), lo = std::min({p[0], p[1], p[2]});
      if (lo < 240) {
        out.x0 = std::min(out.x0, x), out.y0 = std::min(out.y0, y);
        out.x1 = std::max(out.x1, x), out.y1 = std::max(out.y1, y);
      }
      if (hi - lo <= 40) continue;
      const double d = hi - lo;
      double h = hi == p[0] ? (p[1] - p[2]) / d : hi == p[1] ? 2 + (p[2] - p[0]) / d : 4 + (p[0] - p[1]) / d;
      h = std::fmod(h + 6, 6) * 60;
      out.hues[std::min(11, static_cast<int>(h / 30))] += 1;
      n += 1;
    }
  for (double& v : out.hues) v = n > 0 ? v / n : 0;
  return out;
}

int RunQuietly(const std::string& command) { return std::system((command + " > /dev/null").c_str()); }

TEST(RealCopiesBrowserTest, MatchesAreFramedTurnedToTheQueryAndInItsFacesColours) {
  const std::string source = "/usr/share/opencascade/data/occ/CrankArm.brep";
  ASSERT_TRUE(fs::exists(source));
  const std::string dir = testing::MakeTempDir("browser-copies");
  const std::string models = dir + "/models", db = dir + "/copies.db";
  const std::string isodex = ISODEX_BINARY_DIR "/bin/isodex";
  ASSERT_EQ(RunQuietly(absl::StrCat(isodex, " generate ", models, " --family copies --from ", source)), 0);
  fs::copy_file(source, models + "/CrankArm.brep");
  ASSERT_EQ(RunQuietly(absl::StrCat(isodex, " index ", models, " --db ", db,
                             " -j 2 --target-points 3000 --pairing-samples 600")), 0);
  const std::string html = dir + "/similar.html";
  std::vector<std::string> args = {"report", "CrankArm", "--db", db, "--similar", "-o", html};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  ASSERT_TRUE(cli::RunReport(static_cast<int>(argv.size()), argv.data()).ok());
  absl::StatusOr<nlohmann::json> report = cli::ReportJsonFromHtml(testing::ReadAll(html));
  ASSERT_TRUE(report.ok()) << report.status();

  // Each copy is shown turned back onto the query: the pose undoes the
  // truth's transform up to a symmetry of the query (a part with a mirror
  // plane matches its mirror image by a motion), and each matched face has
  // the colour of the query face the pose puts it on.
  absl::StatusOr<CopiesTruth> truth = ReadCopiesTruth(models + "/CrankArm.copies.json");
  ASSERT_TRUE(truth.ok()) << truth.status();
  const std::vector<Vec3> query = FaceCentroidsOf(source);
  ASSERT_EQ(query.size(), 53u);
  const double tol = 0.02 * truth->diagonal;
  const nlohmann::json& center = (*report)["parts"][0]["view"]["center"];
  const Vec3 query_center(center[0], center[1], center[2]);
  auto nearest = [&](const Vec3& p, const std::function<bool(size_t)>& among) {
    double best = 1e300;
    for (size_t f = 0; f < query.size(); ++f)
      if (among(f)) best = std::min(best, (p - query[f]).norm());
    return best;
  };
  std::map<std::string, nlohmann::json> matches;
  for (const auto& m : (*report)["similar"]["matches"]) matches[m["part_id"]] = m;
  for (const ModelCopy& copy : truth->copies) {
    const std::string id = fs::path(copy.file).stem().string();
    SCOPED_TRACE(id);
    ASSERT_TRUE(matches.count(id));
    const nlohmann::json& m = matches[id];
    const nlohmann::json& part = (*report)["parts"][m["part"].get<int>()];
    const std::vector<Vec3> faces = FaceCentroidsOf(models + "/" + copy.file);
    ASSERT_EQ(faces.size(), query.size());
    RigidTransform back;  // the pose, without the mirror that shows a mirror image as one
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 3; ++r) {
        const double v = part["pose"][4 * c + r];
        if (c < 3) back.rotation(r, c) = v;
        else back.translation[r] = v;
      }
    if (m["mirrored"].get<bool>()) back = RigidTransform::Mirror(Vec3::UnitX(), query_center).Compose(back);
    for (const Vec3& q : query)
      EXPECT_LE(nearest(back.Apply(copy.transform.Apply(q)), [](size_t) { return true; }), tol);
    int coloured = 0;
    for (size_t g = 0; g < faces.size(); ++g) {
      const std::string colour = part["scene"]["face_colors"][g];
      if (colour == cli::kNeutralColor.Hex()) continue;
      ++coloured;
      EXPECT_LE(nearest(back.Apply(faces[g]),
                        [&](size_t f) { return m["query_face_colors"][f] == colour; }), tol)
          << "face " << g << " " << colour;
    }
    EXPECT_GE(coloured, static_cast<int>(0.8 * faces.size()));
  }

  // The page: no error, one caption per part, apart; one cell per part.
  cli::ChromiumOptions browser;
  browser.width = 1000;
  browser.height = 640;
  absl::StatusOr<std::string> dom = cli::ChromiumDumpDom(cli::FileUrl(html) + "#render&legend", browser);
  ASSERT_TRUE(dom.ok()) << dom.status();
  EXPECT_EQ(ErrorsIn(*dom), "");
  std::vector<Rect> captions;
  for (const Label& l : Labels(*dom)) {
    EXPECT_TRUE(l.caption) << l.text;  // --similar draws no symmetry labels
    ASSERT_TRUE(l.rect.has_value()) << l.text;
    captions.push_back(*l.rect);
  }
  EXPECT_EQ(captions.size(), (*report)["parts"].size());
  ExpectApart(captions, browser.width, browser.height);
  const std::vector<Rect> cells = Cells(OpeningTag(*dom, "body"));
  ASSERT_EQ(cells.size(), (*report)["parts"].size());

  // The picture: each part inside its cell, filling a good part of it, in
  // the same colours as the query (the same hues, shaded alike). Taken at
  // the size of the page the DOM came from (headless Chromium's --dump-dom
  // page is smaller than its window), so the cells are the same.
  std::vector<std::string> view =
      absl::StrSplit(Attribute(OpeningTag(*dom, "body"), "data-view"), ' ');
  ASSERT_EQ(view.size(), 2u);
  const std::string png = dir + "/similar.png";
  args = {"render", html, "-o", png, "--width", view[0], "--height", view[1]};
  argv.clear();
  for (std::string& a : args) argv.push_back(a.data());
  ASSERT_TRUE(cli::RunRender(static_cast<int>(argv.size()), argv.data()).ok());
  absl::StatusOr<testing::Image> image = testing::ReadPng(png);
  ASSERT_TRUE(image.ok()) << image.status();
  const CellPixels first = PixelsIn(*image, cells[0]);
  for (size_t i = 0; i < cells.size(); ++i) {
    SCOPED_TRACE(absl::StrCat("cell ", i));
    const Rect& c = cells[i];
    const CellPixels p = PixelsIn(*image, c);
    ASSERT_GE(p.x1, 0) << "empty cell " << c.x << " " << c.y << " " << c.w << " " << c.h << " in "
                       << image->width << " x " << image->height;
    EXPECT_GT(p.x0, c.x + 1);
    EXPECT_GT(p.y0, c.y + 1);
    EXPECT_LT(p.x1, c.x + c.w - 2);
    EXPECT_LT(p.y1, c.y + c.h - 2);
    EXPECT_TRUE(p.x1 - p.x0 >= 0.4 * c.w || p.y1 - p.y0 >= 0.4 * c.h)
        << (p.x1 - p.x0) << " x " << (p.y1 - p.y0) << " in " << c.w << " x " << c.h;
    double l1 = 0;
    for (int k = 0; k < 12; ++k) l1 += std::abs(p.hues[k] - first.hues[k]);
    EXPECT_LT(l1, 0.3) << "hues unlike the query's";
  }
  std::error_code ec;
  if (!HasFailure()) fs::remove_all(dir, ec);  // kept for a look when it fails
}

}  // namespace
}  // namespace isodex

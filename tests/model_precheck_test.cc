// Tests of the pre-checks run before OpenCASCADE reads a model file
// (indexer/model_precheck.h, issue 15 item 12): no real model is refused;
// counts, references and numbers a file cannot hold are, each named.
#include "indexer/model_precheck.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_replace.h"
#include "eval/models/model_writer.h"
#include "eval/models/shapes.h"
#include "tests/util/files.h"

namespace isodex {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> RealModels() {
  std::vector<std::string> out;
  for (const char* root : {"/usr/share/opencascade/data", ISODEX_SOURCE_DIR "/../shared/corpus"}) {
    std::error_code ec;
    if (!fs::is_directory(root, ec)) continue;
    for (auto it = fs::recursive_directory_iterator(root, ec);
         it != fs::recursive_directory_iterator(); it.increment(ec)) {
      std::string ext = it->path().extension().string();
      for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      if (it->is_regular_file() && FormatFromExtension(it->path().string()))
        out.push_back(it->path().string());
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

TEST(ModelPrecheckTest, NoRealModelIsRefused) {
  const std::vector<std::string> models = RealModels();
  ASSERT_GE(models.size(), 10u);
  for (const std::string& path : models) {
    const absl::Status s = PrecheckModelFile(path);
    EXPECT_TRUE(s.ok()) << s;
  }
}

// Models isodex writes itself (BREP format version 3, STEP of OCCT 7.6).
TEST(ModelPrecheckTest, NoModelWeWriteIsRefused) {
  const testing::TempDir dir("precheck");
  const TopoDS_Shape shapes[] = {shapes::PlateWithHole(60, 40, 5, 8), shapes::Box(10, 20, 30),
                                 shapes::FreeFormPatch(50, 40, 10, 3)};
  int n = 0;
  for (const TopoDS_Shape& shape : shapes) {
    for (ModelFormat f : {ModelFormat::kBrep, ModelFormat::kStep}) {
      const std::string path = absl::StrCat(dir.path(), "/m", n++, std::string(FormatExtension(f)));
      ASSERT_TRUE(WriteModelFile(shape, f, path).ok()) << path;
      const absl::Status s = PrecheckModelFile(path);
      EXPECT_TRUE(s.ok()) << s;
    }
  }
}

std::string Occt(const std::string& name) {
  return testing::ReadFile("/usr/share/opencascade/data/" + name).value();
}

void ExpectRefused(const std::string& bytes, ModelFormat format, const std::string& why) {
  const absl::Status s = PrecheckModelBytes(bytes, format, "m");
  EXPECT_TRUE(absl::IsInvalidArgument(s)) << why << ": " << s;
  EXPECT_NE(s.message().find("m: refused before reading: "), absl::string_view::npos) << s;
  EXPECT_NE(s.message().find(why), absl::string_view::npos) << s;
}

TEST(ModelPrecheckTest, BrepCountsAndReferencesTheFileCannotHold) {
  const std::string good = Occt("occ/mal_ecrou.brep");
  ASSERT_TRUE(PrecheckModelBytes(good, ModelFormat::kBrep, "m").ok());
  ExpectRefused(absl::StrReplaceAll(good, {{"Curves 2\n", "Curves 99999999\n"}}),
                ModelFormat::kBrep, "section Curves declares 99999999");
  ExpectRefused(absl::StrReplaceAll(good, {{"TShapes 9\n", "TShapes 10\n"}}), ModelFormat::kBrep,
                "declares 10 shapes and holds 9");
  ExpectRefused(absl::StrReplaceAll(good, {{"Surfaces 3\n", "Surfacez 3\n"}}), ModelFormat::kBrep,
                "section Surfaces is missing");
  // A representation code the reader does not know: it then reads the
  // following numbers out of step (this mutant hung OpenCASCADE).
  ExpectRefused(absl::StrReplaceAll(good, {{"3  1 2C2 1 0 0 20", "65536  1 2C2 1 0 0 20"}}),
                ModelFormat::kBrep, "unknown or short Ed representation '65536'");
  ExpectRefused(absl::StrReplaceAll(good, {{"3  1 2C2 1 0 0 20", "3  1 7C2 1 0 0 20"}}),
                ModelFormat::kBrep, "names curve 7; the file has 6");
  ExpectRefused(absl::StrReplaceAll(good, {{"+9 0 -9 1 *", "+9 0 -12 1 *"}}), ModelFormat::kBrep,
                "names sub-shape 12; the file has 9");
  ExpectRefused(absl::StrReplaceAll(good, {{"+9 0 -9 1 *", "+9 0 -9 5 *"}}), ModelFormat::kBrep,
                "names location 5; the file has 4");
  ExpectRefused(absl::StrReplaceAll(good, {{"51.9997250051561 30.1099986250258 50\n",
                                            "51.9997250051561 1e308 50\n"}}),
                ModelFormat::kBrep, "the number 1e308 is beyond any model");
  ExpectRefused(absl::StrReplaceAll(good, {{"51.9997250051561 30.1099986250258 50\n",
                                            "51.9997250051561 nan 50\n"}}),
                ModelFormat::kBrep, "the number nan");
}

// Every truncation of a BREP file inside its shapes is refused (the
// reader loops at the end of such a file, issue 15 item 12).
TEST(ModelPrecheckTest, EveryTruncatedBrepIsRefused) {
  const std::string good = Occt("occ/Room.brep");
  const size_t shapes = good.find("TShapes");
  ASSERT_NE(shapes, std::string::npos);
  const size_t end = good.find_last_not_of(" \n");
  for (size_t n = 0; n < end; n += 7) {
    const absl::Status s = PrecheckModelBytes(good.substr(0, n), ModelFormat::kBrep, "m");
    EXPECT_TRUE(n < good.find("CASCADE Topology") + 18 || !s.ok())
        << n << ": ..." << good.substr(n - 30, 30);
  }
}

// A B-spline curve of the screw, as a simple and as a complex instance.
constexpr char kCurve[] =
    "#1=B_SPLINE_CURVE_WITH_KNOTS('',3,(#2,#3,#4,#5),.UNSPECIFIED.,.F.,.F.,(4,4),(0.,1.),"
    ".UNSPECIFIED.);";
constexpr char kComplexCurve[] =
    "#1=(BOUNDED_CURVE()B_SPLINE_CURVE(2,(#2,#3,#4),.UNSPECIFIED.,.F.,.F.)"
    "B_SPLINE_CURVE_WITH_KNOTS((3,3),(0.,1.),.UNSPECIFIED.)CURVE()GEOMETRIC_REPRESENTATION_ITEM()"
    "RATIONAL_B_SPLINE_CURVE((1.,0.7,1.))REPRESENTATION_ITEM('')); /* a comment (,;) */";
constexpr char kSurface[] =
    "#1=B_SPLINE_SURFACE_WITH_KNOTS('it''s',1,2,((#2,#3,#4),(#5,#6,#7)),.UNSPECIFIED.,.F.,.F.,"
    ".F.,(2),(3),(0.),(1.),.UNSPECIFIED.);";

std::string Step(const std::string& data) {
  return "ISO-10303-21;\nHEADER;\nFILE_NAME('a;b(',$);\nENDSEC;\nDATA;\n" + data +
         "\nENDSEC;\nEND-ISO-10303-21;\n";
}

TEST(ModelPrecheckTest, StepBSplineCountsTheFileCannotHold) {
  for (const char* ok : {kCurve, kComplexCurve, kSurface}) {
    const absl::Status s = PrecheckModelBytes(Step(ok), ModelFormat::kStep, "m");
    EXPECT_TRUE(s.ok()) << ok << ": " << s;
  }
  const std::string curve = kCurve, complex = kComplexCurve, surface = kSurface;
  ExpectRefused(Step(absl::StrReplaceAll(curve, {{"(4,4)", "(4,2147483647)"}})), ModelFormat::kStep,
                "a knot multiplicity of 2147483647 for degree 3");
  ExpectRefused(Step(absl::StrReplaceAll(curve, {{"'',3,", "'',99,"}})), ModelFormat::kStep,
                "B-spline curve of degree 99");
  ExpectRefused(Step(absl::StrReplaceAll(curve, {{"(4,4),(0.,1.)", "(4,4),(0.,0.5,1.)"}})),
                ModelFormat::kStep, "not one per knot");
  ExpectRefused(Step(absl::StrReplaceAll(curve, {{"(4,4)", "(4,1,4)"}, {"(0.,1.)", "(0.,.5,1.)"}})),
                ModelFormat::kStep, "add up to 9 for 4 control points of degree 3");
  ExpectRefused(Step(absl::StrReplaceAll(complex, {{"(3,3)", "(3,3000)"}})), ModelFormat::kStep,
                "a knot multiplicity of 3000");
  ExpectRefused(Step(absl::StrReplaceAll(surface, {{"(#5,#6,#7)", "(#5,#6)"}})), ModelFormat::kStep,
                "not a grid");
  ExpectRefused(Step(absl::StrReplaceAll(surface, {{"(3),(0.)", "(65536),(0.)"}})),
                ModelFormat::kStep, "surface (v): a knot multiplicity of 65536");
  ExpectRefused(Step("#1=CARTESIAN_POINT('',(1.E+308,0.,0.));"), ModelFormat::kStep,
                "the number 1.E+308");
  // Strings and comments are not numbers.
  EXPECT_TRUE(
      PrecheckModelBytes(Step("#1=PRODUCT('1e999','/* 1e999 */',$);"), ModelFormat::kStep, "m")
          .ok());
  ExpectRefused(Step("#1=CARTESIAN_POINT('',(1.,"), ModelFormat::kStep, "not closed");
  ExpectRefused("ISO-10303-21;\nDATA;\n#1=CARTESIAN_POINT('',(1.,", ModelFormat::kStep,
                "ends inside");
}

}  // namespace
}  // namespace isodex

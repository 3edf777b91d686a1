// Copies of real models with known isometries (issue 14, item 2a): each
// copy reads back with the original's face count and area, its truth maps
// the original's vertices and surface points onto the copy, mirrored copies
// are indirect with outward faces, re-exports change the format, and a
// model that fails is reported while the batch goes on.
#include "eval/models/model_copies.h"
#include "tests/util/surface_probe.h"

#include <BRepGProp.hxx>
#include <BRepTools.hxx>
#include <BRep_Tool.hxx>
#include <GProp_GProps.hxx>
#include <TopExp.hxx>
#include <TopTools_IndexedMapOfShape.hxx>
#include <TopoDS.hxx>
#include <gtest/gtest.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <sstream>

#include "eval/models/copies_truth.h"
#include "eval/models/model_writer.h"
#include "eval/models/shapes.h"

namespace isodex {
namespace {

namespace fs = std::filesystem;

const char kOcctData[] = "/usr/share/opencascade/data";

// A fresh directory per test, removed afterwards.
class CopiesDirTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = std::string(info->test_suite_name()) + "-" + info->name();
    for (char& c : name)
      if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-') c = '_';
    dir_ = fs::temp_directory_path() / ("isodex-copies-" + std::to_string(getpid()) + "-" + name);
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  std::string WriteBrep(const std::string& name, const TopoDS_Shape& shape) const {
    const std::string path = Path(name);
    EXPECT_TRUE(BRepTools::Write(shape, path.c_str())) << path;
    return path;
  }
  fs::path dir_;
};

std::vector<Vec3> Vertices(const TopoDS_Shape& shape) {
  TopTools_IndexedMapOfShape map;
  TopExp::MapShapes(shape, TopAbs_VERTEX, map);
  std::vector<Vec3> out;
  for (int i = 1; i <= map.Extent(); ++i) {
    const gp_Pnt p = BRep_Tool::Pnt(TopoDS::Vertex(map(i)));
    out.emplace_back(p.X(), p.Y(), p.Z());
  }
  return out;
}

// Largest distance from a vertex of `original`, mapped by `t`, to the
// nearest vertex of `copy` (brute force: independent of CheckCopy's search).
double WorstVertexDistance(const TopoDS_Shape& original, const TopoDS_Shape& copy,
                           const RigidTransform& t) {
  const std::vector<Vec3> targets = Vertices(copy);
  double worst = 0.0;
  for (const Vec3& v : Vertices(original)) {
    double best = std::numeric_limits<double>::infinity();
    for (const Vec3& w : targets) best = std::min(best, (t.Apply(v) - w).norm());
    worst = std::max(worst, best);
  }
  return worst;
}

double ClosedVolume(const TopoDS_Shape& shape) {
  GProp_GProps props;
  BRepGProp::VolumeProperties(shape, props, Standard_True);
  return props.Mass();
}

// Every property a copy must have, checked from the files, independently
// of the checks WriteCopiesOfModel made.
void ExpectTrueCopies(const std::string& model, const CopiesTruth& truth,
                      const std::string& truth_path) {
  absl::StatusOr<BrepModel> original = BrepModel::Read(model);
  ASSERT_TRUE(original.ok()) << original.status();
  const double diagonal = original->info().diagonal;
  EXPECT_EQ(truth.source, model);
  EXPECT_EQ(truth.face_count, original->face_count());
  EXPECT_EQ(truth.source_sha256.size(), 64u);
  ASSERT_EQ(truth.copies.size(), 3u);
  const std::vector<Vec3> samples = SurfacePoints(original->shape(), diagonal, 40);
  EXPECT_GE(samples.size(), 20u);
  const double volume = ClosedVolume(original->shape());
  for (const ModelCopy& c : truth.copies) {
    SCOPED_TRACE(c.file);
    const std::string path = CopyFilePath(truth_path, c);
    absl::StatusOr<BrepModel> copy = BrepModel::Read(path);
    ASSERT_TRUE(copy.ok()) << copy.status();
    EXPECT_EQ(copy->info().format, c.format);
    EXPECT_EQ(copy->face_count(), original->face_count());
    EXPECT_NEAR(copy->info().area, original->info().area, 1e-3 * original->info().area);
    EXPECT_EQ(copy->info().unit_to_mm, 1.0);  // the file says mm
    EXPECT_NEAR(ClosedVolume(copy->shape()), volume, 1e-3 * std::abs(volume) + 1e-9);
    EXPECT_LE(WorstVertexDistance(original->shape(), copy->shape(), c.transform),
              1e-5 * diagonal);
    const SurfaceProbe probe(copy->shape(), 1e-4 * diagonal);
    int off = 0;
    for (const Vec3& p : samples) off += probe.OnSurface(c.transform.Apply(p)) ? 0 : 1;
    EXPECT_EQ(off, 0) << "of " << samples.size() << " surface points";
    EXPECT_EQ(c.mirrored, c.kind == CopyKind::kMirrored);
    EXPECT_NEAR(c.transform.rotation.determinant(), c.mirrored ? -1.0 : 1.0, 1e-9);
    switch (c.kind) {
      case CopyKind::kMoved:
      case CopyKind::kMirrored:
        EXPECT_EQ(c.format, original->info().format);
        // Moved by about a diagonal.
        EXPECT_GT((c.transform.Apply(original->info().bbox.Center()) -
                   original->info().bbox.Center()).norm(),
                  0.3 * diagonal);
        break;
      case CopyKind::kReexported:
        EXPECT_EQ(c.format, ReexportFormat(original->info().format));
        EXPECT_NE(c.format, original->info().format);
        EXPECT_TRUE(c.transform.rotation.isIdentity(0.0));
        EXPECT_TRUE(c.transform.translation.isZero(0.0));
        break;
    }
  }
  // The truth file says the same.
  absl::StatusOr<CopiesTruth> read = ReadCopiesTruth(truth_path);
  ASSERT_TRUE(read.ok()) << read.status();
  EXPECT_EQ(CopiesTruthJson(*read), CopiesTruthJson(truth));
}

// --- truth I/O ---

CopiesTruth SampleTruth() {
  CopiesTruth t;
  t.source = "/data/x.step";
  t.source_sha256 = std::string(64, 'a');
  t.source_format = ModelFormat::kStep;
  t.seed = 18446744073709551557ull;  // above 2^63: must survive as unsigned
  t.face_count = 12;
  t.area = 812.5;
  t.diagonal = 17.25;
  ModelCopy moved;
  moved.file = "x.moved.step";
  moved.kind = CopyKind::kMoved;
  moved.format = ModelFormat::kStep;
  moved.transform = RigidTransform::Rotation(Vec3(1, 2, 3), 0.7, Vec3(4, 5, 6));
  moved.transform.translation += Vec3(10, -20, 30);
  moved.sha256 = std::string(64, 'b');
  moved.face_count = 12;
  moved.area = 812.5000001;
  moved.check = {1e-9, 2e-9, 3e-8, 4e-10, 20};
  ModelCopy mirrored = moved;
  mirrored.file = "x.mirrored.step";
  mirrored.kind = CopyKind::kMirrored;
  mirrored.transform = moved.transform.Compose(RigidTransform::Mirror(Vec3(0, 1, 1), 2.0));
  mirrored.mirrored = true;
  ModelCopy reexport = moved;
  reexport.file = "x.reexport.iges";
  reexport.kind = CopyKind::kReexported;
  reexport.format = ModelFormat::kIges;
  reexport.transform = RigidTransform{};
  t.copies = {moved, mirrored, reexport};
  return t;
}

TEST(CopiesTruthTest, JsonRoundTrips) {
  const CopiesTruth t = SampleTruth();
  const std::string text = CopiesTruthJson(t);
  absl::StatusOr<CopiesTruth> back = ParseCopiesTruthJson(text);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->seed, t.seed);
  EXPECT_EQ(back->source_format, ModelFormat::kStep);
  ASSERT_EQ(back->copies.size(), 3u);
  EXPECT_EQ(back->copies[1].kind, CopyKind::kMirrored);
  EXPECT_TRUE(back->copies[1].mirrored);
  EXPECT_EQ(back->copies[2].format, ModelFormat::kIges);
  EXPECT_TRUE(back->copies[0].transform.rotation.isApprox(t.copies[0].transform.rotation, 1e-15));
  EXPECT_TRUE(back->copies[0].transform.translation.isApprox(t.copies[0].transform.translation,
                                                             1e-15));
  EXPECT_EQ(back->copies[0].check.vertices, 20);
  EXPECT_EQ(CopiesTruthJson(*back), text);
}

TEST(CopiesTruthTest, RejectsBadTruthNamingTheField) {
  const nlohmann::json good = nlohmann::json::parse(CopiesTruthJson(SampleTruth()));
  struct Case {
    const char* what;
    std::function<void(nlohmann::json&)> spoil;
    const char* message;
  };
  const std::vector<Case> cases = {
      {"schema", [](nlohmann::json& j) { j["schema"] = "isodex.truth/1"; }, "schema"},
      {"kind", [](nlohmann::json& j) { j["copies"][0]["kind"] = "scaled"; }, "unknown kind"},
      {"format", [](nlohmann::json& j) { j["copies"][0]["format"] = "stl"; }, "unknown format"},
      {"matrix", [](nlohmann::json& j) { j["copies"][0]["matrix"][0][0] = 2.0; }, "not a rigid"},
      {"mirrored", [](nlohmann::json& j) { j["copies"][1]["mirrored"] = false; }, "determinant"},
      {"face_count", [](nlohmann::json& j) { j["copies"][2].erase("face_count"); }, "face_count"},
      {"seed", [](nlohmann::json& j) { j["seed"] = -1; }, "seed"},
      {"diagonal", [](nlohmann::json& j) { j["diagonal"] = 0.0; }, "diagonal"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    nlohmann::json j = good;
    c.spoil(j);
    absl::StatusOr<CopiesTruth> t = ParseCopiesTruthJson(j.dump());
    ASSERT_FALSE(t.ok());
    EXPECT_NE(t.status().message().find(c.message), std::string::npos) << t.status();
  }
  EXPECT_FALSE(ParseCopiesTruthJson("{not json").ok());
  const absl::StatusOr<CopiesTruth> missing = ReadCopiesTruth("/nonexistent/x.copies.json");
  EXPECT_TRUE(absl::IsNotFound(missing.status())) << missing.status();
}

// --- the random isometries ---

TEST(RandomCopyMotionsTest, DeterministicDirectAndIndirectAboutADiagonalAway) {
  const Vec3 center(5, -3, 2);
  const double diagonal = 40.0;
  for (uint64_t seed = 1; seed <= 50; ++seed) {
    const CopyMotions m = RandomCopyMotions(seed, center, diagonal);
    const CopyMotions again = RandomCopyMotions(seed, center, diagonal);
    EXPECT_TRUE(m.moved.rotation == again.moved.rotation);
    EXPECT_TRUE(m.mirrored.translation == again.mirrored.translation);
    EXPECT_NEAR(m.moved.rotation.determinant(), 1.0, 1e-12);
    EXPECT_NEAR(m.mirrored.rotation.determinant(), -1.0, 1e-12);
    EXPECT_TRUE((m.moved.rotation.transpose() * m.moved.rotation).isIdentity(1e-12));
    const double shift = (m.moved.Apply(center) - center).norm();
    EXPECT_GE(shift, 0.5 * diagonal - 1e-9);
    EXPECT_LE(shift, 1.5 * diagonal + 1e-9);
  }
  EXPECT_FALSE(RandomCopyMotions(1, center, diagonal).moved.rotation ==
               RandomCopyMotions(2, center, diagonal).moved.rotation);
}

TEST(RandomCopyMotionsTest, ModelSeedDependsOnTheFileNameOnly) {
  EXPECT_EQ(ModelSeed(1, "/a/b/part.step"), ModelSeed(1, "/elsewhere/part.step"));
  EXPECT_NE(ModelSeed(1, "/a/b/part.step"), ModelSeed(1, "/a/b/part2.step"));
  EXPECT_NE(ModelSeed(1, "/a/b/part.step"), ModelSeed(2, "/a/b/part.step"));
}

TEST(ReexportFormatTest, TheOtherExchangeFormat) {
  EXPECT_EQ(ReexportFormat(ModelFormat::kStep), ModelFormat::kIges);
  EXPECT_EQ(ReexportFormat(ModelFormat::kIges), ModelFormat::kStep);
  EXPECT_EQ(ReexportFormat(ModelFormat::kBrep), ModelFormat::kStep);
}

// --- the model writer ---

using ModelWriterTest = CopiesDirTest;

TEST_F(ModelWriterTest, EveryFormatReadsBackInMillimetresAtTheSameSize) {
  const TopoDS_Shape part = shapes::PlateWithHole(40, 30, 8, 6);
  absl::StatusOr<BrepModel> original = BrepModel::FromShape(part, "plate");
  ASSERT_TRUE(original.ok());
  for (ModelFormat f : {ModelFormat::kStep, ModelFormat::kIges, ModelFormat::kBrep}) {
    for (bool iges_brep : {true, false}) {
      if (f != ModelFormat::kIges && !iges_brep) continue;
      const std::string path =
          Path(std::string("plate") + (iges_brep ? "" : "-faces") + std::string(FormatExtension(f)));
      ModelWriteOptions options;
      options.iges_brep = iges_brep;
      ASSERT_TRUE(WriteModelFile(part, f, path, options).ok()) << path;
      absl::StatusOr<BrepModel> back = BrepModel::Read(path);
      ASSERT_TRUE(back.ok()) << back.status();
      EXPECT_EQ(back->info().format, f);
      EXPECT_EQ(back->info().unit_to_mm, 1.0) << path << ": " << back->info().source_unit;
      EXPECT_EQ(back->face_count(), original->face_count()) << path;
      EXPECT_NEAR(back->info().area, original->info().area, 1e-6 * original->info().area);
      EXPECT_NEAR(back->info().diagonal, original->info().diagonal, 1e-6);
    }
  }
}

TEST_F(ModelWriterTest, UnwritablePathIsUnavailableAndNamed) {
  fs::create_directories(Path("taken.step"));  // a directory where the file should go
  const absl::Status s =
      WriteModelFile(shapes::Box(1, 2, 3), ModelFormat::kStep, Path("taken.step"));
  EXPECT_TRUE(absl::IsUnavailable(s)) << s;
  EXPECT_NE(s.message().find(Path("taken.step")), std::string::npos) << s;
  EXPECT_TRUE(absl::IsInvalidArgument(
      WriteModelFile(TopoDS_Shape(), ModelFormat::kIges, Path("null.iges"))));
}

// --- copies of generated shapes ---

using GeneratedCopiesTest = CopiesDirTest;

TEST_F(GeneratedCopiesTest, PlateWithHoleSolid) {
  const std::string model = WriteBrep("plate.brep", shapes::PlateWithHole(40, 30, 8, 6));
  absl::StatusOr<CopiesTruth> truth = WriteCopiesOfModel(model, dir_.string());
  ASSERT_TRUE(truth.ok()) << truth.status();
  ExpectTrueCopies(model, *truth, Path("plate.copies.json"));
  EXPECT_TRUE(fs::exists(Path("plate.moved.brep")));
  EXPECT_TRUE(fs::exists(Path("plate.mirrored.brep")));
  EXPECT_TRUE(fs::exists(Path("plate.reexport.step")));
  EXPECT_GT(ClosedVolume(BrepModel::Read(Path("plate.mirrored.brep"))->shape()), 0.0);
}

TEST_F(GeneratedCopiesTest, BSplineSolidThroughStepAndIges) {
  // A B-spline plate as STEP: moved and mirrored as STEP, re-exported as IGES.
  const TopoDS_Shape part = shapes::ToBSpline(shapes::PlateWithHole(30, 20, 5, 4));
  const std::string model = Path("bspline.step");
  ASSERT_TRUE(WriteModelFile(part, ModelFormat::kStep, model).ok());
  absl::StatusOr<CopiesTruth> truth = WriteCopiesOfModel(model, dir_.string());
  ASSERT_TRUE(truth.ok()) << truth.status();
  ExpectTrueCopies(model, *truth, Path("bspline.copies.json"));
  EXPECT_EQ(truth->copies[2].file, "bspline.reexport.iges");
}

TEST_F(GeneratedCopiesTest, AnalyticSolidAsStepMirroredOutward) {
  // Planes and a cylinder: STEP placements are right-handed, so the
  // mirrored copy's surfaces are re-parameterised by the writer; its faces
  // must still point out of the material.
  const std::string model = Path("plate.step");
  ASSERT_TRUE(WriteModelFile(shapes::PlateWithHole(40, 30, 8, 6), ModelFormat::kStep, model).ok());
  absl::StatusOr<CopiesTruth> truth = WriteCopiesOfModel(model, dir_.string());
  ASSERT_TRUE(truth.ok()) << truth.status();
  ExpectTrueCopies(model, *truth, Path("plate.copies.json"));
  absl::StatusOr<BrepModel> mirrored = BrepModel::Read(Path("plate.mirrored.step"));
  ASSERT_TRUE(mirrored.ok());
  EXPECT_NEAR(ClosedVolume(mirrored->shape()), 40 * 30 * 8 - M_PI * 36 * 8, 1e-6 * 40 * 30 * 8);
}

TEST_F(GeneratedCopiesTest, IgesAsTrimmedSurfacesIsSewnBack) {
  const std::string model = Path("plate.step");
  ASSERT_TRUE(WriteModelFile(shapes::PlateWithHole(40, 30, 8, 6), ModelFormat::kStep, model).ok());
  CopyOptions options;
  options.iges_brep = false;
  absl::StatusOr<CopiesTruth> truth = WriteCopiesOfModel(model, dir_.string(), options);
  ASSERT_TRUE(truth.ok()) << truth.status();
  ExpectTrueCopies(model, *truth, Path("plate.copies.json"));
  // Trimmed surfaces (IGES 144), no BRep entity (186).
  std::ifstream in(Path("plate.reexport.iges"));
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_NE(text.str().find("     144"), std::string::npos);
  EXPECT_EQ(text.str().find("     186"), std::string::npos);
}

TEST_F(GeneratedCopiesTest, FreeFormPatchAsIges) {
  const std::string model = Path("patch.iges");
  ASSERT_TRUE(WriteModelFile(shapes::FreeFormPatch(30, 20, 4, 3), ModelFormat::kIges, model).ok());
  absl::StatusOr<CopiesTruth> truth = WriteCopiesOfModel(model, dir_.string());
  ASSERT_TRUE(truth.ok()) << truth.status();
  ExpectTrueCopies(model, *truth, Path("patch.copies.json"));
  EXPECT_EQ(truth->copies[2].file, "patch.reexport.step");
}

TEST_F(GeneratedCopiesTest, CheckCopyRejectsAWrongTruthAndInwardFaces) {
  const TopoDS_Shape part = shapes::PlateWithHole(40, 30, 8, 6);
  absl::StatusOr<BrepModel> original = BrepModel::FromShape(part, "plate");
  ASSERT_TRUE(original.ok());
  const RigidTransform t = RandomCopyMotions(3, Vec3(20, 15, 4), 50).mirrored;
  absl::StatusOr<BrepModel> copy = BrepModel::FromShape(shapes::Transformed(part, t), "copy");
  ASSERT_TRUE(copy.ok());
  EXPECT_TRUE(CheckCopy(*original, *copy, t).ok());
  // A truth off by 1 mm (2 % of the diagonal).
  RigidTransform off = t;
  off.translation.x() += 1.0;
  const absl::StatusOr<CopyCheck> shifted = CheckCopy(*original, *copy, off);
  ASSERT_FALSE(shifted.ok());
  EXPECT_NE(shifted.status().message().find("copy: the copy does not match"), std::string::npos)
      << shifted.status();
  // The mirror image with its faces pointing inward.
  absl::StatusOr<BrepModel> inward =
      BrepModel::FromShape(shapes::Transformed(part, t).Reversed(), "inward");
  ASSERT_TRUE(inward.ok());
  const absl::StatusOr<CopyCheck> flipped = CheckCopy(*original, *inward, t);
  ASSERT_FALSE(flipped.ok());
  EXPECT_NE(flipped.status().message().find("volume"), std::string::npos) << flipped.status();
}

// --- copies of OCCT's sample models ---

class OcctSampleCopiesTest : public CopiesDirTest,
                             public ::testing::WithParamInterface<const char*> {};

TEST_P(OcctSampleCopiesTest, CopiesReadBackAndMatchTheTruth) {
  const std::string model = std::string(kOcctData) + "/" + GetParam();
  ASSERT_TRUE(fs::exists(model)) << model << " (Debian's opencascade data files)";
  absl::StatusOr<CopiesTruth> truth = WriteCopiesOfModel(model, dir_.string());
  ASSERT_TRUE(truth.ok()) << truth.status();
  ExpectTrueCopies(model, *truth,
                   Path(fs::path(model).stem().string() + ".copies.json"));
}

INSTANTIATE_TEST_SUITE_P(Samples, OcctSampleCopiesTest,
                         ::testing::Values("occ/Pump_Nut.brep", "iges/bearing.iges",
                                           "step/screw.step"),
                         [](const ::testing::TestParamInfo<const char*>& info) {
                           std::string name = fs::path(info.param).stem().string();
                           for (char& c : name)
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return name;
                         });

// --- batches ---

using CopyBatchTest = CopiesDirTest;

TEST_F(CopyBatchTest, FailuresAreReportedAndTheBatchGoesOn) {
  const std::string in = Path("in");
  fs::create_directories(in);
  const std::string corrupt = in + "/corrupt.step";
  std::ofstream(corrupt) << "ISO-10303-21;\nHEADER;\ngarbage\nEND-ISO-10303-21;\n";
  const std::string good = (fs::path(in) / "box.brep").string();
  ASSERT_TRUE(BRepTools::Write(shapes::PlateWithHole(10, 10, 2, 2), good.c_str()));
  const std::string blocked = (fs::path(in) / "blocked.brep").string();
  ASSERT_TRUE(BRepTools::Write(shapes::Box(3, 4, 5), blocked.c_str()));
  fs::create_directories(in + "/other");
  const std::string same_stem = in + "/other/box.brep";
  ASSERT_TRUE(BRepTools::Write(shapes::Box(1, 1, 1), same_stem.c_str()));
  const std::string out = Path("out");
  // The mirrored copy of `blocked` cannot be written: a directory is there.
  fs::create_directories(out + "/blocked.mirrored.brep");

  absl::StatusOr<std::vector<CopyOutcome>> outcomes =
      WriteModelCopies({corrupt, good, blocked, same_stem, in + "/missing.iges"}, out);
  ASSERT_TRUE(outcomes.ok()) << outcomes.status();
  ASSERT_EQ(outcomes->size(), 5u);
  const CopyOutcome& c = (*outcomes)[0];
  EXPECT_FALSE(c.status.ok());
  EXPECT_NE(c.status.message().find(corrupt), std::string::npos) << c.status;
  EXPECT_TRUE(c.truth_path.empty());

  const CopyOutcome& g = (*outcomes)[1];
  ASSERT_TRUE(g.status.ok()) << g.status;
  EXPECT_EQ(g.truth_path, out + "/box.copies.json");
  EXPECT_GT(g.seconds, 0.0);
  ExpectTrueCopies(good, g.truth, g.truth_path);

  const CopyOutcome& b = (*outcomes)[2];
  EXPECT_TRUE(absl::IsUnavailable(b.status)) << b.status;
  EXPECT_NE(b.status.message().find("blocked.mirrored.brep"), std::string::npos) << b.status;
  // Nothing half-done is left: no truth, and the moved copy is removed.
  EXPECT_FALSE(fs::exists(out + "/blocked.copies.json"));
  EXPECT_FALSE(fs::exists(out + "/blocked.moved.brep"));

  const CopyOutcome& s = (*outcomes)[3];
  EXPECT_TRUE(absl::IsInvalidArgument(s.status)) << s.status;
  EXPECT_NE(s.status.message().find("would overwrite"), std::string::npos) << s.status;
  // The first box's truth is still its own.
  absl::StatusOr<CopiesTruth> first = ReadCopiesTruth(out + "/box.copies.json");
  ASSERT_TRUE(first.ok());
  EXPECT_EQ(first->source, good);

  EXPECT_TRUE(absl::IsNotFound((*outcomes)[4].status)) << (*outcomes)[4].status;
}

TEST_F(CopyBatchTest, OutputDirectoryThatCannotBeCreated) {
  std::ofstream(Path("file")) << "x";
  const absl::StatusOr<std::vector<CopyOutcome>> outcomes =
      WriteModelCopies({}, Path("file") + "/sub");
  EXPECT_TRUE(absl::IsUnavailable(outcomes.status())) << outcomes.status();
}

}  // namespace
}  // namespace isodex

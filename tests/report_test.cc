// isodex report and export on models with known symmetry: the glTF file
// validates structurally and reads back with the model's triangle count
// and the colour of every face; the report of a model without symmetry, of
// a 100-face model (size bound) and of the largest corpus model are made
// without error; a stored part is drawn from its unchanged source file
// only.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "absl/strings/match.h"
#include "absl/strings/str_split.h"
#include "indexer/sha256.h"
#include "storage/sqlite_store.h"
#include "tests/util/files.h"
#include "tests/util/report_fixtures.h"
#include "tools/embedded_js.h"
#include "tools/gltf_export.h"
#include "tools/commands.h"
#include "tools/report_html.h"

namespace isodex {
namespace {

namespace fs = std::filesystem;
using cli::Picture;
using testing::ReadAll;

class ReportTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(testing::MakeTempDir("report"));
    mirror_path_ = new std::string(
        testing::WriteShape(testing::MirrorPair(), *dir_ + "/mirror-pair.brep"));
    absl::StatusOr<Picture> p = cli::LoadModelPicture(*mirror_path_, testing::FastOptions());
    ASSERT_TRUE(p.ok()) << p.status();
    mirror_ = new Picture(*std::move(p));
  }
  static void TearDownTestSuite() {
    std::error_code ec;
    fs::remove_all(*dir_, ec);
    delete mirror_;
    delete mirror_path_;
    delete dir_;
  }
  static std::string* dir_;
  static std::string* mirror_path_;
  static Picture* mirror_;
};
std::string* ReportTest::dir_ = nullptr;
std::string* ReportTest::mirror_path_ = nullptr;
Picture* ReportTest::mirror_ = nullptr;

std::string HtmlOf(const Picture& p) {
  return cli::ReportHtml(cli::PictureReport(p));
}

TEST_F(ReportTest, MirrorPairIsDetectedAndColouredAsAPair) {
  const Picture& p = *mirror_;
  ASSERT_EQ(p.info.faces.size(), 2u);
  ASSERT_GE(p.detection.symmetries.size(), 1u);
  // The reflection in x = 50 maps face 0 onto face 1.
  const Symmetry* mirror = nullptr;
  for (const Symmetry& s : p.detection.symmetries)
    if (s.params.cls == IsometryClass::kReflection) mirror = &s;
  ASSERT_NE(mirror, nullptr);
  EXPECT_NEAR(std::abs(mirror->params.plane_normal.x()), 1.0, 1e-3);
  EXPECT_NEAR(mirror->params.plane_point.x(), 50.0, 0.5);
  // The faces take the two colours of the pair that coloured them.
  ASSERT_EQ(p.scene.face_colors.size(), 2u);
  EXPECT_NE(p.scene.face_colors[0], p.scene.face_colors[1]);
  const int owner = p.scene.face_symmetry[0];
  ASSERT_GE(owner, 0);
  const cli::SymmetryVisual& v = p.scene.symmetries[owner];
  EXPECT_TRUE((p.scene.face_colors[0] == v.color_a && p.scene.face_colors[1] == v.color_b) ||
              (p.scene.face_colors[0] == v.color_b && p.scene.face_colors[1] == v.color_a));
  EXPECT_EQ(p.scene.declared_colors.size(), 2u);
  // Its element is a quad in the plane x = 50 spanning the model's box.
  const cli::SymmetryVisual& mv = p.scene.symmetries[mirror->id];
  ASSERT_FALSE(mv.elements.empty());
  ASSERT_EQ(mv.elements[0].kind, cli::SceneElement::Kind::kPlane);
  double ymin = 1e9, ymax = -1e9;
  for (const Vec3& c : mv.elements[0].corners) {
    EXPECT_NEAR(c.x(), 50.0, 0.5);
    ymin = std::min(ymin, c.y());
    ymax = std::max(ymax, c.y());
  }
  EXPECT_LE(ymin, p.info.bbox.min.y());
  EXPECT_GE(ymax, p.info.bbox.max.y());
  // Each face is meshed.
  for (const FaceMesh& f : p.mesh.faces) EXPECT_GT(f.triangles.size(), 10u);
}

TEST_F(ReportTest, GlbValidatesAndReadsBackTrianglesAndFaceColours) {
  const Picture& p = *mirror_;
  const std::string glb = cli::WriteGlb(p.info, p.detection, p.mesh, p.scene);
  const std::string path = *dir_ + "/mirror.glb";
  { std::ofstream(path, std::ios::binary) << glb; }
  const std::string bytes = ReadAll(path);
  absl::StatusOr<cli::GlbContents> g = cli::ReadGlb(bytes);
  ASSERT_TRUE(g.ok()) << g.status();
  // Header and chunks, independently of ReadGlb.
  ASSERT_EQ(bytes.substr(0, 4), "glTF");
  uint32_t version, length, json_length;
  std::memcpy(&version, bytes.data() + 4, 4);
  std::memcpy(&length, bytes.data() + 8, 4);
  std::memcpy(&json_length, bytes.data() + 12, 4);
  EXPECT_EQ(version, 2u);
  EXPECT_EQ(length, bytes.size());
  EXPECT_EQ(bytes.substr(16, 4), "JSON");
  EXPECT_EQ(bytes.substr(20 + json_length + 4, 3), std::string("BIN"));
  EXPECT_EQ(g->gltf["buffers"][0]["byteLength"].get<size_t>(),
            bytes.size() - 20 - json_length - 8);

  EXPECT_EQ(g->triangles, p.mesh.TriangleCount());
  EXPECT_EQ(g->vertices, p.mesh.VertexCount());
  ASSERT_EQ(g->primitive_faces.size(), 2u);
  for (size_t i = 0; i < g->primitive_faces.size(); ++i) {
    const int face = g->primitive_faces[i];
    ASSERT_GE(face, 0);
    EXPECT_EQ(g->primitive_colors[i], p.scene.face_colors[face].Hex()) << "face " << face;
  }
  EXPECT_NE(g->primitive_colors[0], g->primitive_colors[1]);
  // The symmetry data rides along in extras.
  ASSERT_TRUE(g->isodex.is_object());
  EXPECT_EQ(g->isodex["detection"]["schema"], "isodex.detect/1");
  EXPECT_EQ(g->isodex["detection"]["symmetries"].size(), p.detection.symmetries.size());
  EXPECT_EQ(g->isodex["face_colors"][0], p.scene.face_colors[0].Hex());
}

TEST_F(ReportTest, GlbValidatorRejectsDamagedFiles) {
  const Picture& p = *mirror_;
  const std::string glb = cli::WriteGlb(p.info, p.detection, p.mesh, p.scene);
  ASSERT_TRUE(cli::ReadGlb(glb).ok());
  EXPECT_FALSE(cli::ReadGlb(glb.substr(0, glb.size() - 4)).ok());  // truncated BIN
  std::string bad_magic = glb;
  bad_magic[0] = 'x';
  EXPECT_FALSE(cli::ReadGlb(bad_magic).ok());
  std::string bad_version = glb;
  bad_version[4] = 1;
  EXPECT_FALSE(cli::ReadGlb(bad_version).ok());
  // A buffer longer than the BIN chunk.
  uint32_t json_length;
  std::memcpy(&json_length, glb.data() + 12, 4);
  nlohmann::json j = nlohmann::json::parse(glb.substr(20, json_length));
  j["buffers"][0]["byteLength"] = j["buffers"][0]["byteLength"].get<size_t>() + 64;
  std::string json = j.dump();
  while (json.size() % 4) json.push_back(' ');
  std::string rebuilt = glb.substr(0, 12);
  const uint32_t jl = json.size();
  rebuilt.append(reinterpret_cast<const char*>(&jl), 4);
  rebuilt += "JSON" + json + glb.substr(20 + json_length);
  const uint32_t total = rebuilt.size();
  std::memcpy(rebuilt.data() + 8, &total, 4);
  absl::StatusOr<cli::GlbContents> g = cli::ReadGlb(rebuilt);
  ASSERT_FALSE(g.ok());
  EXPECT_TRUE(absl::StrContains(g.status().message(), "byteLength")) << g.status();
}

TEST_F(ReportTest, HtmlIsSelfContained) {
  const std::string html = HtmlOf(*mirror_);
  absl::StatusOr<nlohmann::json> j = cli::ReportJsonFromHtml(html);
  ASSERT_TRUE(j.ok()) << j.status();
  EXPECT_EQ((*j)["parts"][0]["mesh"]["triangles"].get<int64_t>(), mirror_->mesh.TriangleCount());
  EXPECT_EQ((*j)["parts"][0]["scene"]["declared_colors"].size(), 2u);
  // three.js is inlined; nothing is fetched.
  EXPECT_GT(cli::ThreeJs().size(), 500000u);
  EXPECT_NE(html.find(cli::ThreeJs().substr(0, 200)), std::string::npos);
  EXPECT_TRUE(absl::StrContains(html, "OrbitControls"));
  EXPECT_FALSE(absl::StrContains(html, "<script src"));
  EXPECT_FALSE(absl::StrContains(html, "<link"));
  EXPECT_FALSE(absl::StrContains(html, "import("));
}

TEST_F(ReportTest, OverviewOptionsAreCheckedAndApplied) {
  const std::string out = *dir_ + "/options.html";
  auto run = [&](std::vector<std::string> extra) {
    std::vector<std::string> args = {"report", *mirror_path_, "-o", out, "--target-points", "3000",
                                     "--pairing-samples", "600"};
    args.insert(args.end(), extra.begin(), extra.end());
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    return cli::RunReport(static_cast<int>(argv.size()), argv.data());
  };
  EXPECT_TRUE(cli::IsUsageError(run({"--shown-coverage", "1.5"})));
  EXPECT_TRUE(cli::IsUsageError(run({"--shown-max", "-1"})));
  ASSERT_TRUE(run({"--shown-max", "0", "--shown-coverage", "0.5"}).ok());
  absl::StatusOr<nlohmann::json> j = cli::ReportJsonFromHtml(ReadAll(out));
  ASSERT_TRUE(j.ok()) << j.status();
  const nlohmann::json& o = (*j)["parts"][0]["scene"]["overview"];
  EXPECT_TRUE(o["shown"].empty());
  EXPECT_EQ(o["options"]["max_shown"], 0);
  EXPECT_EQ(o["options"]["min_coverage"], 0.5);
  // The lead is the part's point group, whatever the options.
  EXPECT_EQ(o["lead"]["schoenflies"], (*j)["parts"][0]["detection"]["part_symmetry"]["schoenflies"]);
  EXPECT_FALSE(o["lead"]["words"].get<std::string>().empty());
  ASSERT_TRUE(run({"--show-all"}).ok());
  j = cli::ReportJsonFromHtml(ReadAll(out));
  ASSERT_TRUE(j.ok()) << j.status();
  EXPECT_TRUE((*j)["parts"][0]["scene"]["overview"]["options"]["show_all"].get<bool>());
}

TEST_F(ReportTest, ModelWithoutSymmetry) {
  const std::string path = testing::WriteShape(testing::AsymmetricPatch(), *dir_ + "/asym.brep");
  absl::StatusOr<Picture> p = cli::LoadModelPicture(path, testing::FastOptions());
  ASSERT_TRUE(p.ok()) << p.status();
  EXPECT_EQ(p->detection.symmetries.size(), 0u);
  ASSERT_EQ(p->scene.declared_colors.size(), 1u);
  EXPECT_EQ(p->scene.declared_colors[0], cli::kNeutralColor);
  EXPECT_GT(p->mesh.TriangleCount(), 10);
  const std::string html = HtmlOf(*p);
  absl::StatusOr<nlohmann::json> j = cli::ReportJsonFromHtml(html);
  ASSERT_TRUE(j.ok()) << j.status();
  EXPECT_TRUE((*j)["parts"][0]["detection"]["symmetries"].empty());
  absl::StatusOr<cli::GlbContents> g =
      cli::ReadGlb(cli::WriteGlb(p->info, p->detection, p->mesh, p->scene));
  ASSERT_TRUE(g.ok()) << g.status();
  EXPECT_EQ(g->primitive_colors[0], cli::kNeutralColor.Hex());
}

TEST_F(ReportTest, HundredFaceReportStaysUnderAFewMegabytes) {
  const std::string path = testing::WriteShape(testing::HundredFaces(), *dir_ + "/hundred.brep");
  cli::PictureOptions options = testing::FastOptions();
  options.sampling.target_points = 2000;  // the size is the mesh's; keep detection short
  options.sampling.pairing_samples = 400;
  absl::StatusOr<Picture> p = cli::LoadModelPicture(path, options);
  ASSERT_TRUE(p.ok()) << p.status();
  ASSERT_EQ(p->info.faces.size(), 100u);
  for (const FaceMesh& f : p->mesh.faces) EXPECT_GT(f.triangles.size(), 0u) << f.face;
  const std::string html = HtmlOf(*p);
  std::cout << "100-face report: " << html.size() << " bytes, " << p->mesh.TriangleCount()
            << " triangles, " << p->detection.symmetries.size() << " symmetries\n";
  EXPECT_LT(html.size(), 4u * 1000 * 1000);
  EXPECT_TRUE(cli::ReportJsonFromHtml(html).ok());
}

// The corpus's largest model by face count (MANIFEST.tsv); without the
// corpus, the largest model of occt-misc.
std::string LargestModel() {
  const std::string corpus = ISODEX_SOURCE_DIR "/../shared/corpus";
  std::ifstream manifest(corpus + "/MANIFEST.tsv");
  std::string best;
  long best_faces = -1;
  if (manifest) {
    std::string line;
    std::getline(manifest, line);
    std::vector<std::string> header = absl::StrSplit(line, '\t');
    const auto col = std::find(header.begin(), header.end(), "faces") - header.begin();
    while (std::getline(manifest, line)) {
      std::vector<std::string> f = absl::StrSplit(line, '\t');
      if (static_cast<size_t>(col) >= f.size()) continue;
      const long faces = std::atol(f[col].c_str());
      if (faces > best_faces && fs::exists(corpus + "/" + f[0])) {
        best_faces = faces;
        best = corpus + "/" + f[0];
      }
    }
    if (!best.empty()) return best;
  }
  uintmax_t best_size = 0;
  for (const auto& e : fs::recursive_directory_iterator("/usr/share/opencascade/data")) {
    const std::string ext = e.path().extension().string();
    if (e.is_regular_file() && (ext == ".brep" || ext == ".step" || ext == ".stp") &&
        e.file_size() > best_size) {
      best_size = e.file_size();
      best = e.path().string();
    }
  }
  return best;
}

TEST_F(ReportTest, LargestCorpusModel) {
  const std::string path = LargestModel();
  ASSERT_FALSE(path.empty());
  cli::PictureOptions options = testing::FastOptions();
  absl::StatusOr<Picture> p = cli::LoadModelPicture(path, options);
  ASSERT_TRUE(p.ok()) << p.status();
  const std::string html = HtmlOf(*p);
  std::cout << path << ": " << p->info.faces.size() << " faces, " << p->mesh.TriangleCount()
            << " triangles (" << p->mesh.empty_faces << " faces without), "
            << p->detection.symmetries.size() << " symmetries, report " << html.size()
            << " bytes\n";
  EXPECT_GT(p->info.faces.size(), 50u);
  EXPECT_LT(p->mesh.empty_faces, static_cast<int>(p->info.faces.size() / 20 + 1));
  absl::StatusOr<nlohmann::json> j = cli::ReportJsonFromHtml(html);
  ASSERT_TRUE(j.ok()) << j.status();
  EXPECT_EQ((*j)["parts"][0]["scene"]["face_colors"].size(), p->info.faces.size());
  EXPECT_TRUE(cli::ReadGlb(cli::WriteGlb(p->info, p->detection, p->mesh, p->scene)).ok());
}

TEST_F(ReportTest, StoredPartIsDrawnFromItsUnchangedSource) {
  const std::string src = *dir_ + "/stored.brep";
  fs::copy_file(*mirror_path_, src, fs::copy_options::overwrite_existing);
  const std::string db = *dir_ + "/parts.db";
  {
    SqliteStoreOptions o;
    absl::StatusOr<std::unique_ptr<SqliteStore>> store = SqliteStore::Open(db, o);
    ASSERT_TRUE(store.ok()) << store.status();
    PartRecord r;
    r.part_id = "pair";
    r.source_path = src;
    r.sha256 = *Sha256OfFile(src);
    r.detector_version = "test";
    r.model = mirror_->info;
    r.detection = mirror_->detection;
    ASSERT_TRUE((*store)->Put(r).ok());
  }
  absl::StatusOr<Picture> p = cli::LoadStoredPicture(db, "pair", testing::FastOptions());
  ASSERT_TRUE(p.ok()) << p.status();
  EXPECT_EQ(p->name, "pair");
  EXPECT_EQ(p->detection.symmetries.size(), mirror_->detection.symmetries.size());
  EXPECT_EQ(p->scene.face_colors, mirror_->scene.face_colors);
  EXPECT_EQ(p->mesh.TriangleCount(), mirror_->mesh.TriangleCount());

  absl::StatusOr<Picture> unknown = cli::LoadStoredPicture(db, "nope", testing::FastOptions());
  EXPECT_EQ(unknown.status().code(), absl::StatusCode::kNotFound);

  { std::ofstream(src, std::ios::app) << "\n"; }  // same geometry, other bytes
  absl::StatusOr<Picture> changed = cli::LoadStoredPicture(db, "pair", testing::FastOptions());
  ASSERT_FALSE(changed.ok());
  EXPECT_EQ(changed.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_TRUE(absl::StrContains(changed.status().message(), "changed")) << changed.status();

  fs::remove(src);
  absl::StatusOr<Picture> gone = cli::LoadStoredPicture(db, "pair", testing::FastOptions());
  ASSERT_FALSE(gone.ok());
  EXPECT_TRUE(absl::StrContains(gone.status().message(), "gone")) << gone.status();
  EXPECT_TRUE(absl::StrContains(gone.status().message(), src)) << gone.status();
}

}  // namespace
}  // namespace isodex

namespace isodex {
namespace {

// --similar: an asymmetric free-form part, a moved copy and its mirror
// image, indexed by `isodex index`; the report of the part shows both
// copies side by side, the mirror image flagged, matched faces coloured.
TEST_F(ReportTest, SimilarShowsTheCopiesAndFlagsTheMirrorImage) {
  const std::string parts = *dir_ + "/similar";
  fs::create_directories(parts);
  const TopoDS_Shape patch = testing::AsymmetricPatch();
  const RigidTransform moved = RigidTransform::Translation(Vec3(80, 10, 5))
                                   .Compose(RigidTransform::Rotation(Vec3::UnitZ(), 0.7));
  testing::WriteShape(patch, parts + "/patch.brep");
  testing::WriteShape(shapes::Transformed(patch, moved), parts + "/patch-moved.brep");
  testing::WriteShape(shapes::Transformed(patch, testing::MirrorX(120)), parts + "/patch-mirror.brep");
  const std::string db = *dir_ + "/similar.db";
  const std::string index = absl::StrCat(ISODEX_BINARY_DIR "/bin/isodex index ", parts, " --db ", db,
                                         " -j 1 --target-points 3000 --pairing-samples 600 > /dev/null");
  ASSERT_EQ(std::system(index.c_str()), 0);
  const std::string out = *dir_ + "/similar.html";
  std::vector<std::string> args = {"report", "patch", "--db", db, "--similar", "-o", out};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  const absl::Status made = cli::RunReport(static_cast<int>(argv.size()), argv.data());
  ASSERT_TRUE(made.ok()) << made;
  absl::StatusOr<nlohmann::json> j = cli::ReportJsonFromHtml(ReadAll(out));
  ASSERT_TRUE(j.ok()) << j.status();
  const nlohmann::json& matches = (*j)["similar"]["matches"];
  ASSERT_GE(matches.size(), 2u);
  EXPECT_EQ((*j)["parts"].size(), matches.size() + 1);
  std::map<std::string, nlohmann::json> by_id;
  for (const auto& m : matches) by_id[m["part_id"].get<std::string>()] = m;
  ASSERT_TRUE(by_id.count("patch-moved") && by_id.count("patch-mirror"));
  EXPECT_FALSE(by_id["patch-moved"]["mirrored"].get<bool>());
  EXPECT_TRUE(by_id["patch-mirror"]["mirrored"].get<bool>());
  for (const auto& [id, m] : by_id) {
    EXPECT_GE(m["matched_faces"].get<int>(), 1) << id;
    // The query's matched face takes the colour its match has.
    const int part = m["part"].get<int>();
    EXPECT_EQ(m["query_face_colors"][0], (*j)["parts"][part]["scene"]["face_colors"][0]) << id;
    EXPECT_NE(m["query_face_colors"][0], cli::kNeutralColor.Hex()) << id;
  }
  // Without --db, --similar is a usage error.
  std::vector<std::string> bad = {"report", *mirror_path_, "--similar", "-o", out};
  std::vector<char*> bad_argv;
  for (std::string& a : bad) bad_argv.push_back(a.data());
  EXPECT_TRUE(
      cli::IsUsageError(cli::RunReport(static_cast<int>(bad_argv.size()), bad_argv.data())));
}

}  // namespace
}  // namespace isodex

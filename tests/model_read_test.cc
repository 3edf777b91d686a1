// Reading models: every real model of occt-misc and ../shared/corpus loads
// and samples or fails with a clear error (in a child process, under a time
// limit); bad inputs each produce the documented error.
#include <gtest/gtest.h>

#include <BRepTools.hxx>
#include <BRepBuilderAPI_MakeEdge.hxx>
#include <TopoDS_Edge.hxx>
#include <TopoDS_Shape.hxx>
#include <unistd.h>
#include <gp_Pnt.hxx>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sys/wait.h>

#include "core/occt/brep_model.h"
#include "eval/models/shapes.h"
#include "tests/util/files.h"

namespace isodex {
namespace {

namespace fs = std::filesystem;

const char kCli[] = ISODEX_BINARY_DIR "/bin/isodex";

struct RunResult {
  int exit_code = -1;  // -1: killed by a signal
  std::string output;  // stdout and stderr
};

RunResult RunCommand(const std::string& command) {
  RunResult r;
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (!pipe) return r;
  std::array<char, 4096> buffer;
  size_t n;
  while ((n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0) r.output.append(buffer.data(), n);
  const int status = pclose(pipe);
  if (WIFEXITED(status)) r.exit_code = WEXITSTATUS(status);
  return r;
}

std::vector<std::string> RealModels() {
  std::vector<std::string> out;
  for (const char* root : {"/usr/share/opencascade/data", ISODEX_SOURCE_DIR "/../shared/corpus"}) {
    std::error_code ec;
    if (!fs::is_directory(root, ec)) continue;
    for (auto it = fs::recursive_directory_iterator(root, ec); it != fs::recursive_directory_iterator();
         it.increment(ec)) {
      if (!it->is_regular_file()) continue;
      std::string ext = it->path().extension().string();
      for (char& c : ext) c = std::tolower(static_cast<unsigned char>(c));
      if (ext == ".step" || ext == ".stp" || ext == ".iges" || ext == ".igs" || ext == ".brep")
        out.push_back(it->path().string());
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

class RealModelTest : public ::testing::TestWithParam<std::string> {};

// Each model in a child process with a time limit: a crash or hang fails
// the test, a clear error message passes (and is printed).
TEST_P(RealModelTest, LoadsAndSamplesOrFailsClearly) {
  const std::string& path = GetParam();
  const RunResult r = RunCommand("timeout 600 " + std::string(kCli) + " inspect --json - '" + path + "'");
  ASSERT_NE(r.exit_code, 124) << path << ": hang (timed out)";
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 1) << path << ": crashed, exit " << r.exit_code
                                                    << "\n" << r.output;
  if (r.exit_code == 1) {
    EXPECT_NE(r.output.find(path), std::string::npos) << "error does not name the file: " << r.output;
    std::cout << "[outcome] " << path << ": error: " << r.output;
  } else {
    EXPECT_NE(r.output.find("\"schema\": \"isodex.inspect/1\""), std::string::npos) << r.output;
    std::cout << "[outcome] " << path << ": ok\n";
  }
}

std::string TestName(const ::testing::TestParamInfo<std::string>& info) {
  std::string name = fs::path(info.param).parent_path().filename().string() + "_" +
                     fs::path(info.param).filename().string();
  for (char& c : name)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return name;
}

INSTANTIATE_TEST_SUITE_P(Data, RealModelTest, ::testing::ValuesIn(RealModels()), TestName);

TEST(RealModelListTest, FindsTheOcctSampleModels) {
  // occt-misc installs 41 STEP/IGES/BREP models; the corpus adds more.
  EXPECT_GE(RealModels().size(), 40u);
}

class BadInputTest : public ::testing::Test {
 protected:
  std::string Write(const std::string& name, const std::string& content) {
    const std::string path = (dir_ / name).string();
    testing::WriteFile(path, content);
    return path;
  }
  // Both the library and the CLI reject `path` with a message naming it and
  // containing `reason`.
  void ExpectRejected(const std::string& path, const std::string& reason) {
    absl::StatusOr<BrepModel> model = BrepModel::Read(path);
    ASSERT_FALSE(model.ok()) << path;
    EXPECT_NE(model.status().message().find(path), std::string::npos) << model.status();
    EXPECT_NE(model.status().message().find(reason), std::string::npos) << model.status();
    const RunResult r = RunCommand(std::string(kCli) + " inspect '" + path + "'");
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_NE(r.output.find(reason), std::string::npos) << r.output;
  }
  const testing::TempDir tmp_{"bad-input"};  // removed after the test
  const fs::path dir_ = tmp_.path();
};

TEST_F(BadInputTest, MissingFile) { ExpectRejected((dir_ / "nope.step").string(), "no such file"); }

TEST_F(BadInputTest, Directory) { ExpectRejected(dir_.string(), "is a directory"); }

// A file written with `content` under `file` is rejected for `reason`.
struct BadContent {
  const char* test_name;
  const char* file;
  std::string content;
  const char* reason;
};

void PrintTo(const BadContent& c, std::ostream* os) { *os << c.file; }

class BadContentTest : public BadInputTest, public ::testing::WithParamInterface<BadContent> {};

TEST_P(BadContentTest, IsRejectedNamingTheFile) {
  ExpectRejected(Write(GetParam().file, GetParam().content), GetParam().reason);
}

INSTANTIATE_TEST_SUITE_P(
    BadInputTest, BadContentTest,
    ::testing::Values(BadContent{"EmptyFile", "empty.step", "", "the file is empty"},
                      BadContent{"UnknownFormat", "notes.txt", "hello, world\n", "unknown format"},
                      BadContent{"GarbageStep", "garbage.step", std::string(2000, '\x07'),
                                 "the content is not step"},
                      BadContent{"GarbageIges", "garbage.iges", "random words\n",
                                 "the content is not iges"},
                      BadContent{"GarbageBrep", "garbage.brep", "\x01\x02\x03 not a brep",
                                 "the content is not brep"},
                      BadContent{"ExtensionAndContentDisagree", "brep-inside.step",
                                 "CASCADE Topology V1, (c) Matra-Datavision\n",
                                 "the extension says step but the content is brep"},
                      BadContent{"BadStepBody", "body.step",
                                 "ISO-10303-21;\nHEADER;\nENDSEC;\nDATA;\n#1=FOO(;\nENDSEC;\n"
                                 "END-ISO-10303-21;\n",
                                 "STEP"}),
    [](const ::testing::TestParamInfo<BadContent>& info) {
      return std::string(info.param.test_name);
    });

TEST_F(BadInputTest, TruncatedStep) {
  absl::StatusOr<std::string> content =
      testing::ReadFile("/usr/share/opencascade/data/step/screw.step");
  ASSERT_TRUE(content.ok()) << content.status();
  ExpectRejected(Write("cut.step", content->substr(0, content->size() / 2)), "truncated STEP");
}

TEST_F(BadInputTest, TruncatedBrep) {
  absl::StatusOr<std::string> content =
      testing::ReadFile("/usr/share/opencascade/data/occ/bottle.brep");
  ASSERT_TRUE(content.ok()) << content.status();
  // Refused by the pre-check (indexer/model_precheck.h) in the CLI, by
  // OpenCASCADE in the library.
  ExpectRejected(Write("cut.brep", content->substr(0, content->size() / 3)),
                 "not a readable OpenCASCADE BREP file");
}

TEST_F(BadInputTest, NoFaces) {
  const std::string path = (dir_ / "edge.brep").string();
  const TopoDS_Shape edge = BRepBuilderAPI_MakeEdge(gp_Pnt(0, 0, 0), gp_Pnt(1, 0, 0)).Edge();
  ASSERT_TRUE(BRepTools::Write(edge, path.c_str()));
  ExpectRejected(path, "contains no faces");
}

TEST_F(BadInputTest, UnreadableFile) {
  const std::string path = Write("locked.step", "ISO-10303-21;\n");
  fs::permissions(path, fs::perms::none);
  if (getuid() == 0) {
    // root reads anything: the permission check cannot fail here, but the
    // content still must be rejected.
    ExpectRejected(path, "truncated STEP");
  } else {
    ExpectRejected(path, "cannot open");
  }
}

TEST(ModelReadTest, ReadsStepIgesAndBrepWithFacesAndAdjacency) {
  for (const char* path : {"/usr/share/opencascade/data/step/screw.step",
                           "/usr/share/opencascade/data/iges/bearing.iges",
                           "/usr/share/opencascade/data/occ/bottle.brep"}) {
    absl::StatusOr<BrepModel> model = BrepModel::Read(path);
    ASSERT_TRUE(model.ok()) << model.status();
    const ModelInfo& info = model->info();
    EXPECT_GT(info.faces.size(), 5u) << path;
    EXPECT_GT(info.adjacency.size(), 0u) << path;
    EXPECT_GT(info.area, 0.0);
    EXPECT_NEAR(info.diagonal, info.bbox.Diagonal(), 1e-12);
    for (size_t i = 0; i < info.faces.size(); ++i) {
      EXPECT_EQ(info.faces[i].index, static_cast<int>(i));
      EXPECT_GT(info.faces[i].area, 0.0);
    }
  }
}

TEST(ModelReadTest, BoxHasSixPlanarFacesTwelveAdjacencies) {
  absl::StatusOr<BrepModel> model = BrepModel::FromShape(shapes::Box(1, 2, 3), "box");
  ASSERT_TRUE(model.ok());
  EXPECT_EQ(model->info().faces.size(), 6u);
  EXPECT_EQ(model->info().adjacency.size(), 12u);
  EXPECT_NEAR(model->info().area, 2 * (2 + 3 + 6), 1e-9);
  for (const FaceInfo& f : model->info().faces) EXPECT_EQ(f.surface, SurfaceType::kPlane);
}

}  // namespace
}  // namespace isodex

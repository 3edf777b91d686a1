// The real-parts regression slice (issue 14): `isodex evaluate-real` on 35
// real models that CI has (the OCCT samples and ../shared/corpus beside
// the clone, no two of the same file), at a coarser detection sampling
// than the default so that it runs in a few minutes on two cores, with the
// levels the current detector reaches as thresholds. A change that loses
// copies, labelled symmetry elements or point groups, or that reports a
// false whole-part generator, fails it. The full development corpus is
// measured by `scripts/eval-tables --only real` (docs/evaluation.md).
#include <gtest/gtest.h>
#include <signal.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "tests/util/cli_process.h"
#include "tests/util/files.h"
#include "tests/util/wait.h"

namespace isodex {
namespace {

constexpr char kOcct[] = "/usr/share/opencascade/data";
constexpr char kCorpus[] = ISODEX_SOURCE_DIR "/../shared/corpus";

// The slice: small and mid-size parts of every kind the two folders hold
// (plates, nuts, screws, appliances, assemblies, free-form faces, a part
// of revolution, a model without faces).
const std::vector<std::string>& SliceModels() {
  static const std::vector<std::string> models = [] {
    std::vector<std::string> m;
    for (const char* f : {"occ/Room.brep",
                          "occ/face.brep",
                          "occ/face1.brep",
                          "occ/face2.brep",
                          "occ/fuse.brep",
                          "occ/mal_ecrou.brep",
                          "occ/mal_tige.brep",
                          "occ/mal_vis.brep",
                          "occ/MAT.brep",
                          "occ/MODERN_Cooker_1_opened.brep",
                          "occ/MODERN_MVCooker_1.brep",
                          "occ/MODERN_Refrigerator_1.brep",
                          "occ/MODERN_Sink_1_opened.brep",
                          "occ/Pump_Nut.brep",
                          "occ/solid.brep",
                          "occ/wedge_ok.brep",
                          "occ/terrain.brep",
                          "occ/Ball.brep",
                          "occ/edge.brep",
                          "occ/CrankArm.brep",
                          "step/screw.step"})
      m.push_back(std::string(kOcct) + "/" + f);
    for (const char* f : {"axom-revolved-sphere.step", "axom-sliced-cylinder.step",
                          "cadquery-red-cube-blue-cylinder.step", "foxtrot-cube-hole.step",
                          "pyocct-shape-names.step", "pythonocc-io1-ug-214-flange.stp",
                          "pythonocc-multiple-shapes-at-root.stp", "occt-cylinder-head.brep",
                          "occt-engine-block.brep", "occt-piston.brep",
                          "o3dv-as1-pe-203-assembly.brep", "pythonocc-eight-cyl.stp",
                          "ocpviewer-profile-4040.step", "pythonocc-sunglasses-lens.igs"})
      m.push_back(std::string(kCorpus) + "/" + f);
    return m;
  }();
  return models;
}

// Runs the slice once; the JSON it wrote.
nlohmann::json RunSlice(const std::string& dir) {
  std::vector<std::string> args = {"evaluate-real"};
  for (const std::string& m : SliceModels()) args.push_back(m);
  args = testing::Concat(args, {"--out", dir + "/out", "-j", "2", "--target-points", "5000",
                                "--label-points", "10000", "--json", dir + "/slice.json"});
  const pid_t pid = testing::SpawnCli(args, dir + "/slice.out", dir + "/slice.err");
  // Minutes on an idle 2-core machine; generous for a loaded one.
  int code = testing::WaitForExit(pid, std::chrono::minutes(25));
  if (code == testing::kStillRunning) {
    ::kill(pid, SIGKILL);
    testing::WaitForExit(pid, std::chrono::seconds(10));
  }
  EXPECT_EQ(code, 0) << "isodex evaluate-real exit " << code << "\n"
                     << testing::ReadAll(dir + "/slice.err");
  std::cout << testing::ReadAll(dir + "/slice.out");
  absl::StatusOr<std::string> text = testing::ReadFile(dir + "/slice.json");
  if (!text.ok()) return nlohmann::json::object();
  return nlohmann::json::parse(*text);
}

TEST(RealSliceTest, CurrentLevelsHold) {
  for (const char* root : {kOcct, kCorpus})
    ASSERT_TRUE(std::filesystem::is_directory(root))
        << root
        << ": the slice's models are missing (the OCCT samples, libocct-data-dev, and "
           "../shared/corpus beside the clone)";
  testing::TempDir dir("real-slice");
  const nlohmann::json j = RunSlice(dir.path());
  ASSERT_TRUE(j.contains("totals"));
  const nlohmann::json& t = j["totals"];
  EXPECT_EQ(t["models"], SliceModels().size());
  // Thresholds: the levels of the current detector (0.8), less about one
  // model's worth (measured: copies 97/99, label recall 73/86, point
  // groups 24/34, no false generator; docs/evaluation.md).
  EXPECT_GE(t["copies"]["fraction"].get<double>(), 0.93) << t["copies"];
  EXPECT_GE(t["label_recall"].get<double>(), 0.80) << t;
  EXPECT_GE(t["point_group_agreement"].get<double>(), 0.67) << t;
  EXPECT_EQ(t["false_generators"], 0) << t;
  // Two models fail a stage: edge.brep has no face (every stage), and the
  // STEP re-export of Ball.brep reads back with half its area (its copies).
  EXPECT_EQ(t["failed_models"], 2) << t;
}

}  // namespace
}  // namespace isodex

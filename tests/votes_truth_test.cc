// Votes on generated B-rep scenes with known symmetries (truth_scenes):
// pairs joining a point with its true image get the true class, and the
// frame orientation picks the true signs.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "core/occt/brep_model.h"
#include "core/occt/sampler.h"
#include "eval/models/model_writer.h"
#include "eval/models/truth_scenes.h"
#include "tests/util/files.h"
#include "core/votes.h"
#include "tests/util/sampled_shape.h"

namespace isodex {
namespace {

struct Tally {
  int true_pairs = 0;
  int right_class = 0;
  int right_linear = 0;  // orientation: R equals the true linear part
};

// A vote joins a point with its true image when T maps a within one net
// spacing of b (or b of a: pairing stores each unordered pair once).
Tally Score(const TruthScene& scene, OrientationMethod method) {
  Tally tally;
  absl::StatusOr<testing::SampledShape> s =
      testing::SampleShape(scene.shape, testing::WithTargetPoints(20000, 3000), scene.name);
  EXPECT_TRUE(s.ok()) << s.status();
  if (!s.ok()) return tally;
  const SampleNet& net = s->net;
  VoteOptions options;
  options.orientation.method = method;
  const ModelInfo& info = s->model.info();
  const std::vector<Vote> votes = ComputeVotesWithin(net, info.centroid, info.diagonal, options);
  for (const Vote& v : votes) {
    const Vec3& pa = net.points[v.a].position;
    const Vec3& pb = net.points[v.b].position;
    for (const TrueSymmetry& t : scene.symmetries) {
      const bool forward = (t.transform.Apply(pa) - pb).norm() <= net.spacing;
      const bool backward = (t.transform.Apply(pb) - pa).norm() <= net.spacing;
      if (!forward && !backward) continue;
      ++tally.true_pairs;
      tally.right_class += v.params.cls == t.cls;
      const Mat3 truth = forward ? t.transform.rotation : Mat3(t.transform.rotation.transpose());
      tally.right_linear += (v.transform.rotation - truth).norm() < 0.2;
      break;
    }
  }
  return tally;
}

TEST(VotesTruthTest, TruePairsGetTheTrueClassAndOrientation) {
  SceneOptions options;
  options.approximate = false;
  options.negatives = false;
  options.flipped = false;
  options.flipped_step = false;
  const OrientationMethod methods[] = {OrientationMethod::kCombined,
                                       OrientationMethod::kCurvatureRing,
                                       OrientationMethod::kGeometric};
  const char* names[] = {"combined (default)", "ring (paper)", "geometric"};
  Tally total[3];
  for (const TruthScene& scene : MakeTruthScenes(options)) {
    for (int m = 0; m < 3; ++m) {
      const Tally t = Score(scene, methods[m]);
      if (m == 0) {
        EXPECT_GT(t.true_pairs, 20) << scene.name;
        std::cout << scene.name << ": true pairs " << t.true_pairs << ", class "
                  << static_cast<double>(t.right_class) / std::max(1, t.true_pairs)
                  << ", orientation "
                  << static_cast<double>(t.right_linear) / std::max(1, t.true_pairs) << "\n";
      }
      total[m].true_pairs += t.true_pairs;
      total[m].right_class += t.right_class;
      total[m].right_linear += t.right_linear;
    }
  }
  for (int m = 0; m < 3; ++m)
    std::cout << "[rates] " << names[m] << ": true pairs " << total[m].true_pairs << ", class "
              << static_cast<double>(total[m].right_class) / total[m].true_pairs
              << ", orientation "
              << static_cast<double>(total[m].right_linear) / total[m].true_pairs << "\n";
  // The default: classes right on >= 90% of true pairs, orientation on
  // >= 95%; the paper's ring method at least at the 0.9 floor.
  EXPECT_GE(static_cast<double>(total[0].right_class) / total[0].true_pairs, 0.9);
  EXPECT_GE(static_cast<double>(total[0].right_linear) / total[0].true_pairs, 0.95);
  EXPECT_GE(static_cast<double>(total[1].right_linear) / total[1].true_pairs, 0.9);
  EXPECT_GE(static_cast<double>(total[2].right_linear) / total[2].true_pairs, 0.9);
}

// Copies whose normals point the other way (issue 14, item 3): the faces
// are sheets, so their normals' signs are arbitrary, and the pairs of a
// point with its true image still vote, with the true class and linear
// part, on every true transform. (Before pairing tried flipped
// signatures, a mirrored copy turned over gave no such votes.)
// How many votes land on each true transform of `scene` (right class and
// linear part), from its net.
std::vector<int> VotesOnTruth(const TruthScene& scene, const SampleNet& net,
                              const ModelInfo& info) {
  const std::vector<Vote> votes = ComputeVotesWithin(net, info.centroid, info.diagonal, {});
  std::vector<int> out;
  for (const TrueSymmetry& t : scene.symmetries) {
    int on_truth = 0;
    for (const Vote& v : votes) {
      const Vec3& pa = net.points[v.a].position;
      const Vec3& pb = net.points[v.b].position;
      const bool forward = (t.transform.Apply(pa) - pb).norm() <= net.spacing;
      const bool backward = (t.transform.Apply(pb) - pa).norm() <= net.spacing;
      if (!forward && !backward) continue;
      const Mat3 truth = forward ? t.transform.rotation : Mat3(t.transform.rotation.transpose());
      on_truth += v.params.cls == t.cls && (v.transform.rotation - truth).norm() < 0.2;
    }
    out.push_back(on_truth);
  }
  return out;
}

TEST(VotesTruthTest, FlippedCopiesVoteOnEveryTrueTransform) {
  SceneOptions options;
  options.exact = false;
  options.approximate = false;
  options.negatives = false;
  options.flipped = true;
  options.flipped_step = false;
  int scenes = 0;
  for (const TruthScene& scene : MakeTruthScenes(options)) {
    ASSERT_TRUE(scene.flipped) << scene.name;
    ++scenes;
    absl::StatusOr<testing::SampledShape> s =
        testing::SampleShape(scene.shape, testing::WithTargetPoints(20000, 3000), scene.name);
    ASSERT_TRUE(s.ok()) << s.status();
    for (const SamplePoint& p : s->net.points) ASSERT_FALSE(p.oriented) << scene.name;
    const std::vector<int> on_truth = VotesOnTruth(scene, s->net, s->model.info());
    for (size_t k = 0; k < on_truth.size(); ++k)
      EXPECT_GT(on_truth[k], 20) << scene.name << " symmetry " << k;
  }
  EXPECT_EQ(scenes, 16);
}

// The same through a STEP round trip (issue 14, item 3): the flipped
// scenes of their own patches written as STEP by OpenCASCADE's writer and
// read back as a user's file would be, their faces still unoriented
// sheets, vote on every true transform.
TEST(VotesTruthTest, FlippedCopiesReadBackFromStepVoteOnEveryTrueTransform) {
  SceneOptions options;
  options.exact = false;
  options.approximate = false;
  options.negatives = false;
  options.flipped = false;
  options.flipped_step = true;
  testing::TempDir dir("flipstep");
  int scenes = 0;
  for (const TruthScene& scene : MakeTruthScenes(options)) {
    ASSERT_TRUE(scene.flipped && scene.step) << scene.name;
    ++scenes;
    const std::string path = dir.path() + "/" + scene.name + ".step";
    ASSERT_TRUE(WriteModelFile(scene.shape, ModelFormat::kStep, path).ok()) << path;
    absl::StatusOr<BrepModel> model = BrepModel::Read(path);
    ASSERT_TRUE(model.ok()) << model.status();
    absl::StatusOr<SampleNet> net = SampleModel(*model, testing::WithTargetPoints(20000, 3000));
    ASSERT_TRUE(net.ok()) << net.status();
    for (const SamplePoint& p : net->points) ASSERT_FALSE(p.oriented) << scene.name;
    const std::vector<int> on_truth = VotesOnTruth(scene, *net, model->info());
    for (size_t k = 0; k < on_truth.size(); ++k)
      EXPECT_GT(on_truth[k], 20) << scene.name << " symmetry " << k;
  }
  EXPECT_EQ(scenes, 16);
}

}  // namespace
}  // namespace isodex

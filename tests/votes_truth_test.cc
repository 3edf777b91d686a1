// Votes on generated B-rep scenes with known symmetries (truth_scenes):
// pairs joining a point with its true image get the true class, and the
// frame orientation picks the true signs.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "core/occt/brep_model.h"
#include "core/occt/sampler.h"
#include "core/occt/truth_scenes.h"
#include "core/votes.h"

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
  absl::StatusOr<BrepModel> model = BrepModel::FromShape(scene.shape, scene.name);
  EXPECT_TRUE(model.ok());
  SamplingOptions sampling;
  sampling.target_points = 20000;
  sampling.pairing_samples = 3000;
  absl::StatusOr<SampleNet> net = SampleModel(*model, sampling);
  EXPECT_TRUE(net.ok());
  VoteOptions options;
  options.orientation.method = method;
  const ModelInfo& info = model->info();
  const std::vector<Vote> votes = ComputeVotesWithin(*net, info.centroid, info.diagonal, options);
  for (const Vote& v : votes) {
    const Vec3& pa = net->points[v.a].position;
    const Vec3& pb = net->points[v.b].position;
    for (const TrueSymmetry& t : scene.symmetries) {
      const bool forward = (t.transform.Apply(pa) - pb).norm() <= net->spacing;
      const bool backward = (t.transform.Apply(pb) - pa).norm() <= net->spacing;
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
  Tally total_geo, total_ring;
  for (const TruthScene& scene : MakeTruthScenes(options)) {
    const Tally g = Score(scene, OrientationMethod::kGeometric);
    const Tally r = Score(scene, OrientationMethod::kCurvatureRing);
    std::cout << scene.name << ": true pairs " << g.true_pairs << ", class "
              << static_cast<double>(g.right_class) / std::max(1, g.true_pairs)
              << ", orientation geometric "
              << static_cast<double>(g.right_linear) / std::max(1, g.true_pairs) << ", ring "
              << static_cast<double>(r.right_linear) / std::max(1, r.true_pairs) << "\n";
    EXPECT_GT(g.true_pairs, 20) << scene.name;
    for (Tally* t : {&total_geo, &total_ring}) {
      const Tally& s = t == &total_geo ? g : r;
      t->true_pairs += s.true_pairs;
      t->right_class += s.right_class;
      t->right_linear += s.right_linear;
    }
  }
  const double class_rate = static_cast<double>(total_geo.right_class) / total_geo.true_pairs;
  const double geo_rate = static_cast<double>(total_geo.right_linear) / total_geo.true_pairs;
  const double ring_rate = static_cast<double>(total_ring.right_linear) / total_ring.true_pairs;
  std::cout << "[rates] true pairs " << total_geo.true_pairs << ", class " << class_rate
            << ", orientation geometric " << geo_rate << ", ring " << ring_rate << "\n";
  EXPECT_GE(class_rate, 0.9);
  EXPECT_GE(geo_rate, 0.9);
}

}  // namespace
}  // namespace isodex

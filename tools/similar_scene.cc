#include "tools/similar_scene.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>

namespace isodex::cli {
namespace {

// HSL (h in degrees, s and l in [0, 1]) to RGB.
Rgb Hsl(double h, double s, double l) {
  const double c = (1 - std::abs(2 * l - 1)) * s;
  const double hp = std::fmod(h, 360.0) / 60.0;
  const double x = c * (1 - std::abs(std::fmod(hp, 2.0) - 1));
  double r = 0, g = 0, b = 0;
  if (hp < 1) r = c, g = x;
  else if (hp < 2) r = x, g = c;
  else if (hp < 3) g = c, b = x;
  else if (hp < 4) g = x, b = c;
  else if (hp < 5) r = x, b = c;
  else r = c, b = x;
  const double m = l - c / 2;
  auto byte = [&](double v) {
    return static_cast<uint8_t>(std::clamp(std::lround(255 * (v + m)), 0L, 255L));
  };
  return {byte(r), byte(g), byte(b)};
}

}  // namespace

Rgb PositionColor(const Vec3& p, const Box3& box) {
  const Vec3 size = (box.max - box.min).cwiseMax(Vec3::Constant(1e-12));
  std::array<int, 3> axes = {0, 1, 2};
  std::sort(axes.begin(), axes.end(), [&](int a, int b) { return size[a] > size[b]; });
  auto at = [&](int k) {
    const int a = axes[k];
    return std::clamp((p[a] - box.min[a]) / size[a], 0.0, 1.0);
  };
  return Hsl(10 + 290 * at(0), 0.85 - 0.3 * at(2), 0.36 + 0.3 * at(1));
}

MatchColors ColorMatch(const SimilarResult& r, const std::vector<Vec3>& query_centroids,
                       const Box3& query_box, const std::vector<Vec3>& candidate_centroids) {
  const int32_t nq = static_cast<int32_t>(query_centroids.size());
  const int32_t nc = static_cast<int32_t>(candidate_centroids.size());
  MatchColors out;
  out.query.assign(nq, kNeutralColor);
  out.candidate.assign(nc, kNeutralColor);
  for (const FaceMatch& m : r.matches) {
    std::vector<int32_t> qf;
    for (int32_t f : m.query_faces)
      if (f >= 0 && f < nq) qf.push_back(f);
    if (qf.empty()) continue;
    for (int32_t f : qf) out.query[f] = PositionColor(query_centroids[f], query_box);
    for (int32_t g : m.candidate_faces) {
      if (g < 0 || g >= nc) continue;
      int32_t best = qf[0];
      double best_d = 1e300;
      for (int32_t f : qf) {
        const double d = (r.transform.Apply(query_centroids[f]) - candidate_centroids[g]).norm();
        if (d < best_d) best_d = d, best = f;
      }
      if (out.candidate[g] == kNeutralColor) ++out.matched_faces;
      out.candidate[g] = out.query[best];
    }
  }
  return out;
}

RigidTransform DisplayPose(const SimilarResult& r, const Box3& query_box) {
  const RigidTransform back = r.transform.Inverse();
  if (r.transform.rotation.determinant() >= 0) return back;
  const Vec3 center = query_box.IsEmpty() ? Vec3::Zero() : query_box.Center();
  return RigidTransform::Mirror(Vec3::UnitX(), center).Compose(back);
}

nlohmann::json PoseJson(const RigidTransform& t) {
  nlohmann::json m = nlohmann::json::array();
  for (int col = 0; col < 4; ++col)
    for (int row = 0; row < 4; ++row) {
      if (col < 3) m.push_back(row < 3 ? t.rotation(row, col) : 0.0);
      else m.push_back(row < 3 ? t.translation[row] : 1.0);
    }
  return m;
}

}  // namespace isodex::cli

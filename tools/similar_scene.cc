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

namespace {

double TriangleArea(const FaceMesh& m) {
  double area = 0;
  for (const auto& t : m.triangles) {
    const Vec3 a = m.positions[t[0]].cast<double>(), b = m.positions[t[1]].cast<double>(),
               c = m.positions[t[2]].cast<double>();
    area += 0.5 * (b - a).cross(c - a).norm();
  }
  return area;
}

// The face of `to` (among `candidates`) whose centroid is nearest to
// `point` within `tolerance`, preferring faces of about `area` (within 5%);
// -1 when none is that near.
int32_t Counterpart(const Vec3& point, double area, const FacePoints& to,
                    const std::vector<int32_t>& candidates, double tolerance) {
  int32_t best = -1;
  double best_d = tolerance;
  bool best_alike = false;
  for (int32_t g : candidates) {
    if (g < 0 || g >= static_cast<int32_t>(to.centroids.size())) continue;
    const double d = (to.centroids[g] - point).norm();
    const bool alike = std::abs(to.areas[g] - area) <= 0.05 * std::max(area, to.areas[g]);
    if (d > tolerance || (best_alike && !alike)) continue;
    if ((alike && !best_alike) || d < best_d) best = g, best_d = d, best_alike = alike;
  }
  return best;
}

}  // namespace

FacePoints FacePointsOf(const ModelMesh& mesh, const Vec3& fallback) {
  FacePoints out;
  out.centroids = FaceCentroids(mesh, fallback);
  for (const FaceMesh& f : mesh.faces) out.areas.push_back(TriangleArea(f));
  return out;
}

MatchColors ColorMatch(const SimilarResult& r, const FacePoints& query, const Box3& query_box,
                       const FacePoints& candidate) {
  const int32_t nq = static_cast<int32_t>(query.centroids.size());
  const int32_t nc = static_cast<int32_t>(candidate.centroids.size());
  MatchColors out;
  out.query.assign(nq, kNeutralColor);
  out.candidate.assign(nc, kNeutralColor);
  // The query in the candidate's frame.
  FacePoints mapped = query;
  for (Vec3& c : mapped.centroids) c = r.transform.Apply(c);
  std::vector<int32_t> all_query(nq);
  for (int32_t f = 0; f < nq; ++f) all_query[f] = f;
  const double tolerance = kMatchTolerance * query_box.Diagonal();
  for (const FaceMatch& m : r.matches) {
    for (int32_t g : m.candidate_faces) {
      if (g < 0 || g >= nc) continue;
      const int32_t f =
          Counterpart(candidate.centroids[g], candidate.areas[g], mapped, all_query, tolerance);
      if (f < 0) continue;
      if (out.candidate[g] == kNeutralColor) ++out.matched_faces;
      out.candidate[g] = out.query[f] = PositionColor(query.centroids[f], query_box);
    }
    // A query face is coloured when a matched candidate face answers it.
    for (int32_t f : m.query_faces)
      if (f >= 0 && f < nq &&
          Counterpart(mapped.centroids[f], mapped.areas[f], candidate, m.candidate_faces,
                      tolerance) >= 0)
        out.query[f] = PositionColor(query.centroids[f], query_box);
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

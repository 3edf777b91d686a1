#include "eval/symmetry_candidates.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/isometry.h"

namespace isodex {
namespace {

double Radians(double deg) { return deg * 3.14159265358979323846 / 180.0; }

// Principal axes of the area inertia (second moment about the centroid)
// of the samples, columns of the result.
Mat3 PrincipalAxes(const SampleNet& net, const Vec3& centroid) {
  Mat3 m = Mat3::Zero();
  for (const SamplePoint& p : net.points) {
    const Vec3 r = p.position - centroid;
    m += p.area * r * r.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Mat3> eig(m);
  return eig.eigenvectors();
}

// Directions of the faces, weighted by area: normals of planar faces
// (their samples' mean normal), axes and extrusion directions of their
// surfaces, then the directions from the centroid to each revolution
// surface's axis (the foot of the perpendicular: a bolt hole's axis lies in
// a mirror plane and on a half-turn axis of a flange) and to each face's
// centroid (of its samples), when farther than 1% of the diagonal. The
// exact (B-rep) directions come first so that they represent their
// cluster.
DirectionSet FaceDirections(const SampleNet& net, const ModelInfo& info,
                            const LabelOptions& options) {
  DirectionSet out(options.dedup_angle_deg);
  const double near = 0.01 * info.diagonal;
  const int32_t sampled = static_cast<int32_t>(net.face_first.size());
  for (const FaceInfo& f : info.faces) {
    if (f.surface == SurfaceType::kPlane && f.index < sampled) {
      Vec3 sum = Vec3::Zero();
      const int32_t first = net.face_first[f.index];
      for (int32_t i = first; i < first + net.face_count[f.index]; ++i)
        sum += net.points[i].area * net.points[i].normal;
      out.Add(sum, f.area);
    }
    if (f.revolution_surface) {
      out.Add(f.axis_direction, f.area);
      const Vec3 a = f.axis_direction.normalized();
      const Vec3 foot = f.axis_point + (info.centroid - f.axis_point).dot(a) * a;
      if ((foot - info.centroid).norm() > near) out.Add(foot - info.centroid, f.area);
    }
    if (f.extrusion_surface) out.Add(f.extrusion_direction, f.area);
  }
  for (const FaceInfo& f : info.faces) {
    if (f.index >= sampled || net.face_count[f.index] == 0) continue;
    Vec3 sum = Vec3::Zero();
    double area = 0.0;
    const int32_t first = net.face_first[f.index];
    for (int32_t i = first; i < first + net.face_count[f.index]; ++i) {
      sum += net.points[i].area * net.points[i].position;
      area += net.points[i].area;
    }
    if (!(area > 0.0)) continue;
    const Vec3 u = sum / area - info.centroid;
    if (u.norm() > near) out.Add(u, f.area);
  }
  return out;
}

}  // namespace

DirectionSet::DirectionSet(double dedup_deg) : cos_(std::cos(Radians(dedup_deg))) {}

int32_t DirectionSet::Add(const Vec3& d, double weight) {
  const double norm = d.norm();
  if (!(norm > 1e-9)) return -1;
  const Vec3 u = CanonicalDirection(d / norm);
  for (size_t i = 0; i < dirs_.size(); ++i)
    if (std::abs(dirs_[i].dot(u)) >= cos_) {
      weights_[i] += weight;
      return static_cast<int32_t>(i);
    }
  dirs_.push_back(u);
  weights_.push_back(weight);
  return static_cast<int32_t>(dirs_.size()) - 1;
}

int32_t DirectionSet::Find(const Vec3& d) const {
  const double norm = d.norm();
  if (!(norm > 1e-9)) return -1;
  const Vec3 u = d / norm;
  for (size_t i = 0; i < dirs_.size(); ++i)
    if (std::abs(dirs_[i].dot(u)) >= cos_) return static_cast<int32_t>(i);
  return -1;
}

std::vector<Vec3> DirectionSet::ByWeight() const {
  std::vector<int32_t> idx(dirs_.size());
  std::iota(idx.begin(), idx.end(), 0);
  std::stable_sort(idx.begin(), idx.end(),
                   [&](int32_t a, int32_t b) { return weights_[a] > weights_[b]; });
  std::vector<Vec3> out;
  for (int32_t i : idx) out.push_back(dirs_[i]);
  return out;
}

std::vector<Vec3> CandidateDirections(const SampleNet& net, const ModelInfo& info,
                                      const LabelOptions& options) {
  const Mat3 principal = PrincipalAxes(net, info.centroid);
  std::vector<Vec3> faces = FaceDirections(net, info, options).ByWeight();
  if (static_cast<int32_t>(faces.size()) > options.max_face_directions)
    faces.resize(options.max_face_directions);
  // Face directions first: they are exact, the principal axes only as
  // good as the sampling, and the first of two close directions is kept.
  DirectionSet out(options.dedup_angle_deg);
  std::vector<Vec3> pair_set, cross_set;
  for (size_t i = 0; i < faces.size(); ++i) {
    out.Add(faces[i]);
    if (static_cast<int32_t>(i) < options.pair_directions) pair_set.push_back(faces[i]);
    if (i < 3) cross_set.push_back(faces[i]);
  }
  for (int c = 0; c < 3; ++c) {
    out.Add(principal.col(c));
    pair_set.push_back(principal.col(c));
    cross_set.push_back(principal.col(c));
  }
  // Products of (nearly) parallel directions are noise: skipped.
  const double cos_parallel = std::cos(Radians(options.dedup_angle_deg));
  for (size_t i = 0; i < pair_set.size(); ++i)
    for (size_t j = i + 1; j < pair_set.size(); ++j) {
      const Vec3& a = pair_set[i];
      const Vec3 b = a.dot(pair_set[j]) < 0 ? Vec3(-pair_set[j]) : pair_set[j];
      if (a.dot(b) >= cos_parallel) continue;
      out.Add(a.cross(b));
      out.Add(a + b);
      out.Add(a - b);
    }
  for (const Vec3& a : cross_set)
    for (const Vec3& b : faces)
      if (std::abs(a.dot(b)) < cos_parallel) out.Add(a.cross(b));
  return out.dirs();
}

}  // namespace isodex

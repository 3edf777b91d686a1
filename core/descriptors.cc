#include "core/descriptors.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>

namespace isodex {
namespace {

bool IsFlat(const SamplePoint& p) {
  return std::abs(p.k1) <= kFlatCurvature && std::abs(p.k2) <= kFlatCurvature;
}

// Shape index in [-1, 1] (umbilic points: +-1 by the sign of the curvature).
double ShapeIndex(const SamplePoint& p) {
  const double d = p.k1 - p.k2;
  const double s = p.k1 + p.k2;
  if (d <= 1e-12) return s >= 0 ? 1.0 : -1.0;
  return (2.0 / M_PI) * std::atan(s / d);
}

int Bin(double x, double lo, double hi, int bins) {
  const int b = static_cast<int>(std::floor((x - lo) / (hi - lo) * bins));
  return std::clamp(b, 0, bins - 1);
}

// 0.5 ln of the principal extents of weighted points (3 values).
void Extents(const std::vector<Vec3>& pts, const std::vector<double>& w, float* out) {
  double total = 0.0;
  Vec3 mean = Vec3::Zero();
  for (size_t i = 0; i < pts.size(); ++i) {
    mean += w[i] * pts[i];
    total += w[i];
  }
  if (pts.size() < 2 || !(total > 0)) {
    for (int k = 0; k < 3; ++k) out[k] = 0.0f;
    return;
  }
  mean /= total;
  Mat3 cov = Mat3::Zero();
  for (size_t i = 0; i < pts.size(); ++i) {
    const Vec3 d = pts[i] - mean;
    cov += w[i] * d * d.transpose();
  }
  cov /= total;
  Eigen::SelfAdjointEigenSolver<Mat3> es(cov, Eigen::EigenvaluesOnly);
  const Vec3 ev = es.eigenvalues();  // increasing
  for (int k = 0; k < 3; ++k)
    out[k] = static_cast<float>(0.5 * std::log(std::sqrt(std::max(ev(2 - k), 0.0)) + 1e-3));
}

}  // namespace

Descriptors ComputeDescriptors(const SampleNet& net, const ModelInfo& info) {
  const int nf = static_cast<int>(info.faces.size());
  std::vector<int> count(nf, 0);
  for (const SamplePoint& p : net.points)
    if (p.face >= 0 && p.face < nf) ++count[p.face];
  std::vector<double> weight(nf, 0.0);
  for (int f = 0; f < nf; ++f)
    if (count[f] > 0) weight[f] = info.faces[f].area / count[f];

  // A face whose normal's sign is arbitrary (SamplePoint::oriented false)
  // counts with the normal that makes its mean curvature >= 0: the same
  // choice for the face and for its copy with the normal the other way.
  std::vector<double> mean_curvature(nf, 0.0);
  for (const SamplePoint& p : net.points)
    if (!p.oriented && p.face >= 0 && p.face < nf) mean_curvature[p.face] += p.k1 + p.k2;
  const auto canonical = [&](const SamplePoint& p) {
    SamplePoint q = p;
    if (!p.oriented && p.face >= 0 && p.face < nf && mean_curvature[p.face] < 0) {
      q.k1 = -p.k2;
      q.k2 = -p.k1;
    }
    return q;
  };

  Descriptors d;
  d.global.assign(kGlobalDescriptorDims, 0.0f);
  std::vector<double> g(kGlobalDescriptorDims, 0.0);
  double sampled_area = 0.0;
  std::vector<Vec3> all_pts;
  std::vector<double> all_w;
  all_pts.reserve(net.points.size());
  all_w.reserve(net.points.size());
  std::vector<std::vector<Vec3>> face_pts(nf);
  std::vector<std::vector<double>> face_w(nf);
  std::vector<std::vector<double>> face_acc(nf, std::vector<double>(7, 0.0));  // k1, k2, 5 bins
  for (const SamplePoint& raw : net.points) {
    if (raw.face < 0 || raw.face >= nf) continue;
    const SamplePoint p = canonical(raw);
    const double w = weight[p.face];
    sampled_area += w;
    all_pts.push_back(p.position);
    all_w.push_back(w);
    face_pts[p.face].push_back(p.position);
    face_w[p.face].push_back(w);
    std::vector<double>& fa = face_acc[p.face];
    fa[0] += w * p.k1;
    fa[1] += w * p.k2;
    if (IsFlat(p)) {
      g[8] += w;
      fa[2 + 4] += w;
    } else {
      const double s = ShapeIndex(p);
      g[Bin(s, -1.0, 1.0, 8)] += w;
      fa[2 + Bin(s, -1.0, 1.0, 4)] += w;
      const double c = std::sqrt(0.5 * (p.k1 * p.k1 + p.k2 * p.k2));
      g[9 + Bin(std::log10(c), -3.0, 0.0, 6)] += w;
    }
  }
  if (sampled_area > 0)
    for (int k = 0; k < 15; ++k) g[k] /= sampled_area;
  if (info.area > 0)
    for (const FaceInfo& f : info.faces) g[15 + static_cast<int>(f.surface)] += f.area / info.area;
  g[26] = 0.5 * std::log(std::max(info.area, 1e-6));
  g[30] = 0.5 * std::log(1.0 + nf);
  for (int k = 0; k < kGlobalDescriptorDims; ++k) d.global[k] = static_cast<float>(g[k]);
  Extents(all_pts, all_w, &d.global[27]);

  d.per_face.assign(nf, std::vector<float>(kFaceDescriptorDims, 0.0f));
  for (int f = 0; f < nf; ++f) {
    std::vector<float>& v = d.per_face[f];
    v[static_cast<int>(info.faces[f].surface)] = 0.5f;
    v[11] = static_cast<float>(0.5 * std::log(std::max(info.faces[f].area, 1e-6)));
    if (count[f] == 0) continue;
    Extents(face_pts[f], face_w[f], &v[12]);
    const double area = weight[f] * count[f];
    const std::vector<double>& fa = face_acc[f];
    if (!(area > 0)) continue;
    v[15] = static_cast<float>(0.3 * std::asinh(50.0 * fa[0] / area));
    v[16] = static_cast<float>(0.3 * std::asinh(50.0 * fa[1] / area));
    for (int k = 0; k < 5; ++k) v[17 + k] = static_cast<float>(fa[2 + k] / area);
  }
  return d;
}

}  // namespace isodex

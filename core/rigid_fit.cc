#include "core/rigid_fit.h"

#include <cassert>

#include <Eigen/Eigenvalues>

namespace isodex {
namespace {

// Translation: the mean offset (exact least squares).
RigidTransform FitTranslation(const std::vector<Vec3>& src,
                              const std::vector<Vec3>& dst, double count) {
  RigidTransform out;
  for (size_t i = 0; i < src.size(); ++i) out.translation += dst[i] - src[i];
  out.translation /= count;
  return out;
}

// Reflection: the least-squares mirror, in closed form.
RigidTransform FitMirror(const std::vector<Vec3>& src,
                         const std::vector<Vec3>& dst, double count) {
  // With u = x - y and w = (x + y) / 2, |M(x) - y|^2 for the mirror
  // m.x = d is |u|^2 - (m.u)^2 + 4 (m.w - d)^2: d = mean(m.w) and m the
  // eigenvector of 4 Cov(w) - sum u u^T of least eigenvalue.
  Vec3 mean_w = Vec3::Zero();
  for (size_t i = 0; i < src.size(); ++i) mean_w += 0.5 * (src[i] + dst[i]);
  mean_w /= count;
  Mat3 cost = Mat3::Zero();
  for (size_t i = 0; i < src.size(); ++i) {
    const Vec3 u = src[i] - dst[i];
    const Vec3 w = 0.5 * (src[i] + dst[i]) - mean_w;
    cost += 4.0 * w * w.transpose() - u * u.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Mat3> eigen(cost);
  const Vec3 m = eigen.eigenvectors().col(0).normalized();
  RigidTransform out;
  out.rotation = MirrorMatrix(m);
  out.translation = 2.0 * mean_w.dot(m) * m;
  return out;
}

// Glide reflection: the least-squares mirror with a free shift.
RigidTransform FitGlideReflection(const std::vector<Vec3>& src,
                                  const std::vector<Vec3>& dst, double count) {
  // R = I - 2 m m^T with t free: on the centred points, |R x - y|^2
  // sums to const + 4 m^T sym(sum x y^T) m, so m is the least
  // eigenvector of sym(sum x y^T) and t = mean(y) - R mean(x).
  Vec3 mean_x = Vec3::Zero(), mean_y = Vec3::Zero();
  for (size_t i = 0; i < src.size(); ++i) {
    mean_x += src[i];
    mean_y += dst[i];
  }
  mean_x /= count;
  mean_y /= count;
  Mat3 cross = Mat3::Zero();
  for (size_t i = 0; i < src.size(); ++i)
    cross += (src[i] - mean_x) * (dst[i] - mean_y).transpose();
  const Eigen::SelfAdjointEigenSolver<Mat3> eigen(
      Mat3(0.5 * (cross + cross.transpose())));
  const Vec3 m = eigen.eigenvectors().col(0).normalized();
  RigidTransform out;
  out.rotation = MirrorMatrix(m);
  out.translation = mean_y - out.rotation * mean_x;
  return out;
}

// Rotation: FitRigid with a screw's shift along the axis dropped.
RigidTransform FitRotation(const std::vector<Vec3>& src,
                           const std::vector<Vec3>& dst, const Vec3& reference,
                           double diagonal, const ClassifyOptions& options) {
  // For the fitted R the least-squares t is t* = mean(y) - R mean(x);
  // a rotation's t is normal to the axis: t* projected.
  const RigidTransform fit = FitRigid(src, dst, false);
  IsometryParams p = ClassifyIsometry(fit, reference, diagonal, options);
  if (p.cls != IsometryClass::kScrew) return fit;
  p.cls = IsometryClass::kRotation;
  p.translation = Vec3::Zero();
  return TransformFromParams(p);
}

}  // namespace

RigidTransform FitRigidInClass(const std::vector<Vec3>& src,
                               const std::vector<Vec3>& dst, IsometryClass cls,
                               const Vec3& reference, double diagonal,
                               const ClassifyOptions& options) {
  assert(src.size() == dst.size());
  if (src.empty()) return RigidTransform{};
  const double count = static_cast<double>(src.size());
  switch (cls) {
    case IsometryClass::kTranslation:
      return FitTranslation(src, dst, count);
    case IsometryClass::kReflection:
      return FitMirror(src, dst, count);
    case IsometryClass::kGlideReflection:
      return FitGlideReflection(src, dst, count);
    case IsometryClass::kRotation:
      return FitRotation(src, dst, reference, diagonal, options);
    default:
      return FitRigid(src, dst, IsIndirect(cls));
  }
}

}  // namespace isodex

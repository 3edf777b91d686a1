#include "core/isometry.h"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cassert>
#include <cmath>

namespace isodex {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Axis and angle of a rotation matrix, angle in [0, pi]. `complement` is
// pi - angle computed without cancellation (needed near half-turns).
struct AxisAngle {
  Vec3 axis = Vec3::UnitZ();  // arbitrary (+z) when angle == 0
  double angle = 0.0;
  double complement = kPi;
};

// Through Eigen's quaternion conversion (Shepperd's method): accurate for
// tiny angles (axis from the skew part) and near pi (from the diagonal).
AxisAngle RotationAxisAngle(const Mat3& r) {
  Eigen::Quaterniond q(r);
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();  // half-angle in [0, pi/2]
  AxisAngle out;
  const double s = q.vec().norm();
  if (s == 0.0) return out;
  out.axis = q.vec() / s;
  out.angle = 2.0 * std::atan2(s, q.w());
  out.complement = 2.0 * std::atan2(q.w(), s);
  return out;
}

// The point c in the plane through the origin normal to unit `axis` with
// (I - Rot(axis, angle)) c = t_perp (t_perp normal to axis, angle in (0, pi]):
// c = (t_perp + cot(angle/2) axis x t_perp) / 2.
Vec3 InPlaneFixedPoint(const Vec3& axis, double angle, const Vec3& t_perp) {
  const double half = 0.5 * angle;
  const double cot_half = std::cos(half) / std::sin(half);
  return 0.5 * (t_perp + cot_half * axis.cross(t_perp));
}

IsometryParams ClassifyDirect(const Mat3& r, const Vec3& t,
                              const Vec3& reference, double shift_tol,
                              const ClassifyOptions& options) {
  IsometryParams p;
  const AxisAngle aa = RotationAxisAngle(r);
  // No rotation: identity or translation.
  if (aa.angle <= options.zero_angle) {
    if (t.norm() <= shift_tol) return p;  // identity
    p.cls = IsometryClass::kTranslation;
    p.translation = t;
    return p;
  }
  // Half-turn: (a, pi) and (-a, pi) coincide, so the sign rule decides.
  Vec3 axis = aa.axis;
  double angle = aa.angle;
  if (aa.complement <= options.zero_angle) {
    angle = kPi;
    axis = CanonicalDirection(axis);
  }
  // Split t along/across the axis; the axis point solves (I - R) c = t_perp
  // (with the unsnapped angle: the true axis of R even near a half-turn).
  const double along = t.dot(axis);
  const Vec3 t_perp = t - along * axis;
  Vec3 c = InPlaneFixedPoint(aa.axis, aa.angle, t_perp);
  c += (reference - c).dot(axis) * axis;
  p.axis_point = c;
  p.axis_direction = axis;
  p.angle = angle;
  if (std::abs(along) <= shift_tol) {
    p.cls = IsometryClass::kRotation;
  } else {
    p.cls = IsometryClass::kScrew;
    p.translation = along * axis;
  }
  return p;
}

IsometryParams ClassifyIndirect(const Mat3& r, const Vec3& t,
                                const Vec3& reference, double shift_tol,
                                const ClassifyOptions& options) {
  IsometryParams p;
  // -R = Rot(e, psi). R = Rot(D, theta) Mirror(D) gives D = -e,
  // theta = pi - psi; psi = pi is a pure mirror in the plane normal to e.
  const AxisAngle neg = RotationAxisAngle(-r);
  if (neg.complement <= options.zero_angle) {
    // Reflection or glide: plane m.x = (t.m)/2, glide = t parallel to it.
    const Vec3 m = CanonicalDirection(neg.axis);
    const double tm = t.dot(m);
    const Vec3 glide = t - tm * m;
    p.plane_normal = m;
    p.plane_point = reference - (reference.dot(m) - 0.5 * tm) * m;
    if (glide.norm() <= shift_tol) {
      p.cls = IsometryClass::kReflection;
    } else {
      p.cls = IsometryClass::kGlideReflection;
      p.translation = glide;
    }
    return p;
  }
  p.cls = IsometryClass::kRotoreflection;
  Vec3 d = -neg.axis;
  double theta = neg.complement;
  if (neg.angle <= options.zero_angle) {  // point inversion R = -I
    d = Vec3::UnitZ();
    theta = kPi;
  }
  // The unique fixed point, (I - R) c = t, from R itself: exact even when
  // the angle was snapped to the point inversion.
  const Vec3 c = (Mat3::Identity() - r).partialPivLu().solve(t);
  p.axis_point = c;
  p.plane_point = c;
  p.axis_direction = d;
  p.plane_normal = d;
  p.angle = theta;
  return p;
}

double Clamp01(double x) { return std::clamp(x, 0.0, 1.0); }

// 1 - |a.b| for unit vectors: 0 for parallel or antiparallel lines.
double DirectionTerm(const Vec3& a, const Vec3& b) {
  return Clamp01(1.0 - std::abs(a.dot(b)));
}

// Distance from x to the line through c with unit direction d.
double PointLineDistance(const Vec3& x, const Vec3& c, const Vec3& d) {
  return (x - c).cross(d).norm();
}

Vec3 UnitOrZero(const Vec3& v) {
  const double n = v.norm();
  return n > 0.0 ? Vec3(v / n) : Vec3::Zero();
}

// Projection of x onto the plane through p with unit normal m.
Vec3 ProjectOntoPlane(const Vec3& x, const Vec3& p, const Vec3& m) {
  return x - (x - p).dot(m) * m;
}

double DirectDistance(const IsometryParams& a, const IsometryParams& b,
                      double w) {
  const double axis_term =
      0.5 * (PointLineDistance(a.axis_point, b.axis_point, b.axis_direction) +
             PointLineDistance(b.axis_point, a.axis_point, a.axis_direction));
  return DirectionTerm(a.axis_direction, b.axis_direction) +
         Clamp01(std::abs(a.angle - b.angle) / (2.0 * kPi)) +
         Clamp01(w * axis_term) +
         Clamp01(w * std::abs(a.translation.norm() - b.translation.norm()));
}

double TranslationDistance(const IsometryParams& a, const IsometryParams& b,
                           double w) {
  const Vec3 ua = UnitOrZero(a.translation);
  const Vec3 ub = UnitOrZero(b.translation);
  const double direction =
      (ua.isZero() || ub.isZero()) ? 0.0 : DirectionTerm(ua, ub);
  return direction +
         Clamp01(w * std::abs(a.translation.norm() - b.translation.norm()));
}

double IndirectDistance(const IsometryParams& a, const Vec3& midpoint_a,
                        const IsometryParams& b, const Vec3& midpoint_b,
                        double w) {
  const Vec3 ma = ProjectOntoPlane(midpoint_a, a.plane_point, a.plane_normal);
  const Vec3 mb = ProjectOntoPlane(midpoint_b, b.plane_point, b.plane_normal);
  const double plane_term = std::abs((ma - b.plane_point).dot(b.plane_normal)) +
                            std::abs((mb - a.plane_point).dot(a.plane_normal));
  double d =
      DirectionTerm(a.plane_normal, b.plane_normal) + Clamp01(w * plane_term);
  if (a.cls == IsometryClass::kGlideReflection) {
    const double glide = std::min((a.translation - b.translation).norm(),
                                  (a.translation + b.translation).norm());
    d += Clamp01(w * glide);
  } else if (a.cls == IsometryClass::kRotoreflection) {
    d += Clamp01(std::abs(a.angle - b.angle) / kPi) +
         Clamp01(w * (a.axis_point - b.axis_point).norm());
  }
  return d;
}

// The 6 independent entries of d d^T, diagonal scaled by 1/sqrt(2): the
// Euclidean distance of two of these is sqrt(1 - (d.d')^2) ~ the angle
// between the lines; the norm is 1/sqrt(2).
void AppendFoldedDirection(const Vec3& d, double scale, Eigen::VectorXd* out,
                           int* k) {
  const double inv_sqrt2 = 1.0 / std::sqrt(2.0);
  (*out)[(*k)++] = scale * inv_sqrt2 * d.x() * d.x();
  (*out)[(*k)++] = scale * inv_sqrt2 * d.y() * d.y();
  (*out)[(*k)++] = scale * inv_sqrt2 * d.z() * d.z();
  (*out)[(*k)++] = scale * d.x() * d.y();
  (*out)[(*k)++] = scale * d.x() * d.z();
  (*out)[(*k)++] = scale * d.y() * d.z();
}

void AppendVector(const Vec3& v, Eigen::VectorXd* out, int* k) {
  for (int i = 0; i < 3; ++i) (*out)[(*k)++] = v[i];
}

}  // namespace

std::string_view IsometryClassName(IsometryClass c) {
  switch (c) {
    case IsometryClass::kIdentity:
      return "identity";
    case IsometryClass::kTranslation:
      return "translation";
    case IsometryClass::kRotation:
      return "rotation";
    case IsometryClass::kScrew:
      return "screw";
    case IsometryClass::kReflection:
      return "reflection";
    case IsometryClass::kGlideReflection:
      return "glide_reflection";
    case IsometryClass::kRotoreflection:
      return "rotoreflection";
  }
  return "unknown";
}

bool IsIndirect(IsometryClass c) {
  return c == IsometryClass::kReflection ||
         c == IsometryClass::kGlideReflection ||
         c == IsometryClass::kRotoreflection;
}

RigidTransform RigidTransform::Translation(const Vec3& t) { return {Mat3::Identity(), t}; }

RigidTransform RigidTransform::Rotation(const Vec3& axis, double angle, const Vec3& point) {
  const Mat3 r = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  return {r, point - r * point};
}

Mat3 MirrorMatrix(const Vec3& unit_normal) {
  return Mat3::Identity() - 2.0 * unit_normal * unit_normal.transpose();
}

RigidTransform RigidTransform::Mirror(const Vec3& normal, const Vec3& point) {
  const Mat3 r = MirrorMatrix(normal.normalized());
  return {r, point - r * point};
}

RigidTransform RigidTransform::Mirror(const Vec3& normal, double offset) {
  const Vec3 n = normal.normalized();
  return {MirrorMatrix(n), 2.0 * offset * n};
}

RigidTransform RigidTransform::Inverse() const {
  RigidTransform inv;
  inv.rotation = rotation.transpose();
  inv.translation = -(inv.rotation * translation);
  return inv;
}

RigidTransform RigidTransform::Compose(const RigidTransform& other) const {
  RigidTransform out;
  out.rotation = rotation * other.rotation;
  out.translation = rotation * other.translation + translation;
  return out;
}

Vec3 CanonicalDirection(const Vec3& d) {
  int largest = 0;
  for (int i = 1; i < 3; ++i) {
    if (std::abs(d[i]) > std::abs(d[largest])) largest = i;
  }
  return d[largest] < 0.0 ? Vec3(-d) : d;
}

IsometryParams ClassifyIsometry(const RigidTransform& t, const Vec3& reference,
                                double diagonal,
                                const ClassifyOptions& options) {
  assert(diagonal > 0.0);
  const double shift_tol = options.zero_shift * diagonal;
  if (t.rotation.determinant() > 0.0) {
    return ClassifyDirect(t.rotation, t.translation, reference, shift_tol,
                          options);
  }
  return ClassifyIndirect(t.rotation, t.translation, reference, shift_tol,
                          options);
}

RigidTransform TransformFromParams(const IsometryParams& p) {
  RigidTransform out;
  switch (p.cls) {
    case IsometryClass::kIdentity:
      break;
    case IsometryClass::kTranslation:
      out.translation = p.translation;
      break;
    case IsometryClass::kRotation:
    case IsometryClass::kScrew:
      out.rotation = Eigen::AngleAxisd(p.angle, p.axis_direction).matrix();
      out.translation = p.axis_point - out.rotation * p.axis_point;
      if (p.cls == IsometryClass::kScrew) out.translation += p.translation;
      break;
    case IsometryClass::kReflection:
    case IsometryClass::kGlideReflection:
      out.rotation = MirrorMatrix(p.plane_normal);
      out.translation =
          2.0 * p.plane_point.dot(p.plane_normal) * p.plane_normal;
      if (p.cls == IsometryClass::kGlideReflection) {
        out.translation += p.translation;
      }
      break;
    case IsometryClass::kRotoreflection:
      out.rotation = Eigen::AngleAxisd(p.angle, p.axis_direction).matrix() *
                     MirrorMatrix(p.axis_direction);
      out.translation = p.axis_point - out.rotation * p.axis_point;
      break;
  }
  return out;
}

double IsometryDistance(const IsometryParams& a, const Vec3& midpoint_a,
                        const IsometryParams& b, const Vec3& midpoint_b,
                        double diagonal) {
  assert(a.cls == b.cls);
  assert(diagonal > 0.0);
  const double w = 1.0 / diagonal;
  switch (a.cls) {
    case IsometryClass::kIdentity:
      return 0.0;
    case IsometryClass::kTranslation:
      return TranslationDistance(a, b, w);
    case IsometryClass::kRotation:
    case IsometryClass::kScrew:
      return DirectDistance(a, b, w);
    case IsometryClass::kReflection:
    case IsometryClass::kGlideReflection:
    case IsometryClass::kRotoreflection:
      return IndirectDistance(a, midpoint_a, b, midpoint_b, w);
  }
  return 0.0;
}

int IsometryFeatureDim(IsometryClass cls) {
  switch (cls) {
    case IsometryClass::kIdentity:
      return 1;
    case IsometryClass::kTranslation:
      return 7;
    case IsometryClass::kRotation:
      return 10;
    case IsometryClass::kScrew:
      return 11;
    case IsometryClass::kReflection:
      return 9;
    case IsometryClass::kGlideReflection:
      return 15;
    case IsometryClass::kRotoreflection:
      return 10;
  }
  return 1;
}

Eigen::VectorXd IsometryFeatures(const IsometryParams& p, const Vec3& midpoint,
                                 double diagonal) {
  assert(diagonal > 0.0);
  const double w = 1.0 / diagonal;
  Eigen::VectorXd f = Eigen::VectorXd::Zero(IsometryFeatureDim(p.cls));
  int k = 0;
  switch (p.cls) {
    case IsometryClass::kIdentity:
      ++k;
      break;
    case IsometryClass::kTranslation:
      AppendFoldedDirection(UnitOrZero(p.translation), 1.0, &f, &k);
      f[k++] = w * p.translation.norm();
      break;
    case IsometryClass::kRotation:
    case IsometryClass::kScrew:
      AppendFoldedDirection(p.axis_direction, 1.0, &f, &k);
      f[k++] = p.angle / (2.0 * kPi);
      AppendVector(w * p.axis_point, &f, &k);
      if (p.cls == IsometryClass::kScrew) f[k++] = w * p.translation.norm();
      break;
    case IsometryClass::kReflection:
    case IsometryClass::kGlideReflection:
      AppendFoldedDirection(p.plane_normal, 1.0, &f, &k);
      AppendVector(2.0 * w * p.plane_point, &f, &k);
      if (p.cls == IsometryClass::kGlideReflection) {
        AppendFoldedDirection(UnitOrZero(p.translation),
                              std::sqrt(2.0) * w * p.translation.norm(), &f,
                              &k);
      }
      break;
    case IsometryClass::kRotoreflection:
      AppendFoldedDirection(p.axis_direction, 1.0, &f, &k);
      f[k++] = p.angle / kPi;
      AppendVector(w * p.axis_point, &f, &k);
      break;
  }
  assert(k == f.size());
  return f;
}

int IsometryClassDimension(IsometryClass cls) {
  switch (cls) {
    case IsometryClass::kIdentity:
      return 0;
    case IsometryClass::kTranslation:
      return 3;
    case IsometryClass::kRotation:
      return 4;
    case IsometryClass::kScrew:
      return 5;
    case IsometryClass::kReflection:
      return 3;
    case IsometryClass::kGlideReflection:
      return 5;
    case IsometryClass::kRotoreflection:
      return 4;
  }
  return 0;
}

RigidTransform FitRigid(const std::vector<Vec3>& src,
                        const std::vector<Vec3>& dst, bool indirect) {
  assert(src.size() == dst.size());
  RigidTransform out;
  const size_t n = src.size();
  if (n == 0) return out;
  // Centroids, then the cross-covariance H = sum (s - s0)(d - d0)^T.
  Vec3 src_mean = Vec3::Zero();
  Vec3 dst_mean = Vec3::Zero();
  for (size_t i = 0; i < n; ++i) {
    src_mean += src[i];
    dst_mean += dst[i];
  }
  src_mean /= static_cast<double>(n);
  dst_mean /= static_cast<double>(n);
  Mat3 h = Mat3::Zero();
  for (size_t i = 0; i < n; ++i) {
    h += (src[i] - src_mean) * (dst[i] - dst_mean).transpose();
  }
  // R = V diag(1, 1, s) U^T, s flipping the weakest direction when the
  // unconstrained optimum has the wrong determinant sign.
  const Eigen::JacobiSVD<Mat3> svd(h,
                                   Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Mat3 u = svd.matrixU();
  const Mat3 v = svd.matrixV();
  const double wanted = indirect ? -1.0 : 1.0;
  const double sign =
      (v * u.transpose()).determinant() * wanted > 0.0 ? 1.0 : -1.0;
  const Eigen::Vector3d diag(1.0, 1.0, sign);
  out.rotation = v * diag.asDiagonal() * u.transpose();
  out.translation = dst_mean - out.rotation * src_mean;
  return out;
}

}  // namespace isodex

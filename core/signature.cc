#include "core/signature.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

namespace isodex {

PrincipalFrame ComputePrincipalFrame(const SurfaceDerivatives& d, bool reversed,
                                     const SignatureOptions& options) {
  PrincipalFrame f;
  const Vec3 cross = d.su.cross(d.sv);
  const double cross_norm = cross.norm();
  const double scale = d.su.norm() * d.sv.norm();
  if (!(cross_norm > 1e-12 * scale) || !(scale > 0.0)) return f;  // singular
  f.normal = cross / cross_norm;
  if (reversed) f.normal = -f.normal;

  Eigen::Matrix2d f1, f2;
  f1 << d.su.dot(d.su), d.su.dot(d.sv), d.su.dot(d.sv), d.sv.dot(d.sv);
  f2 << d.suu.dot(f.normal), d.suv.dot(f.normal), d.suv.dot(f.normal),
      d.svv.dot(f.normal);
  // F2 x = k F1 x; eigenvalues ascending, eigenvectors F1-orthonormal.
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::Matrix2d> solver(
      f2, f1, Eigen::ComputeEigenvectors | Eigen::Ax_lBx);
  if (solver.info() != Eigen::Success) return f;
  f.k1 = solver.eigenvalues()(1);
  f.k2 = solver.eigenvalues()(0);
  const Eigen::Vector2d x1 = solver.eigenvectors().col(1);
  const double gap = f.k1 - f.k2;
  const double magnitude = std::max(std::abs(f.k1), std::abs(f.k2));
  f.umbilic = gap <= options.relative_umbilic * magnitude ||
              gap <= options.absolute_umbilic;
  Vec3 t1 = f.umbilic ? d.su : Vec3(x1(0) * d.su + x1(1) * d.sv);
  // Keep t1 exactly tangent (rounding) and unit.
  t1 -= t1.dot(f.normal) * f.normal;
  f.t1 = t1.normalized();
  f.t2 = f.normal.cross(f.t1);
  f.valid = true;
  return f;
}

}  // namespace isodex

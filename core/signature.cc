#include "core/signature.h"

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

  // F2 x = k F1 x in closed form (a 2x2 symmetric-definite pencil): k are
  // the roots of det(F2 - k F1) = 0, i.e. H +- sqrt(H^2 - K).
  const double e = d.su.dot(d.su), ff = d.su.dot(d.sv), g = d.sv.dot(d.sv);
  const double l = d.suu.dot(f.normal), m = d.suv.dot(f.normal), n = d.svv.dot(f.normal);
  const double det1 = e * g - ff * ff;
  if (!(det1 > 0.0)) return f;
  const double mean = (e * n - 2.0 * ff * m + g * l) / (2.0 * det1);
  const double gauss = (l * n - m * m) / det1;
  const double disc = std::sqrt(std::max(0.0, mean * mean - gauss));
  f.k1 = mean + disc;
  f.k2 = mean - disc;
  // Eigenvector of k1: a null vector of F2 - k1 F1, from its larger row.
  const double a = l - f.k1 * e, b = m - f.k1 * ff, c = n - f.k1 * g;
  Eigen::Vector2d x1 = (a * a + b * b >= b * b + c * c) ? Eigen::Vector2d(-b, a)
                                                        : Eigen::Vector2d(c, -b);
  const double gap = f.k1 - f.k2;
  const double magnitude = std::max(std::abs(f.k1), std::abs(f.k2));
  f.umbilic = gap <= options.relative_umbilic * magnitude ||
              gap <= options.absolute_umbilic;
  Vec3 t1 = f.umbilic ? d.su : Vec3(x1(0) * d.su + x1(1) * d.sv);
  if (!(t1.squaredNorm() > 0.0)) t1 = d.su;
  // Keep t1 exactly tangent (rounding) and unit.
  t1 -= t1.dot(f.normal) * f.normal;
  f.t1 = t1.normalized();
  f.t2 = f.normal.cross(f.t1);
  f.valid = true;
  return f;
}

}  // namespace isodex

// Least-squares rigid fits that keep an isometry's class (core/validation.h
// refines clustered isometries with them). Pure computation over Eigen
// types.
#ifndef ISODEX_CORE_RIGID_FIT_H_
#define ISODEX_CORE_RIGID_FIT_H_

#include <vector>

#include "core/geometry.h"
#include "core/isometry.h"

namespace isodex {

// Least-squares rigid fit of dst ~ T(src) in class `cls` (the cluster's),
// so that a refined reflection stays a reflection rather than becoming a
// glide or rotoreflection by a hair:
//   translation: R = I, t = mean(dst - src) (exact least squares);
//   reflection:  the least-squares mirror, in closed form: with
//                u = src - dst and w = (src + dst) / 2, the cost is
//                sum |u|^2 - (m.u)^2 + 4 (m.w - d)^2, so m is the least
//                eigenvector of 4 Cov(w) - sum u u^T and d = mean(m.w);
//   glide reflection: the least-squares mirror-with-shift: m the least
//                eigenvector of sym(sum (src - mean)(dst - mean)^T),
//                t = mean(dst) - R mean(src) (any t is a glide's);
//   rotation:    FitRigid, and when that is a screw its shift along the
//                axis dropped (the least-squares t for the fitted R);
//   other classes: FitRigid (det R = -1 for indirect ones), whatever class
//                it lands in (a screw cluster's fit may come out a rotation).
// src and dst have equal sizes (>= 3 for a unique answer; empty gives the
// identity).
RigidTransform FitRigidInClass(const std::vector<Vec3>& src,
                               const std::vector<Vec3>& dst, IsometryClass cls,
                               const Vec3& reference, double diagonal,
                               const ClassifyOptions& options = {});

}  // namespace isodex

#endif  // ISODEX_CORE_RIGID_FIT_H_

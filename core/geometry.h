// Plain geometric value types shared by every stage after sampling.
// Header-only; depends on Eigen and the standard library only.
#ifndef ISODEX_CORE_GEOMETRY_H_
#define ISODEX_CORE_GEOMETRY_H_

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <limits>

namespace isodex {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

// Axis-aligned bounding box. A default-constructed box is empty (min > max).
struct Box3 {
  Vec3 min = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 max = Vec3::Constant(-std::numeric_limits<double>::infinity());

  bool IsEmpty() const { return (min.array() > max.array()).any(); }
  void Add(const Vec3& p) {
    min = min.cwiseMin(p);
    max = max.cwiseMax(p);
  }
  void Add(const Box3& b) {
    if (b.IsEmpty()) return;
    Add(b.min);
    Add(b.max);
  }
  // Length of the diagonal; 0 for an empty box.
  double Diagonal() const { return IsEmpty() ? 0.0 : (max - min).norm(); }
  Vec3 Center() const { return 0.5 * (min + max); }
};

}  // namespace isodex

#endif  // ISODEX_CORE_GEOMETRY_H_

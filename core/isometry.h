// Isometries of 3-D space, their five classes and canonical parameters
// (method.md sections 4-5; Dang, Mouysset, Morin 2013, section 5).
// Pure computation over Eigen types.
#ifndef ISODEX_CORE_ISOMETRY_H_
#define ISODEX_CORE_ISOMETRY_H_

#include <string_view>
#include <vector>

#include "core/geometry.h"

namespace isodex {

// The isometry classes. Persistent values: do not renumber.
enum class IsometryClass : int {
  kIdentity = 0,         // R = I, t = 0 (never a symmetry; a degenerate vote)
  kTranslation = 1,      // R = I, t != 0 (the zero-angle screw)
  kRotation = 2,         // direct, a line of fixed points
  kScrew = 3,            // direct, rotation about an axis then a shift along it
  kReflection = 4,       // indirect, a plane of fixed points
  kGlideReflection = 5,  // indirect, mirror then a shift parallel to the plane
  kRotoreflection = 6,   // indirect, one fixed point
};
inline constexpr int kIsometryClassCount = 7;

// "identity", "translation", "rotation", "screw", "reflection",
// "glide_reflection", "rotoreflection".
std::string_view IsometryClassName(IsometryClass c);
// True for reflection, glide reflection and rotoreflection (det R = -1).
bool IsIndirect(IsometryClass c);

// The linear part of a mirror in a plane of unit normal n: I - 2 n n^T.
// The one place this matrix is built; n must already be unit length.
Mat3 MirrorMatrix(const Vec3& unit_normal);

// x -> rotation * x + translation, rotation orthogonal (det +1 or -1).
struct RigidTransform {
  Mat3 rotation = Mat3::Identity();
  Vec3 translation = Vec3::Zero();

  // x -> x + t.
  static RigidTransform Translation(const Vec3& t);
  // The rotation by `angle` (radians, right-handed) about the line through
  // `point` along `axis` (any length > 0).
  static RigidTransform Rotation(const Vec3& axis, double angle,
                                 const Vec3& point = Vec3::Zero());
  // The mirror in the plane through `point` with normal `normal` (any
  // length > 0): R = I - 2 n n^T, t = point - R point.
  static RigidTransform Mirror(const Vec3& normal, const Vec3& point);
  // The mirror in the plane {x : n.x = offset}, n = normal normalised:
  // R = I - 2 n n^T, t = 2 offset n.
  static RigidTransform Mirror(const Vec3& normal, double offset);

  Vec3 Apply(const Vec3& x) const { return rotation * x + translation; }
  Vec3 ApplyLinear(const Vec3& x) const { return rotation * x; }
  RigidTransform Inverse() const;
  // (this * other)(x) = this(other(x)).
  RigidTransform Compose(const RigidTransform& other) const;
};

// Tolerances for classification. Lengths are relative to the model's
// bounding-box diagonal, angles in radians.
struct ClassifyOptions {
  // Angles at or below this count as zero (translation / pure reflection);
  // angles within this of pi count as pi (half-turn: the direction sign then
  // follows the sign rule; rotoreflection by pi: the point inversion).
  double zero_angle = 1e-6;
  // Shifts at or below zero_shift * diagonal count as zero (rotation /
  // reflection / identity).
  double zero_shift = 1e-6;
};

// Canonical parameters of a classified isometry. Which fields are meaningful
// depends on the class:
//   translation:      translation
//   rotation:         axis_point, axis_direction, angle
//   screw:            axis_point, axis_direction, angle, translation (the
//                     shift along the axis, parallel to axis_direction)
//   reflection:       plane_point, plane_normal
//   glide_reflection: plane_point, plane_normal, translation (the glide,
//                     parallel to the plane)
//   rotoreflection:   axis_point (= the fixed point, also plane_point),
//                     axis_direction (= plane_normal), angle
// Fields not listed for a class keep their default values.
// Rotation convention: the rotation by angle about axis_direction is
// counter-clockwise seen from the tip of axis_direction (Eigen::AngleAxisd).
// Rotoreflection convention: linear part R = Rot(D, angle) * (I - 2 D D^T)
// (the two factors commute) with angle in (0, pi]; angle -> 0 is a reflection
// (classified as one within zero_angle); angle == pi is the point inversion
// R = -I, for which any D fits: D is then +z.
// Canonical form: angle in [0, pi]; for angle == pi (or a reflection) the
// direction sign follows the sign rule below; axis_point and plane_point are
// the points of the axis / plane nearest the reference point (the model
// centroid). Sign rule for a direction d: the largest-magnitude component of
// d is positive (ties broken x before y before z).
struct IsometryParams {
  IsometryClass cls = IsometryClass::kIdentity;
  Vec3 axis_point = Vec3::Zero();
  Vec3 axis_direction = Vec3::UnitZ();
  double angle = 0.0;  // radians, [0, pi]
  Vec3 plane_point = Vec3::Zero();
  Vec3 plane_normal = Vec3::UnitZ();
  Vec3 translation = Vec3::Zero();
};

// Classifies T and computes its canonical parameters. `reference` is the
// point axis and plane points are taken nearest to (the model centroid);
// `diagonal` is the model's bounding-box diagonal (> 0). t.rotation must be
// orthogonal up to rounding (it is not re-orthonormalised). The axis point of
// a rotation/screw is ill-conditioned for small angles (error ~ rounding /
// angle), as is the fixed point of a rotoreflection.
IsometryParams ClassifyIsometry(const RigidTransform& t, const Vec3& reference,
                                double diagonal,
                                const ClassifyOptions& options = {});

// Rebuilds the transform from canonical parameters (inverse of
// ClassifyIsometry up to rounding).
RigidTransform TransformFromParams(const IsometryParams& p);

// Applies the direction sign rule above.
Vec3 CanonicalDirection(const Vec3& d);

// Distance between two isometries of the same class (method.md section 5,
// paper eq. 9 and 10); w = 1/diagonal and every term is clamped to [0, 1].
// Rotation, screw: (1 - |a.a'|) + |angle - angle'|/(2 pi) + w dist(D, D')
//                 + w | |t_par| - |t_par'| |, where dist(D, D') is
//                 (dist(c, D') + dist(c', D)) / 2 with c, c' the canonical
//                 axis points (nearest the reference): the distance of
//                 parallel lines, and unlike the minimum distance of two
//                 lines it does not vanish for tilted axes that only meet
//                 far from the model.
// Translation:    (1 - |u.u'|) + w | |t| - |t'| |, u = t/|t|.
// Identity:       0.
// Indirect classes: (1 - |m.m'|) + w (dist(M, G') + dist(M', G))
//                 + |angle - angle'| / pi (rotoreflection only), with M, M'
//                 the midpoints of the point pairs that cast the votes
//                 (midpoint_a, midpoint_b), first projected onto their own
//                 planes G, G' (an exact vote's midpoint lies on its plane).
//                 Beyond the paper, which cannot otherwise tell them apart:
//                 glide reflection adds w min(|g - g'|, |g + g'|) (g the
//                 glides), rotoreflection adds w |c - c'| (the fixed points).
// So the distance is at most the number of terms: 4 for rotation, screw and
// rotoreflection, 3 for glide reflection, 2 for translation and reflection.
// Symmetric, zero on identical inputs, and sign-invariant: T and T^-1 (the
// votes of the pairs (i, j) and (j, i), same midpoint) are at distance 0.
// Classes must match (asserted).
double IsometryDistance(const IsometryParams& a, const Vec3& midpoint_a,
                        const IsometryParams& b, const Vec3& midpoint_b,
                        double diagonal);

// A Euclidean embedding of the canonical parameters, used only to find
// candidate neighbours quickly (k-d tree) before IsometryDistance is
// evaluated exactly. Dimension IsometryFeatureDim(cls). Sign ambiguities of
// directions are folded (a direction d enters as the 6 independent entries
// of d d^T, scaled so that their Euclidean distance is ~ the angle between
// the lines) so that near-equal isometries, and T and T^-1, get near-equal
// features. Lengths are divided by the diagonal, angles scaled as in
// IsometryDistance. Layout (P(d) = the 6 folded entries):
//   identity        [0]                                        1
//   translation     P(t/|t|), |t|/diag                         7
//   rotation        P(a), angle/(2 pi), c/diag                 10
//   screw           P(a), angle/(2 pi), c/diag, |t_par|/diag   11
//   reflection      P(m), 2 plane_point/diag                   9
//   glide           P(m), 2 plane_point/diag, |g| P(g/|g|) sqrt(2)/diag  15
//   rotoreflection  P(D), angle/pi, c/diag                     10
// `midpoint` is accepted for symmetry with IsometryDistance and unused.
int IsometryFeatureDim(IsometryClass cls);
Eigen::VectorXd IsometryFeatures(const IsometryParams& p, const Vec3& midpoint,
                                 double diagonal);

// Number of free parameters of a class (the dimension m of its space in the
// paper's D_unif heuristic): translation 3, rotation 4, screw 5,
// reflection 3, glide reflection 5, rotoreflection 4; identity 0. These count
// what IsometryDistance resolves (direction 2, angle 1, axis or plane offset
// 1, shift length 1, glide 2); the manifolds themselves have dimension 5 for
// rotations and 6 for screws and rotoreflections.
int IsometryClassDimension(IsometryClass cls);

// Least-squares rigid fit (Kabsch, no scale) of dst ~ T(src) with
// det R = -1 when `indirect`, +1 otherwise. src and dst have equal size
// (at least 3 points, not all collinear, for a unique answer; asserted equal
// sizes; empty input gives the identity). Coplanar points fit both signs
// exactly. Via Eigen::JacobiSVD of the 3x3 cross-covariance.
RigidTransform FitRigid(const std::vector<Vec3>& src,
                        const std::vector<Vec3>& dst, bool indirect);

}  // namespace isodex

#endif  // ISODEX_CORE_ISOMETRY_H_

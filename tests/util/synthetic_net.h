// Ground-truth sample nets for tests and benchmarks: analytic parametric
// patches and exact copies of them in chosen poses (direct or mirrored),
// with the copy's parameterisation optionally reversed or swapped, as a
// B-rep's faces can be. Pure computation; no OpenCASCADE.
#ifndef ISODEX_TESTS_UTIL_SYNTHETIC_NET_H_
#define ISODEX_TESTS_UTIL_SYNTHETIC_NET_H_

#include <array>
#include <cstdint>
#include <functional>
#include <random>
#include <vector>

#include "core/geometry.h"
#include "core/isometry.h"
#include "core/orientation.h"
#include "core/pairing.h"
#include "core/sample_net.h"
#include "core/signature.h"

namespace isodex::synthetic {

// Position and derivatives of S at (u, v).
struct SurfaceSample {
  Vec3 position = Vec3::Zero();
  SurfaceDerivatives derivatives;
};
using ParametricSurface = std::function<SurfaceSample(double u, double v)>;

// S over [u0, u1] x [v0, v1]; the outward normal is Su x Sv.
struct Patch {
  ParametricSurface surface;
  double u0 = 0.0, u1 = 1.0, v0 = 0.0, v1 = 1.0;
};

// Value and derivatives of a height function f(x, y).
struct HeightSample {
  double f = 0, fx = 0, fy = 0, fxx = 0, fxy = 0, fyy = 0;
};
// The graph (x, y, f(x, y)) over [x0, x1] x [y0, y1] (normal towards +z).
Patch HeightPatch(std::function<HeightSample(double, double)> f, double x0,
                  double x1, double y0, double y1);

// A free-form patch over [-1, 1]^2: quadratic and cubic terms plus an
// off-centre Gaussian bump; no symmetry of its own.
Patch FreeFormBump();
// z = 0.4 (x^2 - y^2) + small cubic terms (no mirror symmetry), over
// [-1, 1]^2.
Patch Saddle();
// Two crossing waves at skew angles, over [-1, 1]^2.
Patch WavyPatch();
// The plane z = 0 over [-1, 1]^2: every point umbilic.
Patch FlatPatch();
// Part of a cylinder of `radius` about z, angles [0, angle], heights
// [0, length]: every point has the same signature.
Patch CylinderPatch(double radius, double angle, double length);

// One copy of the patch in the scene.
struct Placement {
  RigidTransform transform;  // applied to the patch; det -1 mirrors it
  bool reverse_u = false;    // the copy's parameters run backwards...
  bool reverse_v = false;
  bool swap_uv = false;      // ... or are exchanged
  // Shift of the copy's sample grid, in grid steps (0: every copy point is
  // the exact image of a point of the untransformed patch's grid).
  double grid_shift = 0.0;
  // The copy's grid steps are this multiple of the patch's (1: the same
  // sampling; otherwise no copy point is an exact image).
  double step_scale = 1.0;
};

// A net made of copies of one patch, face k being placements[k], and the
// ground truth that relates them.
struct Scene {
  SampleNet net;
  std::vector<RigidTransform> transforms;  // per face
  std::vector<Vec3> base_positions;        // per point: its preimage
  Box3 box;                                // of all net points
};

// Samples each placement of `patch` with grid steps about `spacing` apart
// (the same steps for every copy, so unshifted copies are exact images),
// marks it reversed where needed so that normals stay outward (swapping or
// reversing one parameter, and a mirror, each flip Su x Sv), and assembles
// the net (no cross links). The pairing subset holds `pairing_count`
// non-umbilic points chosen with `seed` (all of them when < 0).
Scene BuildScene(const Patch& patch, const std::vector<Placement>& placements,
                 double spacing, int32_t pairing_count = -1,
                 uint64_t seed = 1);

// The true isometry from point a's copy to point b's copy:
// T_face(b) o T_face(a)^-1.
RigidTransform TrueTransform(const Scene& scene, int32_t a, int32_t b);

// True signs (s1, s2) at b for the pair (a, b): those for which the true
// rotation maps a's frame onto b's frame [n, s1 t1, s2 t2].
std::array<int, 2> TrueSigns(const Scene& scene, int32_t a, int32_t b);

// Pairs (a < b) of points of `ids` on different faces whose preimages lie
// within `tolerance` of each other: for each a and each other face, the
// nearest such b. Sorted.
std::vector<PointPair> TrueImagePairs(const Scene& scene,
                                      const std::vector<int32_t>& ids,
                                      double tolerance);

// A uniformly random rotation (det +1), or one composed with a mirror
// (det -1) when `indirect`, and a translation uniform in
// [-translation_scale, translation_scale]^3.
RigidTransform RandomRigid(std::mt19937_64& rng, bool indirect,
                           double translation_scale);

// The patch (face 0, untouched) and six copies, one per non-identity
// class, each with another parameterisation change: a rotation (u
// reversed), a reflection (u and v swapped), a translation (v reversed), a
// glide reflection (swapped and u reversed), a random pose with det +1 (a
// screw; both reversed) and a random one with det -1 (a rotoreflection).
// `grid_shift` goes to every copy; `seed` draws the random poses and the
// pairing subset.
Scene MixedCopiesScene(const Patch& patch, double spacing, double grid_shift,
                       int32_t pairing_count = -1, uint64_t seed = 1);

// Fraction of `pairs` for which OrientPairs picks TrueSigns (0 when empty).
double OrientationRate(const Scene& scene, const std::vector<PointPair>& pairs,
                       const OrientationOptions& options);

}  // namespace isodex::synthetic

#endif  // ISODEX_TESTS_UTIL_SYNTHETIC_NET_H_

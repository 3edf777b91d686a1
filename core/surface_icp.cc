#include "core/surface_icp.h"

#include <algorithm>
#include <limits>
#include <vector>

#include "core/rigid_fit.h"

namespace isodex {
namespace {

using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat6 = Eigen::Matrix<double, 6, 6>;

// The matched points of one ICP step: the points of A, their images under
// T, the normals and heights of B's local surfaces below the images, and
// the images' sum.
struct SurfaceHeights {
  std::vector<Vec3> src, images, normals;
  std::vector<double> heights;
  Vec3 centre = Vec3::Zero();
};

// Every stride-th accepted point of the growth, matched again under t (or,
// with `grown_under_t`, the growth's own match).
SurfaceHeights HeightsUnder(const SampleNet& a, const SampleNet& b,
                            SurfaceTest& test, const RigidTransform& t,
                            const Growth& growth, size_t stride,
                            bool grown_under_t) {
  SurfaceHeights s;
  const size_t n = growth.points.size();
  for (size_t k = 0; k < n; k += stride) {
    const int32_t q = growth.points[k];
    const Match m = grown_under_t ? growth.matches[k] : test.Test(t, q);
    if (m.b < 0) continue;
    const Vec3 x = t.Apply(a.points[q].position);
    const LocalSurface surface = test.Surface(m.b, x);
    s.src.push_back(a.points[q].position);
    s.images.push_back(x);
    s.normals.push_back(surface.normal);
    s.heights.push_back(surface.height);
    s.centre += x;
  }
  return s;
}

// The damped Gauss-Newton motion that lowers the heights, about `centre`.
RigidTransform GaussNewtonMotion(const SurfaceHeights& s, const Vec3& centre) {
  // Linearised: x -> x + w x (x - centre) + d lowers height by
  // n.(w x (x - centre) + d).
  Mat6 jtj = Mat6::Zero();
  Vec6 jtr = Vec6::Zero();
  for (size_t i = 0; i < s.src.size(); ++i) {
    Vec6 row;
    row << (s.images[i] - centre).cross(s.normals[i]), s.normals[i];
    jtj += row * row.transpose();
    jtr += row * s.heights[i];
  }
  const double damping = 1e-9 * jtj.trace() + 1e-300;
  const Vec6 step = (jtj + damping * Mat6::Identity()).ldlt().solve(-jtr);
  const Vec3 w = step.head<3>();
  RigidTransform motion;
  if (w.norm() > 0.0)
    motion.rotation = Eigen::AngleAxisd(w.norm(), w.normalized()).matrix();
  motion.translation = centre + step.tail<3>() - motion.rotation * centre;
  return motion;
}

}  // namespace

RigidTransform RefineOnSurface(const SampleNet& a, const SampleNet& b,
                               SurfaceTest& test, const RigidTransform& start,
                               IsometryClass cls, const Growth& growth,
                               const Vec3& reference, double diagonal,
                               double h, const ValidationOptions& options) {
  const size_t n = growth.points.size();
  const size_t limit =
      static_cast<size_t>(std::max<int32_t>(3, options.max_refine_points));
  const size_t stride = (n + limit - 1) / limit;
  RigidTransform t = start;
  double previous_change = std::numeric_limits<double>::infinity();
  for (int32_t it = 0; it < options.refine_iterations; ++it) {
    const SurfaceHeights s =
        HeightsUnder(a, b, test, t, growth, stride, /*grown_under_t=*/it == 0);
    if (s.src.size() < 6) break;
    Vec3 centre = s.centre;
    centre /= static_cast<double>(s.src.size());
    const RigidTransform motion = GaussNewtonMotion(s, centre);
    std::vector<Vec3> moved;
    moved.reserve(s.src.size());
    for (const Vec3& x : s.images) moved.push_back(motion.Apply(x));
    const RigidTransform next = FitRigidInClass(s.src, moved, cls, reference,
                                                diagonal, options.classify);
    double change = 0.0;
    for (size_t i = 0; i < s.src.size(); ++i)
      change = std::max(change, (next.Apply(s.src[i]) - s.images[i]).norm());
    // Not converging (a loose fit): keep the last T, the growth decides.
    if (change > previous_change) break;
    t = next;
    if (change <= 1e-6 * h) break;
    previous_change = change;
  }
  return t;
}

}  // namespace isodex

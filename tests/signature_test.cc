// Signatures against analytic curvature: sphere, cylinder, cone and torus
// faces, analytic and converted to B-spline; invariance under rigid motion;
// reversed faces.
#include <gtest/gtest.h>

#include <TopoDS.hxx>
#include <cmath>
#include <random>

#include "core/occt/brep_model.h"
#include "core/occt/sampler.h"
#include "eval/models/shapes.h"
#include "core/signature.h"
#include "tests/util/sampled_shape.h"
#include "tests/util/status_matchers.h"

namespace isodex {
namespace {

using testing::SampledShape;
using testing::SampleShape;
using testing::WithSpacing;

// Expected principal curvatures (k1 >= k2) at p for a surface of revolution
// about z whose normal at p is n: `radii` gives the two normal curvature
// magnitudes' reciprocals as a function of p; signs come from whether the
// normal points away from the centres of curvature.
struct Expected {
  double k1, k2;
};

void ExpectClose(double got, double want, double scale, const char* what, int i) {
  EXPECT_NEAR(got, want, 1e-6 * scale) << what << " at point " << i;
}

enum class Kind { kSphere, kCylinder, kCone, kTorus };

class AnalyticCurvatureTest : public ::testing::TestWithParam<std::tuple<Kind, bool>> {};

TEST_P(AnalyticCurvatureTest, MatchesKnownFormulas) {
  const auto [kind, bspline] = GetParam();
  const double r = 7.0, major = 20.0, alpha = 0.4, ref = 5.0;
  TopoDS_Shape face;
  switch (kind) {
    case Kind::kSphere: face = shapes::SphereFace(r, -1.2, 1.2); break;
    case Kind::kCylinder: face = shapes::CylinderFace(r, 15.0); break;
    case Kind::kCone: face = shapes::ConeFace(alpha, ref, 12.0); break;
    case Kind::kTorus: face = shapes::TorusFace(major, r); break;
  }
  if (bspline) face = shapes::ToBSpline(face);
  ASSERT_OK_AND_ASSIGN(const SampledShape sampled_net, SampleShape(face, WithSpacing(1.0)));
  const SampleNet& net = sampled_net.net;
  ASSERT_GT(net.size(), 100);
  for (int i = 0; i < net.size(); ++i) {
    const SamplePoint& p = net.points[i];
    const Vec3 x = p.position;
    const double rho = std::hypot(x.x(), x.y());
    Vec3 radial_xy(x.x(), x.y(), 0.0);
    radial_xy.normalize();
    double want1 = 0, want2 = 0, scale = 1.0 / r;
    switch (kind) {
      case Kind::kSphere: {
        const double s = p.normal.dot(x.normalized()) > 0 ? -1.0 : 1.0;
        want1 = want2 = s / r;
        EXPECT_NEAR(std::abs(p.normal.dot(x.normalized())), 1.0, 1e-9);
        EXPECT_TRUE(p.umbilic) << i;
        break;
      }
      case Kind::kCylinder: {
        const double s = p.normal.dot(radial_xy) > 0 ? -1.0 : 1.0;
        want1 = std::max(0.0, s / r);
        want2 = std::min(0.0, s / r);
        EXPECT_NEAR(rho, r, 1e-7);
        EXPECT_FALSE(p.umbilic) << i;
        break;
      }
      case Kind::kCone: {
        // Normal curvature of the circular section: cos(alpha) / rho.
        const double s = p.normal.dot(radial_xy) > 0 ? -1.0 : 1.0;
        const double k = s * std::cos(alpha) / rho;
        want1 = std::max(0.0, k);
        want2 = std::min(0.0, k);
        scale = std::cos(alpha) / rho;
        break;
      }
      case Kind::kTorus: {
        // Tube centre nearest p; tube curvature 1/r, the other
        // cos(v) / (R + r cos v) with cos v = (rho - R) / r.
        const Vec3 centre = major * radial_xy;
        const Vec3 out = (x - centre).normalized();
        const double s = p.normal.dot(out) > 0 ? -1.0 : 1.0;
        const double cosv = (rho - major) / r;
        const double a = s / r, b = s * cosv / rho;
        want1 = std::max(a, b);
        want2 = std::min(a, b);
        break;
      }
    }
    ExpectClose(p.k1, want1, scale, "k1", i);
    ExpectClose(p.k2, want2, scale, "k2", i);
    // Right-handed orthonormal frame.
    EXPECT_NEAR(p.normal.norm(), 1.0, 1e-12);
    EXPECT_NEAR(p.t1.dot(p.normal), 0.0, 1e-9);
    EXPECT_NEAR((p.normal.cross(p.t1) - p.t2).norm(), 0.0, 1e-9);
    if (::testing::Test::HasFailure()) return;
  }
}

std::string FaceName(const ::testing::TestParamInfo<std::tuple<Kind, bool>>& info) {
  static const char* kNames[] = {"sphere", "cylinder", "cone", "torus"};
  return std::string(kNames[static_cast<int>(std::get<0>(info.param))]) +
         (std::get<1>(info.param) ? "_bspline" : "_analytic");
}

INSTANTIATE_TEST_SUITE_P(
    Faces, AnalyticCurvatureTest,
    ::testing::Combine(::testing::Values(Kind::kSphere, Kind::kCylinder, Kind::kCone,
                                         Kind::kTorus),
                       ::testing::Bool()),
    FaceName);

RigidTransform RandomMotion(uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  RigidTransform t;
  t.rotation = Eigen::Quaterniond(g(rng), g(rng), g(rng), g(rng)).normalized().toRotationMatrix();
  t.translation = Vec3(g(rng), g(rng), g(rng)) * 30.0;
  return t;
}

TEST(SignatureTest, InvariantUnderRigidMotion) {
  const TopoDS_Shape patch = shapes::FreeFormPatch(40, 30, 8, 5);
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    const RigidTransform motion = RandomMotion(seed);
    ASSERT_OK_AND_ASSIGN(const SampledShape sampled_a, SampleShape(patch, WithSpacing(1.0)));
    const SampleNet& a = sampled_a.net;
    ASSERT_OK_AND_ASSIGN(const SampledShape sampled_b,
                         SampleShape(shapes::Transformed(patch, motion), WithSpacing(1.0)));
    const SampleNet& b = sampled_b.net;
    ASSERT_EQ(a.size(), b.size());
    ASSERT_GT(a.size(), 500);
    double kmax = 0;
    for (const SamplePoint& p : a.points) kmax = std::max(kmax, std::abs(p.k2) + std::abs(p.k1));
    for (int i = 0; i < a.size(); ++i) {
      const SamplePoint &p = a.points[i], &q = b.points[i];
      EXPECT_NEAR((motion.Apply(p.position) - q.position).norm(), 0.0, 1e-9);
      EXPECT_NEAR((motion.rotation * p.normal - q.normal).norm(), 0.0, 1e-9);
      EXPECT_NEAR(p.k1, q.k1, 1e-6 * kmax);
      EXPECT_NEAR(p.k2, q.k2, 1e-6 * kmax);
      if (!p.umbilic) EXPECT_NEAR(std::abs((motion.rotation * p.t1).dot(q.t1)), 1.0, 1e-6);
    }
  }
}

TEST(SignatureTest, ReversedFaceFlipsNormalAndCurvatures) {
  const TopoDS_Face patch = shapes::FreeFormPatch(40, 30, 8, 9);
  ASSERT_OK_AND_ASSIGN(const SampledShape sampled_a, SampleShape(patch, WithSpacing(1.0)));
  const SampleNet& a = sampled_a.net;
  ASSERT_OK_AND_ASSIGN(const SampledShape sampled_b,
                       SampleShape(TopoDS::Face(patch.Reversed()), WithSpacing(1.0)));
  const SampleNet& b = sampled_b.net;
  ASSERT_EQ(a.size(), b.size());
  for (int i = 0; i < a.size(); ++i) {
    const SamplePoint &p = a.points[i], &q = b.points[i];
    EXPECT_NEAR((p.normal + q.normal).norm(), 0.0, 1e-12);
    EXPECT_NEAR(q.k1, -p.k2, 1e-9 * (1 + std::abs(p.k2)));
    EXPECT_NEAR(q.k2, -p.k1, 1e-9 * (1 + std::abs(p.k1)));
    EXPECT_NEAR((q.normal.cross(q.t1) - q.t2).norm(), 0.0, 1e-9);
  }
}

TEST(SignatureTest, SingularPointHasNoFrame) {
  SurfaceDerivatives d{Vec3(1, 0, 0), Vec3(2, 0, 0), Vec3::Zero(), Vec3::Zero(), Vec3::Zero()};
  EXPECT_FALSE(ComputePrincipalFrame(d, false).valid);
}

}  // namespace
}  // namespace isodex

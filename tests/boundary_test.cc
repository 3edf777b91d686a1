// Boundary samples (OUR extension: method.md "Boundary samples"): frames,
// curvatures and dihedral angles along face edges against known geometry.
#include <gtest/gtest.h>

#include <BRepBuilderAPI_MakePolygon.hxx>
#include <BRepBuilderAPI_MakeFace.hxx>
#include <BRepPrimAPI_MakePrism.hxx>
#include <gp_Pnt.hxx>
#include <gp_Vec.hxx>

#include <cmath>
#include <map>

#include "core/boundary_votes.h"
#include "core/detect.h"
#include "core/occt/boundary_sampler.h"
#include "core/occt/brep_model.h"
#include "eval/models/mechanical_parts.h"
#include "core/occt/sampler.h"
#include "eval/models/shapes.h"
#include "tests/util/sampled_shape.h"
#include "tests/util/status_matchers.h"

namespace isodex {
namespace {

using testing::SampledShape;
using testing::SampleShape;
using testing::WithSpacing;
using testing::WithTargetPoints;

// An L-shaped prism: the profile in the xz plane, extruded along y.
TopoDS_Shape LBracket(double a, double b, double t, double depth) {
  BRepBuilderAPI_MakePolygon poly;
  poly.Add(gp_Pnt(0, 0, 0));
  poly.Add(gp_Pnt(a, 0, 0));
  poly.Add(gp_Pnt(a, 0, t));
  poly.Add(gp_Pnt(t, 0, t));
  poly.Add(gp_Pnt(t, 0, b));
  poly.Add(gp_Pnt(0, 0, b));
  poly.Close();
  const TopoDS_Face profile = BRepBuilderAPI_MakeFace(poly.Wire(), Standard_True);
  return BRepPrimAPI_MakePrism(profile, gp_Vec(0, depth, 0));
}

TEST(BoundaryTest, BoxEdgesHaveExactFramesAndRightAngles) {
  const double dx = 40, dy = 30, dz = 20, h = 1.0;
  ASSERT_OK_AND_ASSIGN(const SampledShape s, SampleShape(shapes::Box(dx, dy, dz), WithSpacing(h)));
  ASSERT_FALSE(s.net.boundary.empty());
  // 12 edges, each seen from its 2 faces; ~L/h samples per edge side.
  const double perimeter_sum = 2 * 4 * (dx + dy + dz);
  EXPECT_NEAR(static_cast<double>(s.net.boundary.size()), perimeter_sum / h, 24.0);
  const Vec3 centre(dx / 2, dy / 2, dz / 2);
  std::map<int32_t, int> per_edge;
  for (const BoundarySample& b : s.net.boundary) {
    ++per_edge[b.edge];
    // Orthonormal frame.
    EXPECT_NEAR(b.tangent.norm(), 1.0, 1e-9);
    EXPECT_NEAR(b.inward.norm(), 1.0, 1e-9);
    EXPECT_NEAR(b.tangent.dot(b.normal), 0.0, 1e-9);
    EXPECT_NEAR(b.inward.dot(b.normal), 0.0, 1e-9);
    EXPECT_NEAR(b.inward.dot(b.tangent), 0.0, 1e-9);
    // Outward normal: away from the box centre.
    EXPECT_GT((b.position - centre).dot(b.normal), 0.0);
    // Inward: toward the face's centre, which is the box centre pushed out
    // along the normal.
    const Vec3 face_centre =
        centre + b.normal.cwiseProduct(Vec3(dx, dy, dz)) / 2;
    EXPECT_GT((face_centre - b.position).dot(b.inward), 0.0);
    // The tangent is an axis direction, pointing away from the nearer end.
    EXPECT_NEAR(b.tangent.cwiseAbs().maxCoeff(), 1.0, 1e-9);
    EXPECT_GE(b.end_distance, 0.0);
    EXPECT_LE(b.end_distance, b.edge_length / 2 + 1e-9);
    const Vec3 end = b.position - b.end_distance * b.tangent;  // the nearer end
    EXPECT_NEAR(std::min({end.x(), dx - end.x()}) * std::min({end.y(), dy - end.y()}) *
                    std::min({end.z(), dz - end.z()}),
                0.0, 1e-6);
    EXPECT_TRUE(std::abs(b.edge_length - dx) < 1e-6 || std::abs(b.edge_length - dy) < 1e-6 ||
                std::abs(b.edge_length - dz) < 1e-6);
    // Straight edges, convex right angles.
    EXPECT_NEAR(b.geodesic_curvature, 0.0, 1e-9);
    EXPECT_NEAR(b.normal_curvature, 0.0, 1e-9);
    EXPECT_NEAR(b.dihedral, M_PI / 2, 1e-9);
    EXPECT_GE(b.neighbour, 0);
    EXPECT_NE(b.neighbour, b.face);
    // The host is a net point of the face, near the sample.
    ASSERT_GE(b.host, 0);
    EXPECT_EQ(s.net.points[b.host].face, b.face);
    EXPECT_LT((s.net.points[b.host].position - b.position).norm(), 1.5 * h);
  }
  EXPECT_EQ(per_edge.size(), 12u);
}

TEST(BoundaryTest, LBracketInnerEdgeIsConcave) {
  ASSERT_OK_AND_ASSIGN(const SampledShape s,
                       SampleShape(LBracket(40, 30, 5, 20), WithSpacing(1.0)));
  int concave = 0, convex = 0;
  for (const BoundarySample& b : s.net.boundary) {
    EXPECT_NEAR(std::abs(b.dihedral), M_PI / 2, 1e-9);
    if (b.dihedral < 0) {
      ++concave;
      // The inner corner line x = z = 5.
      EXPECT_NEAR(b.position.x(), 5.0, 1e-6);
      EXPECT_NEAR(b.position.z(), 5.0, 1e-6);
    } else {
      ++convex;
    }
  }
  // The inner edge (length 20) from its two faces, ~20 samples each.
  EXPECT_EQ(concave, 40);
  EXPECT_GT(convex, 300);
}

TEST(BoundaryTest, HoleRimBendsAwayFromThePlateFace) {
  const double r = 5.0;
  ASSERT_OK_AND_ASSIGN(const SampledShape s,
                       SampleShape(shapes::PlateWithHole(40, 40, 10, r), WithSpacing(1.0)));
  int rim = 0;
  for (const BoundarySample& b : s.net.boundary) {
    const Vec3 radial(b.position.x() - 20, b.position.y() - 20, 0);
    if (std::abs(radial.norm() - r) > 1e-6) continue;
    ++rim;
    EXPECT_LT(b.end_distance, 0.0);  // a closed edge
    EXPECT_NEAR(b.edge_length, 2 * M_PI * r, 1e-6);
    const bool on_plane = std::abs(std::abs(b.normal.z()) - 1.0) < 1e-9;
    if (on_plane) {
      // On the plate's face the rim bends away from the face (a hole):
      // geodesic curvature -1/r; the inward direction points away from
      // the axis; the edge to the bore is convex (a right angle).
      EXPECT_NEAR(b.geodesic_curvature, -1.0 / r, 1e-6);
      EXPECT_NEAR(b.normal_curvature, 0.0, 1e-6);
      EXPECT_GT(b.inward.dot(radial), 0.0);
      EXPECT_NEAR(b.dihedral, M_PI / 2, 1e-6);
    } else {
      // On the bore: the rim is a normal section of the cylinder. The bore's
      // outward normal points to the axis, the circle's curvature vector too.
      EXPECT_NEAR(b.normal_curvature, 1.0 / r, 1e-6);
      EXPECT_NEAR(b.geodesic_curvature, 0.0, 1e-6);
      EXPECT_LT(b.normal.dot(radial), 0.0);
      EXPECT_NEAR(b.dihedral, M_PI / 2, 1e-6);
    }
  }
  EXPECT_GT(rim, 4 * 31 - 8);  // two rims, each from two faces, ~2 pi r / h
}

// Whether a symmetry maps (nearly) the whole part onto itself. For an
// involution (T o T = identity: mirrors, half-turns) validation puts the two
// halves on the two sides, and patch_a U patch_b is T-invariant: its
// coverage is what T maps. Otherwise only patch_a is known to map onto the
// surface (a 90 degree turn taking one leg of an L-bracket onto the other
// covers the whole part with its two patches but maps only half of it).
bool WholePart(const Symmetry& s, double model_area, double diagonal) {
  const RigidTransform twice = s.transform.Compose(s.transform);
  const bool involution = (twice.rotation - Mat3::Identity()).norm() < 1e-3 &&
                          twice.translation.norm() < 1e-3 * diagonal;
  return involution ? s.coverage >= 0.9 : s.patch_a.area >= 0.9 * model_area;
}

// Boundary votes alone (whole-part hypotheses off) find the mirror planes
// of L-brackets made only of planes, where the paper's pairing has no point
// at all.
TEST(BoundaryTest, PlanarBracketMirrorsFoundFromBoundaryVotes) {
  const std::vector<MechanicalPart> parts = MakeMechanicalParts({});
  int tested = 0;
  for (const MechanicalPart& part : parts) {
    if (part.name != "bracket-equal" && part.name != "bracket-unequal") continue;
    SCOPED_TRACE(part.name);
    ++tested;
    ASSERT_OK_AND_ASSIGN(const SampledShape sampled,
                         SampleShape(part.shape, WithTargetPoints(8000), part.name));
    const ModelInfo& info = sampled.model.info();
    EXPECT_TRUE(sampled.net.pairing.empty());  // planes only: every point umbilic
    const std::vector<Vote> votes = ComputeBoundaryVotes(sampled.net, info.centroid, info.diagonal);
    EXPECT_GT(votes.size(), 100u);
    DetectOptions options;
    options.hypotheses.enabled = false;
    absl::StatusOr<Detection> d = DetectSymmetries(sampled.net, info, options);
    ASSERT_TRUE(d.ok()) << d.status();
    int true_mirrors = 0;
    for (const Symmetry& s : d->symmetries) {
      if (!WholePart(s, info.area, part.diagonal)) continue;
      const bool in_group = InTrueGroup(part.truth, s.transform, part.center, part.diagonal);
      EXPECT_TRUE(in_group) << IsometryClassName(s.params.cls) << " coverage " << s.coverage;
      true_mirrors += in_group && s.params.cls == IsometryClass::kReflection;
    }
    EXPECT_EQ(true_mirrors, static_cast<int>(part.truth.mirrors.size()));
  }
  EXPECT_EQ(tested, 2);
}

}  // namespace
}  // namespace isodex

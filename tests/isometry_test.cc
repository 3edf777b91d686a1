// Tests for core/isometry.h: classification into the five classes with
// canonical parameters, the inverse map, distances, features and Kabsch.
// Ground truth: transforms composed exactly from known parameters.
#include "core/isometry.h"

#include <gtest/gtest.h>

#include <cmath>
#include <ostream>
#include <random>
#include <string>
#include <vector>

namespace isodex {

// Readable gtest parameter names in failure messages.
void PrintTo(IsometryClass c, std::ostream* os) { *os << IsometryClassName(c); }

namespace {

const double kPi = std::acos(-1.0);
constexpr double kTol = 1e-9;
constexpr int kCasesPerClass = 300;

// The model: the box center +- 1 on each axis.
const Vec3 kCenter(2.0, -1.0, 0.5);
const double kDiag = 2.0 * std::sqrt(3.0);

ClassifyOptions TightOptions() {
  ClassifyOptions o;
  o.zero_angle = 1e-12;
  o.zero_shift = 1e-12;
  return o;
}

// --- exact elementary transforms -------------------------------------------

RigidTransform Linear(const Mat3& m) {
  RigidTransform t;
  t.rotation = m;
  return t;
}
// x -> m (x - c) + c.
RigidTransform AboutPoint(const Mat3& m, const Vec3& c) {
  return RigidTransform::Translation(c).Compose(Linear(m)).Compose(RigidTransform::Translation(-c));
}
// The linear part of the rotation by `angle` about `axis`.
Mat3 Rot(const Vec3& axis, double angle) { return RigidTransform::Rotation(axis, angle).rotation; }
Vec3 AnyPerpendicular(const Vec3& d) {
  const Vec3 other = std::abs(d.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  return d.cross(other).normalized();
}

// --- comparison helpers -----------------------------------------------------

::testing::AssertionResult VecNear(const char* what, const Vec3& a,
                                   const Vec3& b, double tol) {
  if ((a - b).norm() <= tol) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << what << ": (" << a.transpose() << ") vs (" << b.transpose()
         << "), diff " << (a - b).norm();
}

::testing::AssertionResult ParamsNear(const IsometryParams& a,
                                      const IsometryParams& b, double tol,
                                      double length_tol) {
  if (a.cls != b.cls) {
    return ::testing::AssertionFailure() << "class " << IsometryClassName(a.cls)
                                         << " vs " << IsometryClassName(b.cls);
  }
  if (std::abs(a.angle - b.angle) > tol) {
    return ::testing::AssertionFailure()
           << "angle " << a.angle << " vs " << b.angle;
  }
  auto r = VecNear("axis_direction", a.axis_direction, b.axis_direction, tol);
  if (!r) return r;
  r = VecNear("plane_normal", a.plane_normal, b.plane_normal, tol);
  if (!r) return r;
  r = VecNear("axis_point", a.axis_point, b.axis_point, length_tol);
  if (!r) return r;
  r = VecNear("plane_point", a.plane_point, b.plane_point, length_tol);
  if (!r) return r;
  return VecNear("translation", a.translation, b.translation, length_tol);
}

::testing::AssertionResult TransformNear(const RigidTransform& a,
                                         const RigidTransform& b, double tol,
                                         double length_tol) {
  const double dr = (a.rotation - b.rotation).norm();
  const double dt = (a.translation - b.translation).norm();
  if (dr <= tol && dt <= length_tol) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << "rotation diff " << dr << ", translation diff " << dt;
}

// --- random exact isometries ------------------------------------------------

// One isometry written several ways, with its expected canonical parameters
// for the model (kCenter, kDiag) scaled by `scale` about the origin.
struct Case {
  std::vector<RigidTransform> forms;
  IsometryParams expected;
  Vec3 reference;
};

class CaseGenerator {
 public:
  explicit CaseGenerator(uint64_t seed, double scale = 1.0)
      : rng_(seed), scale_(scale) {}

  double Uniform(double a, double b) {
    return std::uniform_real_distribution<double>(a, b)(rng_);
  }
  int Int(int n) { return std::uniform_int_distribution<int>(0, n - 1)(rng_); }
  Vec3 Unit() {
    std::normal_distribution<double> g;
    Vec3 v(g(rng_), g(rng_), g(rng_));
    return v.normalized();
  }
  Vec3 InBox() {
    return scale_ *
           (kCenter + Vec3(Uniform(-1, 1), Uniform(-1, 1), Uniform(-1, 1)));
  }
  double diag() const { return scale_ * kDiag; }

  // Angles in (0, pi], a quarter of them near-degenerate or exactly pi.
  double Angle() {
    switch (Int(12)) {
      case 0:
        return 1e-4;
      case 1:
        return kPi - 1e-4;
      case 2:
        return kPi;
      default:
        return Uniform(0.01, kPi - 0.01);
    }
  }
  // Signed lengths, some of them 1e-9 of the diagonal.
  double Length() {
    const double sign = Int(2) == 0 ? -1.0 : 1.0;
    if (Int(8) == 0) return sign * 1e-9 * diag();
    return sign * Uniform(0.01, 1.0) * diag();
  }

  Case Make(IsometryClass cls) {
    Case k;
    k.reference = InBox();
    const Vec3& ref = k.reference;
    IsometryParams& e = k.expected;
    e.cls = cls;
    switch (cls) {
      case IsometryClass::kIdentity: {
        k.forms = {Linear(Mat3::Identity()),
                   AboutPoint(Mat3::Identity(), InBox())};
        break;
      }
      case IsometryClass::kTranslation: {
        const Vec3 v = std::abs(Length()) * Unit();
        const Vec3 c = InBox();
        k.forms = {RigidTransform::Translation(v),
                   AboutPoint(Mat3::Identity(), c)
                       .Compose(RigidTransform::Translation(0.5 * v))
                       .Compose(RigidTransform::Translation(0.5 * v))};
        e.translation = v;
        break;
      }
      case IsometryClass::kRotation:
      case IsometryClass::kScrew: {
        const Vec3 a = Unit();
        const double angle = Angle();
        const Vec3 c = InBox();
        const double l1 = Length(), l2 = Length();
        const double s = cls == IsometryClass::kScrew ? Length() : 0.0;
        const Vec3 shift = s * a;
        k.forms = {
            RigidTransform::Translation(shift).Compose(RigidTransform::Rotation(a, angle, c)),
            RigidTransform::Rotation(-a, -angle, c + l1 * a)
                .Compose(RigidTransform::Translation(shift)),
            RigidTransform::Translation(shift).Compose(
                RigidTransform::Rotation(-a, 2.0 * kPi - angle, c - l2 * a)),
        };
        e.angle = angle;
        e.axis_direction = angle == kPi ? CanonicalDirection(a) : a;
        e.axis_point = c + (ref - c).dot(a) * a;
        e.translation = shift;
        break;
      }
      case IsometryClass::kReflection:
      case IsometryClass::kGlideReflection: {
        const Vec3 m = Unit();
        const Vec3 p = InBox();
        const Vec3 in_plane = AnyPerpendicular(m);
        const Vec3 glide =
            cls == IsometryClass::kGlideReflection
                ? Vec3(Length() * Rot(m, Uniform(0, 2 * kPi)) * in_plane)
                : Vec3::Zero();
        k.forms = {
            RigidTransform::Translation(glide).Compose(RigidTransform::Mirror(m, p)),
            RigidTransform::Mirror(-m, p + Length() * in_plane)
                .Compose(RigidTransform::Translation(glide)),
            RigidTransform::Translation(2.0 * p.dot(m) * m + glide)
                .Compose(Linear(MirrorMatrix(m))),
        };
        e.plane_normal = CanonicalDirection(m);
        e.plane_point = ref - (ref - p).dot(m) * m;
        e.translation = glide;
        break;
      }
      case IsometryClass::kRotoreflection: {
        const Vec3 d = Unit();
        const double angle = Angle();
        const Vec3 c = InBox();
        k.forms = {
            AboutPoint(Rot(d, angle) * MirrorMatrix(d), c),
            AboutPoint(MirrorMatrix(-d) * Rot(-d, -angle), c),
            RigidTransform::Rotation(d, angle - 2.0 * kPi, c).Compose(RigidTransform::Mirror(d, c)),
        };
        e.angle = angle;
        e.axis_direction = angle == kPi ? Vec3::UnitZ() : d;
        e.plane_normal = e.axis_direction;
        e.axis_point = c;
        e.plane_point = c;
        break;
      }
    }
    return k;
  }

 private:
  std::mt19937_64 rng_;
  double scale_;
};

const IsometryClass kAllClasses[] = {
    IsometryClass::kIdentity,       IsometryClass::kTranslation,
    IsometryClass::kRotation,       IsometryClass::kScrew,
    IsometryClass::kReflection,     IsometryClass::kGlideReflection,
    IsometryClass::kRotoreflection,
};

const IsometryClass kNonIdentityClasses[] = {
    IsometryClass::kTranslation,     IsometryClass::kRotation,
    IsometryClass::kScrew,           IsometryClass::kReflection,
    IsometryClass::kGlideReflection, IsometryClass::kRotoreflection,
};

// --- names and small helpers ------------------------------------------------

TEST(IsometryClassTest, NamesAndKinds) {
  struct ClassCase {
    IsometryClass cls;
    const char* name;
    bool indirect;
    int dimension;  // IsometryClassDimension
  };
  const ClassCase cases[] = {
      {IsometryClass::kIdentity, "identity", false, 0},
      {IsometryClass::kTranslation, "translation", false, 3},
      {IsometryClass::kRotation, "rotation", false, 4},
      {IsometryClass::kScrew, "screw", false, 5},
      {IsometryClass::kReflection, "reflection", true, 3},
      {IsometryClass::kGlideReflection, "glide_reflection", true, 5},
      {IsometryClass::kRotoreflection, "rotoreflection", true, 4},
  };
  for (const ClassCase& c : cases) {
    SCOPED_TRACE(c.name);
    EXPECT_EQ(IsometryClassName(c.cls), c.name);
    EXPECT_EQ(IsIndirect(c.cls), c.indirect);
    EXPECT_EQ(IsometryClassDimension(c.cls), c.dimension);
  }
}

// The factories equal the transforms composed about their point from the
// matrices of their definitions (Eigen's rotation, I - 2 n n^T with n
// normalised).
TEST(RigidTransformTest, FactoriesEqualTheirDefinitions) {
  const Vec3 n(0.3, -1.2, 0.4);  // not unit: the factories normalise
  const Vec3 u = n.normalized();
  const Vec3 p(1.5, -0.5, 2.0);
  const Mat3 mirror = Mat3::Identity() - 2.0 * u * u.transpose();
  struct FactoryCase {
    const char* name;
    RigidTransform made, defined;
  };
  const FactoryCase cases[] = {
      {"translation", RigidTransform::Translation(Vec3(1, -2, 3)),
       RigidTransform{Mat3::Identity(), Vec3(1, -2, 3)}},
      {"mirror matrix", Linear(MirrorMatrix(u)), Linear(mirror)},
      {"mirror through a point", RigidTransform::Mirror(n, p), AboutPoint(mirror, p)},
      {"mirror at an offset", RigidTransform::Mirror(n, 0.7), AboutPoint(mirror, 0.7 * u)},
      {"rotation about the origin", RigidTransform::Rotation(n, 0.9),
       Linear(Eigen::AngleAxisd(0.9, u).matrix())},
      {"rotation about a point", RigidTransform::Rotation(n, 2.5, p),
       AboutPoint(Eigen::AngleAxisd(2.5, u).matrix(), p)},
  };
  for (const FactoryCase& c : cases) {
    SCOPED_TRACE(c.name);
    EXPECT_TRUE(TransformNear(c.made, c.defined, 1e-15, 1e-14));
  }
}

// What each factory fixes and moves: a mirror fixes its plane and swaps
// its two sides, a rotation fixes its axis and turns the plane across it
// right-handed by the angle.
TEST(RigidTransformTest, FactoriesFixTheirPlaneOrAxis) {
  const Vec3 n(0.3, -1.2, 0.4);
  const Vec3 u = n.normalized();
  const Vec3 v = AnyPerpendicular(u), w = u.cross(v);
  const Vec3 p(1.5, -0.5, 2.0);
  for (const RigidTransform& m :
       {RigidTransform::Mirror(n, p), RigidTransform::Mirror(n, p.dot(u))}) {
    EXPECT_TRUE(
        VecNear("in the plane", m.Apply(p + 2.0 * v - 3.0 * w), p + 2.0 * v - 3.0 * w, 1e-14));
    EXPECT_TRUE(VecNear("across the plane", m.Apply(p + 0.8 * u), p - 0.8 * u, 1e-14));
    EXPECT_NEAR(m.rotation.determinant(), -1.0, 1e-15);
  }
  const RigidTransform r = RigidTransform::Rotation(n, 0.6, p);
  EXPECT_TRUE(VecNear("on the axis", r.Apply(p + 4.0 * u), p + 4.0 * u, 1e-14));
  EXPECT_TRUE(
      VecNear("across the axis", r.Apply(p + v), p + std::cos(0.6) * v + std::sin(0.6) * w, 1e-14));
  EXPECT_NEAR(r.rotation.determinant(), 1.0, 1e-15);
  EXPECT_TRUE(VecNear("shift", RigidTransform::Translation(v).Apply(p), p + v, 0.0));
}

TEST(RigidTransformTest, InverseAndCompose) {
  CaseGenerator gen(11);
  for (int i = 0; i < 50; ++i) {
    const RigidTransform a = gen.Make(IsometryClass::kScrew).forms[0];
    const RigidTransform b = gen.Make(IsometryClass::kRotoreflection).forms[0];
    const Vec3 x = gen.InBox();
    EXPECT_TRUE(
        VecNear("compose", a.Compose(b).Apply(x), a.Apply(b.Apply(x)), 1e-12));
    EXPECT_TRUE(VecNear("inverse", a.Inverse().Apply(a.Apply(x)), x, 1e-12));
    EXPECT_TRUE(VecNear("inverse", b.Apply(b.Inverse().Apply(x)), x, 1e-12));
    EXPECT_TRUE(VecNear("linear", a.ApplyLinear(x),
                        a.Apply(x) - a.Apply(Vec3::Zero()), 1e-12));
  }
}

TEST(CanonicalDirectionTest, LargestComponentPositive) {
  EXPECT_EQ(CanonicalDirection(Vec3(0.1, -0.9, 0.2)), Vec3(-0.1, 0.9, -0.2));
  EXPECT_EQ(CanonicalDirection(Vec3(0.1, 0.9, 0.2)), Vec3(0.1, 0.9, 0.2));
  EXPECT_EQ(CanonicalDirection(Vec3(0, 0, -1)), Vec3(0, 0, 1));
  // Ties: x before y before z.
  EXPECT_EQ(CanonicalDirection(Vec3(-0.5, 0.5, 0)), Vec3(0.5, -0.5, 0));
  EXPECT_EQ(CanonicalDirection(Vec3(0, -0.5, 0.5)), Vec3(0, 0.5, -0.5));
  CaseGenerator gen(3);
  for (int i = 0; i < 100; ++i) {
    const Vec3 d = gen.Unit();
    EXPECT_EQ(CanonicalDirection(d), CanonicalDirection(-d));
    const Vec3 c = CanonicalDirection(d);
    EXPECT_TRUE(c == d || c == -d);
  }
}

// --- classification of exact isometries ------------------------------------

void CheckExactCases(IsometryClass cls, double scale, uint64_t seed) {
  CaseGenerator gen(seed, scale);
  const double length_tol = kTol * scale;
  for (int i = 0; i < kCasesPerClass; ++i) {
    const Case k = gen.Make(cls);
    for (size_t f = 0; f < k.forms.size(); ++f) {
      SCOPED_TRACE("case " + std::to_string(i) + " form " + std::to_string(f));
      const IsometryParams p =
          ClassifyIsometry(k.forms[f], k.reference, gen.diag(), TightOptions());
      ASSERT_TRUE(ParamsNear(p, k.expected, kTol, length_tol));
      ASSERT_TRUE(
          TransformNear(TransformFromParams(p), k.forms[f], kTol, length_tol));
    }
  }
}

class ExactClassTest : public ::testing::TestWithParam<IsometryClass> {};

TEST_P(ExactClassTest, RecoversCanonicalParameters) {
  CheckExactCases(GetParam(), 1.0, 100 + static_cast<int>(GetParam()));
}

TEST_P(ExactClassTest, ScaleInvariant) {
  CheckExactCases(GetParam(), 1e3, 200 + static_cast<int>(GetParam()));
  CheckExactCases(GetParam(), 1e-3, 300 + static_cast<int>(GetParam()));
}

INSTANTIATE_TEST_SUITE_P(
    AllClasses, ExactClassTest, ::testing::ValuesIn(kAllClasses),
    [](const ::testing::TestParamInfo<IsometryClass>& info) {
      return std::string(IsometryClassName(info.param));
    });

TEST(ClassifyIsometryTest, ParamsRoundTripThroughTransform) {
  // ClassifyIsometry(TransformFromParams(p)) == p for canonical p.
  CaseGenerator gen(7);
  for (IsometryClass cls : kAllClasses) {
    for (int i = 0; i < 100; ++i) {
      const Case k = gen.Make(cls);
      const IsometryParams p =
          ClassifyIsometry(k.forms[0], k.reference, kDiag, TightOptions());
      const IsometryParams q = ClassifyIsometry(
          TransformFromParams(p), k.reference, kDiag, TightOptions());
      ASSERT_TRUE(ParamsNear(p, q, kTol, kTol)) << IsometryClassName(cls);
    }
  }
}

TEST(ClassifyIsometryTest, FixedPointsAreFixed) {
  // Rotation axes, reflection planes and rotoreflection centres are fixed;
  // screws and glides move points on them by their shift.
  CaseGenerator gen(8);
  for (int i = 0; i < 200; ++i) {
    const Case rot = gen.Make(IsometryClass::kRotation);
    const IsometryParams r =
        ClassifyIsometry(rot.forms[0], rot.reference, kDiag, TightOptions());
    if (r.angle > 0.01) {  // the axis point is ill-conditioned below
      const Vec3 x = r.axis_point + gen.Uniform(-3, 3) * r.axis_direction;
      EXPECT_TRUE(VecNear("axis", rot.forms[0].Apply(x), x, 1e-12));
    }
    const Case gl = gen.Make(IsometryClass::kGlideReflection);
    const IsometryParams g =
        ClassifyIsometry(gl.forms[0], gl.reference, kDiag, TightOptions());
    const Vec3 y = g.plane_point + 2.0 * AnyPerpendicular(g.plane_normal);
    EXPECT_TRUE(
        VecNear("glide", gl.forms[0].Apply(y), y + g.translation, 1e-12));
    EXPECT_NEAR(g.translation.dot(g.plane_normal), 0.0, 1e-12);
    EXPECT_NEAR((g.plane_point - gl.reference).cross(g.plane_normal).norm(),
                0.0, 1e-12);  // plane point is the foot of the reference
  }
}

// --- thresholds -------------------------------------------------------------

TEST(ClassifyThresholdTest, TinyRotationIsTranslation) {
  const ClassifyOptions options;  // zero_angle 1e-6
  const Vec3 t(0.3, -0.2, 0.1);
  const RigidTransform tr =
      RigidTransform::Translation(t).Compose(Linear(Rot(Vec3(1, 2, 3).normalized(), 1e-8)));
  const IsometryParams p = ClassifyIsometry(tr, kCenter, kDiag, options);
  EXPECT_EQ(p.cls, IsometryClass::kTranslation);
  EXPECT_TRUE(VecNear("translation", p.translation, t, 1e-15));
  // Above the threshold it is a screw (t has a component along the axis).
  const RigidTransform sc =
      RigidTransform::Translation(t).Compose(Linear(Rot(Vec3(1, 2, 3).normalized(), 1e-5)));
  EXPECT_EQ(ClassifyIsometry(sc, kCenter, kDiag, options).cls,
            IsometryClass::kScrew);
}

TEST(ClassifyThresholdTest, TinyShiftIsRotation) {
  const ClassifyOptions options;  // zero_shift 1e-6
  const Vec3 a = Vec3(-1, 2, 0.5).normalized();
  const Vec3 c = kCenter + Vec3(0.2, 0.1, -0.3);
  const RigidTransform small =
      RigidTransform::Translation(1e-8 * kDiag * a).Compose(RigidTransform::Rotation(a, 0.7, c));
  const IsometryParams p = ClassifyIsometry(small, kCenter, kDiag, options);
  EXPECT_EQ(p.cls, IsometryClass::kRotation);
  EXPECT_NEAR(p.angle, 0.7, 1e-12);
  EXPECT_TRUE(VecNear("axis", p.axis_direction, a, 1e-12));
  EXPECT_TRUE(p.translation.isZero());
  const RigidTransform big =
      RigidTransform::Translation(1e-4 * kDiag * a).Compose(RigidTransform::Rotation(a, 0.7, c));
  const IsometryParams q = ClassifyIsometry(big, kCenter, kDiag, options);
  EXPECT_EQ(q.cls, IsometryClass::kScrew);
  EXPECT_TRUE(VecNear("shift", q.translation, 1e-4 * kDiag * a, 1e-15));
}

TEST(ClassifyThresholdTest, Identity) {
  const ClassifyOptions options;
  EXPECT_EQ(ClassifyIsometry(RigidTransform(), kCenter, kDiag, options).cls,
            IsometryClass::kIdentity);
  EXPECT_EQ(
      ClassifyIsometry(RigidTransform::Translation(Vec3(1e-8, 0, 0)), kCenter, kDiag, options).cls,
      IsometryClass::kIdentity);
  EXPECT_EQ(ClassifyIsometry(RigidTransform::Rotation(Vec3::UnitY(), 1e-9, kCenter), kCenter, kDiag,
                             options)
                .cls,
            IsometryClass::kIdentity);
  // Zero tolerances still classify the exact identity.
  ClassifyOptions zero;
  zero.zero_angle = 0.0;
  zero.zero_shift = 0.0;
  EXPECT_EQ(ClassifyIsometry(RigidTransform(), kCenter, kDiag, zero).cls,
            IsometryClass::kIdentity);
  EXPECT_EQ(
      ClassifyIsometry(RigidTransform::Translation(Vec3(1e-8, 0, 0)), kCenter, kDiag, zero).cls,
      IsometryClass::kTranslation);
}

TEST(ClassifyThresholdTest, NearHalfTurnSnapsToPi) {
  const ClassifyOptions options;                     // zero_angle 1e-6
  const Vec3 a = Vec3(0.3, -0.9, 0.1).normalized();  // canonical is -a
  for (double angle : {kPi - 1e-8, kPi, kPi + 1e-8}) {
    for (double sign : {1.0, -1.0}) {
      const IsometryParams p = ClassifyIsometry(RigidTransform::Rotation(sign * a, angle, kCenter),
                                                kCenter, kDiag, options);
      EXPECT_EQ(p.cls, IsometryClass::kRotation);
      EXPECT_EQ(p.angle, kPi);
      EXPECT_TRUE(VecNear("axis", p.axis_direction, -a, 1e-7));
      // The axis point is on the true axis of the unsnapped rotation.
      EXPECT_TRUE(VecNear("axis point", p.axis_point, kCenter, 1e-12));
    }
  }
}

TEST(ClassifyThresholdTest, IndirectThresholds) {
  const ClassifyOptions options;
  const Vec3 m = Vec3(0.2, 0.3, -0.9).normalized();
  const Vec3 p0 = kCenter + Vec3(0.1, 0.2, 0.3);
  const Vec3 g = 1e-8 * kDiag * AnyPerpendicular(m);
  // A glide below zero_shift is a reflection.
  EXPECT_EQ(ClassifyIsometry(RigidTransform::Translation(g).Compose(RigidTransform::Mirror(m, p0)),
                             kCenter, kDiag, options)
                .cls,
            IsometryClass::kReflection);
  EXPECT_EQ(
      ClassifyIsometry(RigidTransform::Translation(1e4 * g).Compose(RigidTransform::Mirror(m, p0)),
                       kCenter, kDiag, options)
          .cls,
      IsometryClass::kGlideReflection);
  // A rotoreflection below zero_angle is a reflection in the same plane.
  const IsometryParams r = ClassifyIsometry(
      AboutPoint(Rot(m, 1e-8) * MirrorMatrix(m), p0), kCenter, kDiag, options);
  EXPECT_EQ(r.cls, IsometryClass::kReflection);
  EXPECT_TRUE(VecNear("normal", r.plane_normal, -m, 1e-7));  // canonical
  EXPECT_NEAR((r.plane_point - p0).dot(m), 0.0, 1e-7);
  EXPECT_EQ(ClassifyIsometry(AboutPoint(Rot(m, 1e-5) * MirrorMatrix(m), p0),
                             kCenter, kDiag, options)
                .cls,
            IsometryClass::kRotoreflection);
}

TEST(ClassifyThresholdTest, PointInversion) {
  const Vec3 c = kCenter + Vec3(0.4, -0.3, 0.2);
  for (double eps : {0.0, 1e-8}) {
    const RigidTransform inv = AboutPoint(
        Rot(Vec3(1, 1, 0).normalized(), kPi - eps) * MirrorMatrix(Vec3(1, 1, 0).normalized()), c);
    const IsometryParams p =
        ClassifyIsometry(inv, kCenter, kDiag, ClassifyOptions());
    EXPECT_EQ(p.cls, IsometryClass::kRotoreflection);
    EXPECT_EQ(p.angle, kPi);
    EXPECT_EQ(p.axis_direction, Vec3::UnitZ());
    EXPECT_TRUE(VecNear("centre", p.axis_point, c, 1e-12));  // true centre
    EXPECT_TRUE(TransformNear(TransformFromParams(p), inv, 1e-7, 1e-7));
  }
}

// --- distances --------------------------------------------------------------

// A vote: the classified isometry and the midpoint of a point and its image.
struct Vote {
  IsometryParams params;
  Vec3 midpoint;
};

Vote MakeVote(const RigidTransform& t, const Vec3& p, const Vec3& reference,
              const ClassifyOptions& options = TightOptions()) {
  return {ClassifyIsometry(t, reference, kDiag, options),
          0.5 * (p + t.Apply(p))};
}

double Dist(const Vote& a, const Vote& b) {
  return IsometryDistance(a.params, a.midpoint, b.params, b.midpoint, kDiag);
}

int TermCount(IsometryClass cls) {
  switch (cls) {
    case IsometryClass::kIdentity:
      return 0;
    case IsometryClass::kTranslation:
    case IsometryClass::kReflection:
      return 2;
    case IsometryClass::kGlideReflection:
      return 3;
    default:
      return 4;
  }
}

TEST(IsometryDistanceTest, ZeroOnIdenticalAndSymmetricAndBounded) {
  CaseGenerator gen(21);
  for (IsometryClass cls : kAllClasses) {
    for (int i = 0; i < 200; ++i) {
      const Case ka = gen.Make(cls);
      const Case kb = gen.Make(cls);
      const Vote a = MakeVote(ka.forms[0], gen.InBox(), kCenter);
      const Vote b = MakeVote(kb.forms[0], gen.InBox(), kCenter);
      ASSERT_EQ(a.params.cls, cls);
      ASSERT_EQ(b.params.cls, cls);
      EXPECT_NEAR(Dist(a, a), 0.0, 1e-12) << IsometryClassName(cls);
      const double d = Dist(a, b);
      EXPECT_EQ(d, Dist(b, a)) << IsometryClassName(cls);
      EXPECT_GE(d, 0.0);
      EXPECT_LE(d, TermCount(cls)) << IsometryClassName(cls);
      // Votes of the same isometry from another point pair.
      const Vote a2 = MakeVote(ka.forms[1], gen.InBox(), kCenter);
      EXPECT_NEAR(Dist(a, a2), 0.0, 1e-8) << IsometryClassName(cls) << i;
    }
  }
}

TEST(IsometryDistanceTest, RotationWrittenWithNegatedAxisAndAngle) {
  CaseGenerator gen(22);
  for (int i = 0; i < 200; ++i) {
    const Vec3 d = gen.Unit();
    const double a = gen.Uniform(0.01, 2 * kPi - 0.01);
    const Vec3 c = gen.InBox();
    const Vec3 p = gen.InBox();
    const Vote v1 = MakeVote(RigidTransform::Rotation(d, a, c), p, kCenter);
    const Vote v2 = MakeVote(RigidTransform::Rotation(-d, -a, c), p, kCenter);
    EXPECT_NEAR(Dist(v1, v2), 0.0, 1e-10);
    EXPECT_TRUE(ParamsNear(v1.params, v2.params, 1e-10, 1e-10));
  }
}

TEST(IsometryDistanceTest, InverseIsAtDistanceZero) {
  // The votes of (p, T p) and (T p, p) for all classes.
  CaseGenerator gen(23);
  for (IsometryClass cls : kNonIdentityClasses) {
    for (int i = 0; i < 100; ++i) {
      const Case k = gen.Make(cls);
      if (k.expected.angle != 0.0 &&
          (k.expected.angle < 0.01 || k.expected.angle > kPi - 0.01)) {
        continue;  // ill-conditioned points or a sign-rule flip at pi
      }
      const RigidTransform t = k.forms[0];
      const Vec3 p = gen.InBox();
      const Vote forward = MakeVote(t, p, kCenter);
      const Vote backward = MakeVote(t.Inverse(), t.Apply(p), kCenter);
      ASSERT_EQ(backward.params.cls, cls);
      EXPECT_NEAR(Dist(forward, backward), 0.0, 1e-9) << IsometryClassName(cls);
    }
  }
}

// Distances from the first member of a one-parameter family grow strictly.
void ExpectStrictlyGrowing(const std::vector<Vote>& family,
                           const std::string& what) {
  double previous = Dist(family[0], family[0]);
  EXPECT_NEAR(previous, 0.0, 1e-12) << what;
  for (size_t k = 1; k < family.size(); ++k) {
    const double d = Dist(family[0], family[k]);
    EXPECT_GT(d, previous) << what << " step " << k;
    previous = d;
  }
}

TEST(IsometryDistanceTest, GrowsAlongSimpleFamilies) {
  const Vec3 a = Vec3(0.3, 0.5, -0.8).normalized();
  const Vec3 u = AnyPerpendicular(a);
  const Vec3 c = kCenter + Vec3(0.1, -0.2, 0.3);
  const Vec3 p = kCenter + Vec3(-0.5, 0.4, 0.2);
  const int n = 10;
  std::vector<Vote> angle, offset, tilt, shift, tr_length, tr_dir;
  std::vector<Vote> plane_offset, plane_tilt, glide, roto_angle, roto_centre;
  for (int k = 0; k < n; ++k) {
    const double s = k / static_cast<double>(n);
    angle.push_back(MakeVote(RigidTransform::Rotation(a, 0.5 + s, c), p, kCenter));
    offset.push_back(MakeVote(RigidTransform::Rotation(a, 0.5, c + 0.3 * s * u), p, kCenter));
    tilt.push_back(MakeVote(RigidTransform::Rotation(Rot(u, 0.5 * s) * a, 0.5, c), p, kCenter));
    shift.push_back(MakeVote(
        RigidTransform::Translation((0.1 + s) * a).Compose(RigidTransform::Rotation(a, 0.5, c)), p,
        kCenter));
    tr_length.push_back(MakeVote(RigidTransform::Translation((0.1 + s) * a), p, kCenter));
    tr_dir.push_back(MakeVote(RigidTransform::Translation(Rot(u, s) * a), p, kCenter));
    plane_offset.push_back(MakeVote(RigidTransform::Mirror(a, c + 0.3 * s * a), p, kCenter));
    plane_tilt.push_back(MakeVote(RigidTransform::Mirror(Rot(u, 0.5 * s) * a, c), p, kCenter));
    glide.push_back(
        MakeVote(RigidTransform::Translation((0.1 + s) * u).Compose(RigidTransform::Mirror(a, c)),
                 p, kCenter));
    roto_angle.push_back(
        MakeVote(AboutPoint(Rot(a, 0.5 + s) * MirrorMatrix(a), c), p, kCenter));
    roto_centre.push_back(
        MakeVote(AboutPoint(Rot(a, 0.5) * MirrorMatrix(a), c + 0.3 * s * u), p,
                 kCenter));
  }
  ExpectStrictlyGrowing(angle, "rotation angle");
  ExpectStrictlyGrowing(offset, "rotation axis offset");
  ExpectStrictlyGrowing(tilt, "rotation axis tilt");
  ExpectStrictlyGrowing(shift, "screw shift");
  ExpectStrictlyGrowing(tr_length, "translation length");
  ExpectStrictlyGrowing(tr_dir, "translation direction");
  ExpectStrictlyGrowing(plane_offset, "reflection plane offset");
  ExpectStrictlyGrowing(plane_tilt, "reflection plane tilt");
  ExpectStrictlyGrowing(glide, "glide length");
  ExpectStrictlyGrowing(roto_angle, "rotoreflection angle");
  ExpectStrictlyGrowing(roto_centre, "rotoreflection centre");
  // Exact values of the single-term families.
  EXPECT_NEAR(Dist(angle[0], angle[5]), 0.5 / (2 * kPi), 1e-12);
  EXPECT_NEAR(Dist(offset[0], offset[5]), 0.15 / kDiag, 1e-12);
  EXPECT_NEAR(Dist(shift[0], shift[5]), 0.5 / kDiag, 1e-12);
  EXPECT_NEAR(Dist(tr_length[0], tr_length[5]), 0.5 / kDiag, 1e-12);
  EXPECT_NEAR(Dist(plane_offset[0], plane_offset[5]), 2 * 0.15 / kDiag, 1e-12);
  EXPECT_NEAR(Dist(glide[0], glide[5]), 0.5 / kDiag, 1e-12);
  EXPECT_NEAR(Dist(roto_angle[0], roto_angle[5]), 0.5 / kPi, 1e-12);
  EXPECT_NEAR(Dist(roto_centre[0], roto_centre[5]), 0.15 / kDiag, 1e-12);
}

TEST(IsometryDistanceTest, TermsAreClamped) {
  const Vec3 a = Vec3(0.3, 0.5, -0.8).normalized();
  const Vec3 u = AnyPerpendicular(a);
  const Vec3 p = kCenter;
  // Axes, planes and shifts a thousand diagonals apart: each term is 1.
  const Vote r1 = MakeVote(RigidTransform::Rotation(a, 1.0, kCenter), p, kCenter);
  const Vote r2 = MakeVote(RigidTransform::Rotation(a, 1.0, kCenter + 1e3 * kDiag * u), p, kCenter);
  EXPECT_DOUBLE_EQ(Dist(r1, r2), 1.0);
  const Vote t1 = MakeVote(RigidTransform::Translation(0.1 * a), p, kCenter);
  const Vote t2 = MakeVote(RigidTransform::Translation(1e3 * kDiag * a), p, kCenter);
  EXPECT_DOUBLE_EQ(Dist(t1, t2), 1.0);
  const Vote m1 = MakeVote(RigidTransform::Mirror(a, kCenter), p, kCenter);
  const Vote m2 = MakeVote(RigidTransform::Mirror(a, kCenter + 1e3 * kDiag * a), p, kCenter);
  EXPECT_DOUBLE_EQ(Dist(m1, m2), 1.0);
  // Orthogonal axes, opposite angles, far axes, far shifts: 1 + 0.5 + 1 + 1.
  const Vote s1 = MakeVote(RigidTransform::Translation(1e3 * kDiag * a)
                               .Compose(RigidTransform::Rotation(a, 0.0 + 1e-3, p)),
                           p, kCenter);
  const Vote s2 = MakeVote(RigidTransform::Translation(1e-3 * u).Compose(
                               RigidTransform::Rotation(u, kPi - 1e-3, p + 1e3 * kDiag * a)),
                           p, kCenter);
  ASSERT_EQ(s1.params.cls, IsometryClass::kScrew);
  ASSERT_EQ(s2.params.cls, IsometryClass::kScrew);
  EXPECT_NEAR(Dist(s1, s2), 3.5, 1e-3);
  EXPECT_LE(Dist(s1, s2), 3.5);
}

// --- features ---------------------------------------------------------------

TEST(IsometryFeaturesTest, DimensionsAndEqualForms) {
  CaseGenerator gen(31);
  for (IsometryClass cls : kAllClasses) {
    for (int i = 0; i < 100; ++i) {
      const Case k = gen.Make(cls);
      const Vec3 mid = gen.InBox();
      const Eigen::VectorXd f0 = IsometryFeatures(
          ClassifyIsometry(k.forms[0], k.reference, kDiag, TightOptions()), mid,
          kDiag);
      ASSERT_EQ(f0.size(), IsometryFeatureDim(cls));
      ASSERT_TRUE(f0.allFinite());
      for (size_t f = 1; f < k.forms.size(); ++f) {
        const Eigen::VectorXd f1 = IsometryFeatures(
            ClassifyIsometry(k.forms[f], k.reference, kDiag, TightOptions()),
            mid, kDiag);
        EXPECT_LE((f0 - f1).norm(), 1e-9) << IsometryClassName(cls);
      }
    }
  }
}

Eigen::VectorXd FeaturesOf(const RigidTransform& t) {
  return IsometryFeatures(ClassifyIsometry(t, kCenter, kDiag, TightOptions()),
                          kCenter, kDiag);
}

TEST(IsometryFeaturesTest, SignAmbiguitiesAreFolded) {
  // Rotations just below a half-turn about a and -a are near-equal
  // isometries whose canonical axes are opposite.
  const Vec3 a = Vec3(0.6, -0.2, 0.7).normalized();
  const Vec3 c = kCenter + Vec3(0.3, 0.2, 0.1);
  const IsometryParams p1 =
      ClassifyIsometry(RigidTransform::Rotation(a, kPi - 1e-7, c), kCenter, kDiag, TightOptions());
  const IsometryParams p2 =
      ClassifyIsometry(RigidTransform::Rotation(-a, kPi - 1e-7, c), kCenter, kDiag, TightOptions());
  ASSERT_TRUE(
      VecNear("opposite axes", p1.axis_direction, -p2.axis_direction, 1e-9));
  EXPECT_LE(
      (IsometryFeatures(p1, c, kDiag) - IsometryFeatures(p2, c, kDiag)).norm(),
      1e-9);
  // Plane normals on either side of a tie of the sign rule.
  const Vec3 n1 = Vec3(1.0, -1.0 - 1e-9, 0.2).normalized();
  const Vec3 n2 = Vec3(1.0 + 1e-9, -1.0, 0.2).normalized();
  const RigidTransform m1 = RigidTransform::Mirror(n1, c);
  const RigidTransform m2 = RigidTransform::Mirror(n2, c);
  ASSERT_LT(
      ClassifyIsometry(m1, kCenter, kDiag, TightOptions())
          .plane_normal.dot(ClassifyIsometry(m2, kCenter, kDiag, TightOptions())
                                .plane_normal),
      0.0);
  EXPECT_LE((FeaturesOf(m1) - FeaturesOf(m2)).norm(), 1e-8);
  // T and its inverse, for every class.
  CaseGenerator gen(32);
  for (IsometryClass cls : kNonIdentityClasses) {
    for (int i = 0; i < 50; ++i) {
      const Case k = gen.Make(cls);
      if (k.expected.angle != 0.0 &&
          (k.expected.angle < 0.01 || k.expected.angle > kPi - 0.01)) {
        continue;
      }
      EXPECT_LE(
          (FeaturesOf(k.forms[0]) - FeaturesOf(k.forms[0].Inverse())).norm(),
          1e-9)
          << IsometryClassName(cls);
    }
  }
}

TEST(IsometryFeaturesTest, NearIsometriesGetNearFeatures) {
  CaseGenerator gen(33);
  const double eps = 1e-7;
  for (int i = 0; i < 200; ++i) {
    const Vec3 a = gen.Unit();
    const Vec3 u = AnyPerpendicular(a);
    const double angle = gen.Uniform(0.3, kPi - 0.3);
    const Vec3 c = gen.InBox();
    const Vec3 g = 0.3 * u;
    const std::vector<std::pair<RigidTransform, RigidTransform>> pairs = {
        {RigidTransform::Rotation(a, angle, c),
         RigidTransform::Rotation(Rot(u, eps) * a, angle + eps, c + eps * u)},
        {RigidTransform::Translation(0.2 * a).Compose(RigidTransform::Rotation(a, angle, c)),
         RigidTransform::Translation((0.2 + eps) * a)
             .Compose(RigidTransform::Rotation(a, angle, c))},
        {RigidTransform::Translation(0.5 * a),
         RigidTransform::Translation(Rot(u, eps) * (0.5 + eps) * a)},
        {RigidTransform::Mirror(a, c), RigidTransform::Mirror(Rot(u, eps) * a, c + eps * a)},
        {RigidTransform::Translation(g).Compose(RigidTransform::Mirror(a, c)),
         RigidTransform::Translation(g + eps * a.cross(u)).Compose(RigidTransform::Mirror(a, c))},
        {AboutPoint(Rot(a, angle) * MirrorMatrix(a), c),
         AboutPoint(Rot(a, angle + eps) * MirrorMatrix(a), c + eps * u)},
    };
    for (const auto& [t1, t2] : pairs) {
      const IsometryParams p1 =
          ClassifyIsometry(t1, kCenter, kDiag, TightOptions());
      const IsometryParams p2 =
          ClassifyIsometry(t2, kCenter, kDiag, TightOptions());
      ASSERT_EQ(p1.cls, p2.cls);
      const double df =
          (IsometryFeatures(p1, c, kDiag) - IsometryFeatures(p2, c, kDiag))
              .norm();
      EXPECT_LE(df, 100 * eps) << IsometryClassName(p1.cls);
      EXPECT_GT(df, 0.0) << IsometryClassName(p1.cls);
    }
  }
}

TEST(IsometryFeaturesTest, FeatureDistanceBoundsDirectDistance) {
  // For direct classes, d <= f^2 + 2 f with f the feature distance: each
  // term is bounded by its feature block (1 - |c| <= 1 - c^2).
  CaseGenerator gen(34);
  for (IsometryClass cls : {IsometryClass::kTranslation,
                            IsometryClass::kRotation, IsometryClass::kScrew}) {
    for (int i = 0; i < 300; ++i) {
      const Vote a = MakeVote(gen.Make(cls).forms[0], gen.InBox(), kCenter);
      const Vote b = MakeVote(gen.Make(cls).forms[0], gen.InBox(), kCenter);
      const double f = (IsometryFeatures(a.params, a.midpoint, kDiag) -
                        IsometryFeatures(b.params, b.midpoint, kDiag))
                           .norm();
      EXPECT_LE(Dist(a, b), f * f + 2 * f + 1e-12) << IsometryClassName(cls);
    }
  }
}

TEST(IsometryFeaturesTest, NearestNeighboursStayInCluster) {
  // Three clusters of noisy votes per class: the feature nearest neighbour
  // of every vote is in its cluster, as is the exact-distance one.
  CaseGenerator gen(35);
  ClassifyOptions options;  // tolerances above the noise
  options.zero_angle = 1e-3;
  options.zero_shift = 1e-3;
  for (IsometryClass cls : kNonIdentityClasses) {
    std::vector<Vote> votes;
    std::vector<int> label;
    for (int cluster = 0; cluster < 3; ++cluster) {
      Case k = gen.Make(cls);
      while ((k.expected.angle != 0.0 &&
              (k.expected.angle < 0.3 || k.expected.angle > kPi - 0.3)) ||
             ClassifyIsometry(k.forms[0], kCenter, kDiag, options).cls != cls) {
        k = gen.Make(cls);
      }
      const RigidTransform t = k.forms[0];
      for (int j = 0; j < 20; ++j) {
        // Perturb by a small rigid motion about the model centre.
        const RigidTransform noise =
            RigidTransform::Rotation(gen.Unit(), gen.Uniform(0, 1e-4), kCenter)
                .Compose(RigidTransform::Translation(1e-4 * gen.Unit()));
        const RigidTransform tn = noise.Compose(t);
        const Vote v = MakeVote(tn, gen.InBox(), kCenter, options);
        if (v.params.cls != cls) continue;
        votes.push_back(v);
        label.push_back(cluster);
      }
    }
    ASSERT_GT(votes.size(), 40u) << IsometryClassName(cls);
    for (size_t i = 0; i < votes.size(); ++i) {
      size_t best_f = i, best_d = i;
      double min_f = 1e300, min_d = 1e300;
      const Eigen::VectorXd fi =
          IsometryFeatures(votes[i].params, votes[i].midpoint, kDiag);
      for (size_t j = 0; j < votes.size(); ++j) {
        if (j == i) continue;
        const double f =
            (fi - IsometryFeatures(votes[j].params, votes[j].midpoint, kDiag))
                .norm();
        const double d = Dist(votes[i], votes[j]);
        if (f < min_f) min_f = f, best_f = j;
        if (d < min_d) min_d = d, best_d = j;
      }
      EXPECT_EQ(label[best_f], label[i]) << IsometryClassName(cls);
      EXPECT_EQ(label[best_d], label[i]) << IsometryClassName(cls);
    }
  }
}

// --- FitRigid ---------------------------------------------------------------

double Residual(const RigidTransform& t, const std::vector<Vec3>& src,
                const std::vector<Vec3>& dst) {
  double sum = 0.0;
  for (size_t i = 0; i < src.size(); ++i) {
    sum += (t.Apply(src[i]) - dst[i]).squaredNorm();
  }
  return sum;
}

std::vector<Vec3> Mapped(const RigidTransform& t,
                         const std::vector<Vec3>& src) {
  std::vector<Vec3> out;
  for (const Vec3& x : src) out.push_back(t.Apply(x));
  return out;
}

TEST(FitRigidTest, RecoversExactTransforms) {
  CaseGenerator gen(41);
  for (IsometryClass cls : kNonIdentityClasses) {
    for (int i = 0; i < 50; ++i) {
      const RigidTransform t = gen.Make(cls).forms[0];
      std::vector<Vec3> src;
      for (int j = 0; j < 3 + i % 20; ++j) src.push_back(gen.InBox());
      const RigidTransform fit = FitRigid(src, Mapped(t, src), IsIndirect(cls));
      EXPECT_TRUE(TransformNear(fit, t, kTol, kTol)) << IsometryClassName(cls);
      EXPECT_NEAR(fit.rotation.determinant(), IsIndirect(cls) ? -1.0 : 1.0,
                  1e-12);
      EXPECT_NEAR(
          (fit.rotation * fit.rotation.transpose() - Mat3::Identity()).norm(),
          0.0, 1e-12);
    }
  }
}

TEST(FitRigidTest, RequestedSignIsHonoured) {
  CaseGenerator gen(42);
  std::vector<Vec3> src;
  for (int j = 0; j < 10; ++j) src.push_back(gen.InBox());
  const RigidTransform direct = gen.Make(IsometryClass::kScrew).forms[0];
  const std::vector<Vec3> dst = Mapped(direct, src);
  const RigidTransform wrong = FitRigid(src, dst, true);
  EXPECT_NEAR(wrong.rotation.determinant(), -1.0, 1e-12);
  EXPECT_GT(Residual(wrong, src, dst), 1e-3);
  // Coplanar points fit both ways exactly; the mirror image through their
  // plane is the indirect answer.
  const Vec3 n = gen.Unit();
  const Vec3 u = AnyPerpendicular(n), v = n.cross(u);
  std::vector<Vec3> flat;
  for (int j = 0; j < 10; ++j) {
    flat.push_back(kCenter + gen.Uniform(-1, 1) * u + gen.Uniform(-1, 1) * v);
  }
  const std::vector<Vec3> flat_dst = Mapped(direct, flat);
  EXPECT_TRUE(
      TransformNear(FitRigid(flat, flat_dst, false), direct, kTol, kTol));
  const RigidTransform mirrored = FitRigid(flat, flat_dst, true);
  EXPECT_NEAR(Residual(mirrored, flat, flat_dst), 0.0, 1e-18);
  EXPECT_TRUE(
      TransformNear(mirrored, direct.Compose(RigidTransform::Mirror(n, kCenter)), kTol, kTol));
  // Empty input: identity.
  const RigidTransform empty = FitRigid({}, {}, false);
  EXPECT_EQ(empty.rotation, Mat3::Identity());
  EXPECT_EQ(empty.translation, Vec3::Zero());
}

TEST(FitRigidTest, LeastSquaresWithNoise) {
  CaseGenerator gen(43);
  std::normal_distribution<double> noise(0.0, 1e-2);
  std::mt19937_64 rng(44);
  for (bool indirect : {false, true}) {
    for (int i = 0; i < 20; ++i) {
      const RigidTransform t =
          gen.Make(indirect ? IsometryClass::kRotoreflection
                            : IsometryClass::kRotation)
              .forms[0];
      std::vector<Vec3> src, dst;
      for (int j = 0; j < 30; ++j) {
        src.push_back(gen.InBox());
        dst.push_back(t.Apply(src.back()) +
                      Vec3(noise(rng), noise(rng), noise(rng)));
      }
      const RigidTransform fit = FitRigid(src, dst, indirect);
      const double best = Residual(fit, src, dst);
      EXPECT_LE(best, Residual(t, src, dst));
      EXPECT_TRUE(TransformNear(fit, t, 0.05, 0.2));
      // No nearby rigid motion of the same handedness does better.
      for (int j = 0; j < 100; ++j) {
        const RigidTransform nudge =
            RigidTransform::Translation(1e-3 * gen.Unit())
                .Compose(RigidTransform::Rotation(gen.Unit(), 1e-3, gen.InBox()));
        EXPECT_GE(Residual(nudge.Compose(fit), src, dst), best);
      }
      // The centroid maps to the centroid.
      Vec3 src_mean = Vec3::Zero(), dst_mean = Vec3::Zero();
      for (size_t j = 0; j < src.size(); ++j) {
        src_mean += src[j] / src.size();
        dst_mean += dst[j] / dst.size();
      }
      EXPECT_TRUE(VecNear("centroid", fit.Apply(src_mean), dst_mean, 1e-12));
    }
  }
}

}  // namespace
}  // namespace isodex

#include "tests/util/synthetic_net.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <utility>

#include "core/point_grid.h"

namespace isodex::synthetic {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Largest length of a few iso-parameter curves of `patch` along u
// (along_u) or v.
double IsoLength(const Patch& patch, bool along_u) {
  constexpr int kCurves = 5, kSegments = 128;
  double longest = 0.0;
  for (int c = 0; c < kCurves; ++c) {
    const double w = static_cast<double>(c) / (kCurves - 1);
    double length = 0.0;
    Vec3 previous;
    for (int s = 0; s <= kSegments; ++s) {
      const double f = static_cast<double>(s) / kSegments;
      const double u = along_u ? patch.u0 + f * (patch.u1 - patch.u0)
                               : patch.u0 + w * (patch.u1 - patch.u0);
      const double v = along_u ? patch.v0 + w * (patch.v1 - patch.v0)
                               : patch.v0 + f * (patch.v1 - patch.v0);
      const Vec3 p = patch.surface(u, v).position;
      if (s > 0) length += (p - previous).norm();
      previous = p;
    }
    longest = std::max(longest, length);
  }
  return longest;
}

// Derivatives with respect to (u', v') when (u, v) = J (u', v') + const.
SurfaceDerivatives Reparameterise(const SurfaceDerivatives& d,
                                  const Eigen::Matrix2d& j) {
  const Vec3 first[2] = {d.su, d.sv};
  const Vec3 second[2][2] = {{d.suu, d.suv}, {d.suv, d.svv}};
  auto d1 = [&](int a) { return Vec3(j(0, a) * first[0] + j(1, a) * first[1]); };
  auto d2 = [&](int a, int b) {
    Vec3 s = Vec3::Zero();
    for (int p = 0; p < 2; ++p)
      for (int q = 0; q < 2; ++q) s += j(p, a) * j(q, b) * second[p][q];
    return s;
  };
  return {d1(0), d1(1), d2(0, 0), d2(0, 1), d2(1, 1)};
}

SurfaceDerivatives Rotate(const SurfaceDerivatives& d, const Mat3& r) {
  return {r * d.su, r * d.sv, r * d.suu, r * d.suv, r * d.svv};
}

}  // namespace

Patch HeightPatch(std::function<HeightSample(double, double)> f, double x0,
                  double x1, double y0, double y1) {
  Patch p;
  p.u0 = x0;
  p.u1 = x1;
  p.v0 = y0;
  p.v1 = y1;
  p.surface = [f = std::move(f)](double x, double y) {
    const HeightSample h = f(x, y);
    SurfaceSample s;
    s.position = Vec3(x, y, h.f);
    s.derivatives = {Vec3(1, 0, h.fx), Vec3(0, 1, h.fy), Vec3(0, 0, h.fxx),
                     Vec3(0, 0, h.fxy), Vec3(0, 0, h.fyy)};
    return s;
  };
  return p;
}

Patch FreeFormBump() {
  return HeightPatch(
      [](double x, double y) {
        HeightSample h;
        // Polynomial part.
        h.f = 0.35 * x * x - 0.15 * y * y + 0.12 * x * x * x -
              0.08 * x * x * y + 0.1 * x * y * y + 0.07 * y * y * y;
        h.fx = 0.7 * x + 0.36 * x * x - 0.16 * x * y + 0.1 * y * y;
        h.fy = -0.3 * y - 0.08 * x * x + 0.2 * x * y + 0.21 * y * y;
        h.fxx = 0.7 + 0.72 * x - 0.16 * y;
        h.fxy = -0.16 * x + 0.2 * y;
        h.fyy = -0.3 + 0.2 * x + 0.42 * y;
        // Gaussian bump A exp(-((x-a)^2 + (y-b)^2) / w).
        constexpr double kA = 0.25, kX = 0.3, kY = -0.2, kW = 0.5;
        const double dx = x - kX, dy = y - kY;
        const double g = kA * std::exp(-(dx * dx + dy * dy) / kW);
        h.f += g;
        h.fx += g * (-2 * dx / kW);
        h.fy += g * (-2 * dy / kW);
        h.fxx += g * (4 * dx * dx / (kW * kW) - 2 / kW);
        h.fxy += g * (4 * dx * dy / (kW * kW));
        h.fyy += g * (4 * dy * dy / (kW * kW) - 2 / kW);
        return h;
      },
      -1, 1, -1, 1);
}

Patch Saddle() {
  return HeightPatch(
      [](double x, double y) {
        HeightSample h;
        // The y^3 and x^2 y terms break the mirror symmetry y -> -y.
        h.f = 0.4 * (x * x - y * y) + 0.05 * x * x * x + 0.04 * x * y * y +
              0.06 * y * y * y + 0.03 * x * x * y;
        h.fx = 0.8 * x + 0.15 * x * x + 0.04 * y * y + 0.06 * x * y;
        h.fy = -0.8 * y + 0.08 * x * y + 0.18 * y * y + 0.03 * x * x;
        h.fxx = 0.8 + 0.3 * x + 0.06 * y;
        h.fxy = 0.08 * y + 0.06 * x;
        h.fyy = -0.8 + 0.08 * x + 0.36 * y;
        return h;
      },
      -1, 1, -1, 1);
}

Patch WavyPatch() {
  return HeightPatch(
      [](double x, double y) {
        HeightSample h;
        // a sin(p x + q y) + b cos(r x + s y)
        constexpr double kA = 0.12, kP = 2.1, kQ = 0.7;
        constexpr double kB = 0.09, kR = -0.6, kS = 1.7;
        const double s1 = std::sin(kP * x + kQ * y);
        const double c1 = std::cos(kP * x + kQ * y);
        const double s2 = std::sin(kR * x + kS * y);
        const double c2 = std::cos(kR * x + kS * y);
        h.f = kA * s1 + kB * c2;
        h.fx = kA * kP * c1 - kB * kR * s2;
        h.fy = kA * kQ * c1 - kB * kS * s2;
        h.fxx = -kA * kP * kP * s1 - kB * kR * kR * c2;
        h.fxy = -kA * kP * kQ * s1 - kB * kR * kS * c2;
        h.fyy = -kA * kQ * kQ * s1 - kB * kS * kS * c2;
        return h;
      },
      -1, 1, -1, 1);
}

Patch FlatPatch() {
  return HeightPatch([](double, double) { return HeightSample{}; }, -1, 1, -1,
                     1);
}

Patch CylinderPatch(double radius, double angle, double length) {
  Patch p;
  p.u0 = 0.0;
  p.u1 = angle;
  p.v0 = 0.0;
  p.v1 = length;
  p.surface = [radius](double u, double v) {
    SurfaceSample s;
    const double c = std::cos(u), sn = std::sin(u);
    s.position = Vec3(radius * c, radius * sn, v);
    s.derivatives = {Vec3(-radius * sn, radius * c, 0), Vec3(0, 0, 1),
                     Vec3(-radius * c, -radius * sn, 0), Vec3::Zero(),
                     Vec3::Zero()};
    return s;
  };
  return p;
}

Scene BuildScene(const Patch& patch, const std::vector<Placement>& placements,
                 double spacing, int32_t pairing_count, uint64_t seed) {
  // One set of steps for all copies, from the untransformed patch.
  const int32_t nu = std::max(
      2, static_cast<int32_t>(std::ceil(IsoLength(patch, true) / spacing)) + 1);
  const int32_t nv = std::max(
      2, static_cast<int32_t>(std::ceil(IsoLength(patch, false) / spacing)) +
             1);
  const double du = (patch.u1 - patch.u0) / (nu - 1);
  const double dv = (patch.v1 - patch.v0) / (nv - 1);

  Scene scene;
  std::vector<FaceGrid> grids;
  std::vector<Vec3> base_by_cell;  // all cells, grid after grid
  for (size_t f = 0; f < placements.size(); ++f) {
    const Placement& pl = placements[f];
    // The copy's own parameters (a, b) on [0, na-1] x [0, nb-1] grid
    // units map to the patch's (u, v) through a signed permutation.
    Eigen::Matrix2d perm = pl.swap_uv ? Eigen::Matrix2d{{0, 1}, {1, 0}}
                                      : Eigen::Matrix2d::Identity();
    Eigen::Matrix2d flip = Eigen::Matrix2d::Identity();
    if (pl.reverse_u) flip(0, 0) = -1;
    if (pl.reverse_v) flip(1, 1) = -1;
    // (u, v) = centre + flip * perm * (a', b') with (a', b') the copy's
    // parameters relative to its own centre, both in patch units.
    const Eigen::Matrix2d jacobian = flip * perm;
    const bool reversed =
        (jacobian.determinant() < 0) != (pl.transform.rotation.determinant() < 0);
    const Eigen::Vector2d centre(0.5 * (patch.u0 + patch.u1),
                                 0.5 * (patch.v0 + patch.v1));
    const Eigen::Vector2d half(0.5 * (patch.u1 - patch.u0),
                               0.5 * (patch.v1 - patch.v0));
    // The copy's parameter box: the patch's, permuted.
    const Eigen::Vector2d copy_half = (perm * half).cwiseAbs();
    const Eigen::Vector2d copy_step =
        pl.step_scale * (perm * Eigen::Vector2d(du, dv)).cwiseAbs();
    const int32_t cnu = static_cast<int32_t>(
        std::floor(2.0 * copy_half(0) / copy_step(0) + 1e-9)) + 1;
    const int32_t cnv = static_cast<int32_t>(
        std::floor(2.0 * copy_half(1) / copy_step(1) + 1e-9)) + 1;

    FaceGrid g;
    g.face = static_cast<int32_t>(f);
    g.nu = cnu;
    g.nv = cnv;
    g.cells.resize(static_cast<size_t>(cnu) * cnv);
    g.inside.assign(g.cells.size(), 0);
    for (int32_t j = 0; j < cnv; ++j) {
      for (int32_t i = 0; i < cnu; ++i) {
        const Eigen::Vector2d local(
            -copy_half(0) + (i + pl.grid_shift) * copy_step(0),
            -copy_half(1) + (j + pl.grid_shift) * copy_step(1));
        const Eigen::Vector2d uv = centre + jacobian * local;
        const size_t c = static_cast<size_t>(j) * cnu + i;
        const double slack = 1e-9;
        const bool inside =
            uv(0) >= patch.u0 - slack * du && uv(0) <= patch.u1 + slack * du &&
            uv(1) >= patch.v0 - slack * dv && uv(1) <= patch.v1 + slack * dv;
        const SurfaceSample s = patch.surface(uv(0), uv(1));
        const SurfaceDerivatives d = Rotate(
            Reparameterise(s.derivatives, jacobian), pl.transform.rotation);
        const PrincipalFrame frame = ComputePrincipalFrame(d, reversed);
        SamplePoint& p = g.cells[c];
        p.position = pl.transform.Apply(s.position);
        p.normal = frame.normal;
        p.t1 = frame.t1;
        p.t2 = frame.t2;
        p.k1 = frame.k1;
        p.k2 = frame.k2;
        p.umbilic = frame.umbilic;
        p.u = local(0);
        p.v = local(1);
        p.area = d.su.cross(d.sv).norm() * copy_step(0) * copy_step(1);
        g.inside[c] = inside && frame.valid;
        if (g.inside[c]) base_by_cell.push_back(s.position);
      }
    }
    grids.push_back(std::move(g));
    scene.transforms.push_back(pl.transform);
  }
  scene.net = AssembleNet(grids, {}, spacing, 0.0);
  // AssembleNet keeps inside cells grid by grid, in cell order.
  scene.base_positions = std::move(base_by_cell);
  for (const SamplePoint& p : scene.net.points) scene.box.Add(p.position);
  scene.net.pairing = ChoosePairingSubset(
      scene.net, pairing_count < 0 ? scene.net.size() : pairing_count, seed);
  return scene;
}

RigidTransform TrueTransform(const Scene& scene, int32_t a, int32_t b) {
  const RigidTransform& ta = scene.transforms[scene.net.points[a].face];
  const RigidTransform& tb = scene.transforms[scene.net.points[b].face];
  return tb.Compose(ta.Inverse());
}

std::array<int, 2> TrueSigns(const Scene& scene, int32_t a, int32_t b) {
  const Mat3 r = TrueTransform(scene, a, b).rotation;
  const SamplePoint& pa = scene.net.points[a];
  const SamplePoint& pb = scene.net.points[b];
  return {pb.t1.dot(r * pa.t1) >= 0 ? 1 : -1,
          pb.t2.dot(r * pa.t2) >= 0 ? 1 : -1};
}

std::vector<PointPair> TrueImagePairs(const Scene& scene,
                                      const std::vector<int32_t>& ids,
                                      double tolerance) {
  const double cell = std::max(tolerance, scene.net.spacing);
  PointGrid grid(scene.base_positions, cell, ids);
  std::vector<PointPair> pairs;
  std::vector<int32_t> near;
  const int32_t faces = static_cast<int32_t>(scene.transforms.size());
  std::vector<std::pair<double, int32_t>> best(faces);
  for (int32_t a : ids) {
    grid.Within(scene.base_positions[a], tolerance, &near);
    std::fill(best.begin(), best.end(), std::make_pair(0.0, -1));
    const int32_t fa = scene.net.points[a].face;
    for (int32_t b : near) {
      const int32_t fb = scene.net.points[b].face;
      if (fb == fa) continue;
      const double d =
          (scene.base_positions[b] - scene.base_positions[a]).squaredNorm();
      if (best[fb].second < 0 || std::make_pair(d, b) < best[fb])
        best[fb] = {d, b};
    }
    for (const auto& [d, b] : best)
      if (b >= 0) pairs.push_back({std::min(a, b), std::max(a, b)});
  }
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  return pairs;
}

RigidTransform RandomRigid(std::mt19937_64& rng, bool indirect,
                           double translation_scale) {
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(-translation_scale,
                                                 translation_scale);
  Eigen::Quaterniond q(normal(rng), normal(rng), normal(rng), normal(rng));
  q.normalize();
  RigidTransform t;
  t.rotation = q.toRotationMatrix();
  if (indirect) {
    // Compose with the mirror in a random plane through the origin.
    const Vec3 m = Vec3(normal(rng), normal(rng), normal(rng)).normalized();
    t.rotation = MirrorMatrix(m) * t.rotation;
  }
  t.translation = Vec3(uniform(rng), uniform(rng), uniform(rng));
  return t;
}

Scene MixedCopiesScene(const Patch& patch, double spacing, double grid_shift,
                       int32_t pairing_count, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<Placement> placements(7);
  // Rotation by 1.1 rad about an axis through c.
  placements[1].transform =
      RigidTransform::Rotation(Vec3(1, 2, 0.5), 1.1, Vec3(0.5, -2.0, 0.3));
  placements[1].reverse_u = true;
  // Reflection in the plane m.x = 3.
  placements[2].transform = RigidTransform::Mirror(Vec3(0.3, -0.5, 0.8), 3.0);
  placements[2].swap_uv = true;
  // Translation.
  placements[3].transform = RigidTransform::Translation(Vec3(4.0, 1.0, -2.0));
  placements[3].reverse_v = true;
  // Glide: mirror in m.x = -2.5, then a shift g parallel to the plane.
  {
    const Vec3 m = Vec3(1.0, 0.2, -0.1).normalized();
    const Vec3 g = Vec3(0.0, 1.0, 2.0) - Vec3(0.0, 1.0, 2.0).dot(m) * m;
    placements[4].transform =
        RigidTransform::Translation(g).Compose(RigidTransform::Mirror(m, -2.5));
    placements[4].swap_uv = true;
    placements[4].reverse_u = true;
  }
  placements[5].transform = RandomRigid(rng, false, 6.0);
  placements[5].reverse_u = placements[5].reverse_v = true;
  placements[6].transform = RandomRigid(rng, true, 6.0);
  for (size_t k = 1; k < placements.size(); ++k)
    placements[k].grid_shift = grid_shift;
  return BuildScene(patch, placements, spacing, pairing_count, rng());
}

double OrientationRate(const Scene& scene, const std::vector<PointPair>& pairs,
                       const OrientationOptions& options) {
  if (pairs.empty()) return 0.0;
  const std::vector<FrameOrientation> chosen =
      OrientPairs(scene.net, scene.net, pairs, options);
  int64_t correct = 0;
  for (size_t k = 0; k < pairs.size(); ++k) {
    const std::array<int, 2> truth = TrueSigns(scene, pairs[k].a, pairs[k].b);
    correct += chosen[k].s1 == truth[0] && chosen[k].s2 == truth[1];
  }
  return static_cast<double>(correct) / pairs.size();
}

}  // namespace isodex::synthetic

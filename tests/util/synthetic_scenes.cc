#include "tests/util/synthetic_scenes.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "core/signature.h"

namespace isodex::synthetic {
namespace {

// Largest length of a few iso-parameter curves of `patch` over `piece`,
// along u (along_u) or v.
double IsoLength(const Patch& patch, const FacePiece& piece, bool along_u) {
  constexpr int kCurves = 5, kSegments = 64;
  double longest = 0.0;
  for (int c = 0; c < kCurves; ++c) {
    const double w = static_cast<double>(c) / (kCurves - 1);
    double length = 0.0;
    Vec3 previous;
    for (int s = 0; s <= kSegments; ++s) {
      const double f = static_cast<double>(s) / kSegments;
      const double u = piece.u0 + (along_u ? f : w) * (piece.u1 - piece.u0);
      const double v = piece.v0 + (along_u ? w : f) * (piece.v1 - piece.v0);
      const Vec3 p = patch.surface(u, v).position;
      if (s > 0) length += (p - previous).norm();
      previous = p;
    }
    longest = std::max(longest, length);
  }
  return longest;
}

// Two rectangles share a border segment of positive length.
bool ShareBorder(const FacePiece& a, const FacePiece& b) {
  constexpr double kEps = 1e-12;
  auto overlap = [](double a0, double a1, double b0, double b1) {
    return std::min(a1, b1) - std::max(a0, b0) > kEps;
  };
  auto touch = [](double x, double y) { return std::abs(x - y) <= kEps; };
  const bool along_v = (touch(a.u1, b.u0) || touch(b.u1, a.u0)) &&
                       overlap(a.v0, a.v1, b.v0, b.v1);
  const bool along_u = (touch(a.v1, b.v0) || touch(b.v1, a.v0)) &&
                       overlap(a.u0, a.u1, b.u0, b.u1);
  return along_u || along_v;
}

}  // namespace

Scene BuildMultiFaceScene(const Patch& patch,
                          const std::vector<FacePiece>& pieces,
                          const std::vector<MultiFaceCopy>& copies,
                          double spacing, bool link_faces,
                          int32_t pairing_count, uint64_t seed) {
  Scene scene;
  std::vector<FaceGrid> grids;
  std::vector<std::pair<int32_t, int32_t>> adjacent;
  const int32_t per_copy = static_cast<int32_t>(pieces.size());
  for (size_t c = 0; c < copies.size(); ++c) {
    const MultiFaceCopy& copy = copies[c];
    const bool reversed = copy.transform.rotation.determinant() < 0.0;
    for (int32_t k = 0; k < per_copy; ++k) {
      const FacePiece& piece = pieces[k];
      const int32_t face = static_cast<int32_t>(c) * per_copy + k;
      const int32_t nu = std::max(
          2, static_cast<int32_t>(
                 std::ceil(IsoLength(patch, piece, true) / spacing)) + 1);
      const int32_t nv = std::max(
          2, static_cast<int32_t>(
                 std::ceil(IsoLength(patch, piece, false) / spacing)) + 1);
      const double du = (piece.u1 - piece.u0) / (nu - 1);
      const double dv = (piece.v1 - piece.v0) / (nv - 1);
      FaceGrid g;
      g.face = face;
      g.nu = nu;
      g.nv = nv;
      g.cells.resize(static_cast<size_t>(nu) * nv);
      g.inside.assign(g.cells.size(), 0);
      for (int32_t j = 0; j < nv; ++j) {
        for (int32_t i = 0; i < nu; ++i) {
          const double u = piece.u0 + (i + copy.grid_shift) * du;
          const double v = piece.v0 + (j + copy.grid_shift) * dv;
          const size_t cell = static_cast<size_t>(j) * nu + i;
          const bool inside = u <= piece.u1 + 1e-9 * du &&
                              v <= piece.v1 + 1e-9 * dv;
          const SurfaceSample s = patch.surface(u, v);
          const Mat3& r = copy.transform.rotation;
          const SurfaceDerivatives d{r * s.derivatives.su, r * s.derivatives.sv,
                                     r * s.derivatives.suu,
                                     r * s.derivatives.suv,
                                     r * s.derivatives.svv};
          const PrincipalFrame frame = ComputePrincipalFrame(d, reversed);
          SamplePoint& p = g.cells[cell];
          p.position = copy.transform.Apply(s.position);
          p.normal = frame.normal;
          p.t1 = frame.t1;
          p.t2 = frame.t2;
          p.k1 = frame.k1;
          p.k2 = frame.k2;
          p.umbilic = frame.umbilic;
          p.u = u;
          p.v = v;
          p.area = d.su.cross(d.sv).norm() * du * dv;
          g.inside[cell] = inside && frame.valid;
          if (g.inside[cell]) scene.base_positions.push_back(s.position);
        }
      }
      grids.push_back(std::move(g));
      scene.transforms.push_back(copy.transform);
      for (int32_t other = 0; other < k; ++other)
        if (ShareBorder(pieces[other], piece))
          adjacent.push_back({static_cast<int32_t>(c) * per_copy + other, face});
    }
  }
  scene.net = AssembleNet(grids, link_faces ? adjacent : decltype(adjacent){},
                          spacing, link_faces ? 1.5 * spacing : 0.0);
  for (const SamplePoint& p : scene.net.points) scene.box.Add(p.position);
  scene.net.pairing = ChoosePairingSubset(
      scene.net, pairing_count < 0 ? scene.net.size() : pairing_count, seed);
  return scene;
}

std::vector<FacePiece> StripsAlongU(const Patch& patch,
                                    const std::vector<double>& cuts) {
  std::vector<FacePiece> pieces;
  double start = patch.u0;
  for (size_t k = 0; k <= cuts.size(); ++k) {
    const double end = k < cuts.size() ? cuts[k] : patch.u1;
    pieces.push_back({start, end, patch.v0, patch.v1});
    start = end;
  }
  return pieces;
}

}  // namespace isodex::synthetic

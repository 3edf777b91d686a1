#include "core/boundary_votes.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <numeric>
#include <random>

#include "core/point_grid.h"

namespace isodex {
namespace {

Mat3 Frame(const BoundarySample& s, int tangent_sign) {
  Mat3 f;
  f.col(0) = s.inward;
  f.col(1) = s.normal;
  f.col(2) = tangent_sign * s.tangent;
  return f;
}

bool Close(double x, double y, double relative, double floor) {
  return std::abs(x - y) <= relative * std::max(std::abs(x), std::abs(y)) + floor;
}

}  // namespace

RigidTransform BoundaryPairTransform(const BoundarySample& a, const BoundarySample& b,
                                     int tangent_sign) {
  RigidTransform t;
  t.rotation = Frame(b, tangent_sign) * Frame(a, 1).transpose();
  t.translation = b.position - t.rotation * a.position;
  return t;
}

std::vector<Vote> ComputeBoundaryVotes(const SampleNet& net, const Vec3& reference,
                                       double diagonal, const BoundaryVoteOptions& options) {
  assert(diagonal > 0.0);
  std::vector<Vote> votes;
  if (net.boundary.empty() || net.points.empty()) return votes;
  const double h = net.spacing > 0.0 ? net.spacing : diagonal * 1e-3;

  // Faces with a non-umbilic point vote through the paper's pairing.
  std::vector<uint8_t> curved(net.face_count.size(), 0);
  for (const SamplePoint& p : net.points)
    if (!p.umbilic && p.face >= 0 && p.face < static_cast<int32_t>(curved.size()))
      curved[p.face] = 1;
  std::vector<int32_t> ids;
  for (int32_t i = 0; i < static_cast<int32_t>(net.boundary.size()); ++i) {
    const BoundarySample& s = net.boundary[i];
    if (s.end_distance < 0.0 || s.host < 0) continue;
    if (options.umbilic_faces_only && s.face >= 0 &&
        s.face < static_cast<int32_t>(curved.size()) && curved[s.face])
      continue;
    ids.push_back(i);
  }
  std::mt19937_64 rng(options.seed);
  if (static_cast<int32_t>(ids.size()) > options.max_samples) {
    std::shuffle(ids.begin(), ids.end(), rng);
    ids.resize(std::max<int32_t>(0, options.max_samples));
  }
  // Sorted by edge length: partners lie in a window.
  std::sort(ids.begin(), ids.end(), [&](int32_t x, int32_t y) {
    const double lx = net.boundary[x].edge_length, ly = net.boundary[y].edge_length;
    return lx != ly ? lx < ly : x < y;
  });

  std::vector<Vec3> positions(net.points.size());
  for (size_t i = 0; i < net.points.size(); ++i) positions[i] = net.points[i].position;
  const PointGrid grid(positions, 2.0 * h);

  const double curvature_floor = options.curvature_floor / h;
  std::vector<int32_t> partners;
  for (size_t i = 0; i < ids.size(); ++i) {
    const BoundarySample& a = net.boundary[ids[i]];
    const double length_window =
        options.length_tolerance * h + options.relative_length_tolerance * a.edge_length;
    partners.clear();
    for (size_t j = i + 1; j < ids.size(); ++j) {
      const BoundarySample& b = net.boundary[ids[j]];
      if (b.edge_length - a.edge_length > length_window) break;
      if (std::abs(a.end_distance - b.end_distance) > options.end_tolerance * h) continue;
      if (std::abs(a.dihedral - b.dihedral) > options.dihedral_tolerance) continue;
      if (!Close(a.geodesic_curvature, b.geodesic_curvature, options.curvature_tolerance,
                 curvature_floor) ||
          !Close(a.normal_curvature, b.normal_curvature, options.curvature_tolerance,
                 curvature_floor))
        continue;
      partners.push_back(ids[j]);
    }
    if (static_cast<int32_t>(partners.size()) > options.max_partners) {
      std::shuffle(partners.begin(), partners.end(), rng);
      partners.resize(std::max<int32_t>(0, options.max_partners));
      std::sort(partners.begin(), partners.end());
    }
    for (int32_t pb : partners) {
      const BoundarySample& b = net.boundary[pb];
      const double end_tol = options.end_tolerance * h;
      const bool middle = std::abs(a.end_distance - 0.5 * a.edge_length) <= end_tol &&
                          std::abs(b.end_distance - 0.5 * b.edge_length) <= end_tol;
      for (int sign : {1, -1}) {
        if (sign < 0 && !middle) break;
        Vote v;
        v.transform = BoundaryPairTransform(a, b, sign);
        v.params = ClassifyIsometry(v.transform, reference, diagonal, options.classify);
        if (v.params.cls == IsometryClass::kIdentity) continue;
        v.a = a.host;
        const int32_t image = grid.Nearest(v.transform.Apply(positions[a.host]), 2.0 * h);
        v.b = image >= 0 ? image : b.host;
        v.midpoint = 0.5 * (a.position + b.position);
        v.orientation_residual = 0.0;
        v.orientation_ambiguity = 0.0;
        votes.push_back(v);
      }
    }
  }
  return votes;
}

}  // namespace isodex

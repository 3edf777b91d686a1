// The sample net of a model (method.md sections 1-2): points on every face
// with their differential signature, grid links inside each face and
// cross-face links along shared edges. Plain values only: everything after
// sampling works on this structure, never on OpenCASCADE types.
#ifndef ISODEX_CORE_SAMPLE_NET_H_
#define ISODEX_CORE_SAMPLE_NET_H_

#include <cstdint>
#include <utility>
#include <vector>

#include "core/geometry.h"

namespace isodex {

// One net point: position, outward unit normal, principal curvatures and the
// principal frame.
//
// Curvature sign convention (method.md section 2): k = II / I with the second
// fundamental form taken against the outward normal n (L = Suu . n), so a
// convex region seen from outside (a ball) has negative curvatures and a
// concave one (the inside of a hole) positive ones. k1 >= k2 always.
// (n, t1, t2) is a right-handed orthonormal frame: t2 = n x t1. For umbilic
// points t1 and t2 are an arbitrary tangent basis.
struct SamplePoint {
  Vec3 position = Vec3::Zero();
  Vec3 normal = Vec3::UnitZ();
  Vec3 t1 = Vec3::UnitX();
  Vec3 t2 = Vec3::UnitY();
  double k1 = 0.0;
  double k2 = 0.0;
  bool umbilic = true;
  int32_t face = -1;     // 0-based face index (TopExp::MapShapes order).
  double u = 0.0, v = 0.0;  // Surface parameters of the point.
  double area = 0.0;     // Surface area this point stands for (model units^2).
  // The normal is outward (FaceInfo::oriented). When false its sign is
  // arbitrary: pairing also tries the point's flipped signature and the
  // tests of normals take either sign (docs/method.md, "Orientation").
  bool oriented = true;
};

// One sample along a face boundary (OUR extension, not the paper's: see
// method.md, "Boundary samples"). Planar and spherical faces have no
// principal frame; their edges do. At spacing ~h along every edge of a
// face, on that face's side: the edge tangent, the face's outward normal and
// the inward direction (in the face's tangent plane, perpendicular to the
// edge, pointing into the face): (inward, normal, tangent) is an orthonormal
// frame whose vectors are intrinsic (any isometry maps them onto the
// image's); whether that frame is right- or left-handed tells direct from
// indirect isometries. An edge shared by two faces gives samples on both
// sides; seams and degenerate edges give none.
struct BoundarySample {
  Vec3 position = Vec3::Zero();
  // Unit, along the edge, pointing away from the nearer edge end (so that
  // it too is intrinsic: an isometry maps an edge's ends onto the image
  // edge's ends); on a closed edge (no ends) the edge's own direction.
  Vec3 tangent = Vec3::UnitX();
  Vec3 normal = Vec3::UnitZ();   // the face's outward unit normal
  Vec3 inward = Vec3::UnitY();   // unit, normal x tangent up to sign
  // Curvature vector of the edge curve split on the frame: geodesic
  // curvature (component along inward: > 0 when the edge bends into the
  // face, e.g. the rim of a disc; < 0 around a hole) and normal curvature
  // (component along normal). 0 for straight edges.
  double geodesic_curvature = 0.0;
  double normal_curvature = 0.0;
  // Signed dihedral angle (radians) to the neighbouring face across the
  // edge: the turning angle of the outward normal from this face to the
  // neighbour, > 0 on a convex edge (the outside corner of a box: +pi/2), < 0
  // on a concave one, 0 for tangent continuity. 0 on a free (naked) edge.
  double dihedral = 0.0;
  // Arc length along the edge from the sample to the nearer edge end, and
  // the edge's length (model units). A closed edge (a circle) has no ends:
  // end_distance is then -1.
  double end_distance = 0.0;
  double edge_length = 0.0;
  int32_t edge = -1;       // 0-based edge index (TopExp::MapShapes order)
  int32_t face = -1;       // the face this sample belongs to
  int32_t neighbour = -1;  // the face across the edge, -1 for a free edge
  int32_t host = -1;       // nearest net point of `face` (index into points)
};

// Compressed adjacency: the links of point i are
// links[link_offsets[i] .. link_offsets[i+1]).
struct SampleNet {
  std::vector<SamplePoint> points;
  std::vector<int32_t> link_offsets;  // size points.size() + 1
  std::vector<int32_t> links;         // grid 8-neighbours, then cross links
  // Number of leading grid links of each point inside links; the remaining
  // links of that point join it to points across face borders or seams.
  std::vector<uint8_t> grid_link_count;
  // Indices of the points chosen for pairing: a seeded uniform subset of the
  // net, sorted ascending.
  std::vector<int32_t> pairing;
  // Target 3-D spacing h between neighbouring points (model units).
  double spacing = 0.0;
  // Per face: first point index and count (points are stored face by face).
  std::vector<int32_t> face_first;
  std::vector<int32_t> face_count;
  // Samples along face boundaries (see BoundarySample), face by face.
  // Additive: the points, links and signatures above do not depend on them,
  // and a net rebuilt from stored signatures has none.
  std::vector<BoundarySample> boundary;

  int32_t size() const { return static_cast<int32_t>(points.size()); }
  int32_t LinkBegin(int32_t i) const { return link_offsets[i]; }
  int32_t LinkEnd(int32_t i) const { return link_offsets[i + 1]; }
  int32_t CrossLinkBegin(int32_t i) const {
    return link_offsets[i] + grid_link_count[i];
  }
};

// One face's candidate grid before assembly: nu x nv cells stored row-major
// (index j * nu + i), each with its point and whether it lies inside the
// trimmed face. Cells are neighbours in the 8-neighbourhood of (i, j).
struct FaceGrid {
  int32_t face = -1;
  int32_t nu = 0, nv = 0;
  std::vector<SamplePoint> cells;  // nu * nv
  std::vector<uint8_t> inside;     // nu * nv
};

// Builds a net from per-face grids: keeps the inside cells (face by face, in
// the order of `grids`), links each kept point to its kept 8-neighbours, then
// links every border point (one with a missing neighbour) to the nearest
// border point of each adjacent face within `link_radius`, and to border
// points of its own face that are that close but not grid neighbours (the
// two sides of a seam). Cross links are symmetric. `adjacent_faces` lists
// unordered face pairs sharing an edge; `spacing` is stored in the net.
// The pairing subset is left empty.
SampleNet AssembleNet(const std::vector<FaceGrid>& grids,
                      const std::vector<std::pair<int32_t, int32_t>>&
                          adjacent_faces,
                      double spacing, double link_radius);

// Chooses up to `count` pairing points uniformly at random (seeded) among
// the non-umbilic points of the net; all of them when there are fewer.
// Returns them sorted ascending.
std::vector<int32_t> ChoosePairingSubset(const SampleNet& net, int32_t count,
                                         uint64_t seed);

}  // namespace isodex

#endif  // ISODEX_CORE_SAMPLE_NET_H_

// Multi-face ground-truth nets for validation tests: a parametric patch cut
// into several faces (rectangles of its parameter domain) that share
// borders and are cross-linked like the faces of a B-rep, placed in several
// copies. Extends tests/synthetic_net.h (same Scene type). Pure computation.
#ifndef ISODEX_TESTS_UTIL_SYNTHETIC_SCENES_H_
#define ISODEX_TESTS_UTIL_SYNTHETIC_SCENES_H_

#include <cstdint>
#include <vector>

#include "core/isometry.h"
#include "tests/util/synthetic_net.h"

namespace isodex::synthetic {

// One face: the rectangle [u0, u1] x [v0, v1] of the patch's domain.
struct FacePiece {
  double u0 = 0.0, u1 = 1.0, v0 = 0.0, v1 = 1.0;
};

// One copy of the whole multi-face patch.
struct MultiFaceCopy {
  RigidTransform transform;  // det -1 mirrors the copy
  // Shift of the copy's sample grids, in grid steps (0: its points are
  // exact images of the first copy's when that one is unshifted).
  double grid_shift = 0.0;
};

// `patch` restricted to its sub-rectangles, one face per (copy, piece):
// face = copy * pieces.size() + piece. Each face is sampled on its own grid
// (both borders included, steps about `spacing`, the same steps in every
// copy), normals outward (a mirrored copy's faces are reversed). Pieces of
// one copy whose rectangles share a border segment are adjacent; when
// `link_faces`, AssembleNet cross-links them within 1.5 * spacing,
// otherwise the net has no cross links. The pairing subset holds
// `pairing_count` non-umbilic points chosen with `seed` (all when < 0).
Scene BuildMultiFaceScene(const Patch& patch,
                          const std::vector<FacePiece>& pieces,
                          const std::vector<MultiFaceCopy>& copies,
                          double spacing, bool link_faces = true,
                          int32_t pairing_count = -1, uint64_t seed = 1);

// The patch's domain cut at the given u values into strips (cuts strictly
// inside (u0, u1), ascending).
std::vector<FacePiece> StripsAlongU(const Patch& patch,
                                    const std::vector<double>& cuts);

}  // namespace isodex::synthetic

#endif  // ISODEX_TESTS_UTIL_SYNTHETIC_SCENES_H_

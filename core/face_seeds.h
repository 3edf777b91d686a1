// Seeds on the faces a growth left mostly unmatched: shared by the
// inter-model regrowth (core/model_match.cc) and the completion of
// near-whole-part symmetries (core/symmetry_completion.cc). Pure
// computation over SampleNet.
#ifndef ISODEX_CORE_FACE_SEEDS_H_
#define ISODEX_CORE_FACE_SEEDS_H_

#include <cstdint>
#include <vector>

#include "core/geometry.h"
#include "core/point_grid.h"
#include "core/sample_net.h"
#include "core/votes.h"

namespace isodex {

// For every face of `a` with less than half of its points marked in
// `matched` (one flag per point of a), up to `per_face` of its unmatched
// points (spread over the face: every n/3-th) paired with the point of the
// grid (over b's positions) nearest their image under t within `radius`.
// Vote::a is a's point, Vote::b b's, Vote::transform t.
std::vector<Vote> SeedsOnUnmatchedFaces(const SampleNet& a, const std::vector<bool>& matched,
                                        const PointGrid& b_grid, const RigidTransform& t,
                                        double radius, int32_t per_face);

}  // namespace isodex

#endif  // ISODEX_CORE_FACE_SEEDS_H_

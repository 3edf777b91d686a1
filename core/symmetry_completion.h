// Completion of near-whole-part symmetries (OUR extension, not the paper's:
// docs/method.md section 7, "Completion"). Region growing reaches only the
// connected regions of the net that hold a seed, so a mirror plane of a
// part of several bodies (a terminal block: housing, clamps and screws as
// separate solids) validates over the bodies its votes fell on and misses
// the rest: KiCad's terminal blocks map 99.4% of their surface onto itself
// by their mirror plane, and the grown patches covered 96.1%, under the
// whole-part rule (core/part_symmetry.h, 0.985). Completion grows such a
// symmetry again under its own transform, seeded also on every face it
// left mostly unmatched, and keeps the larger patch. Pure computation over
// SampleNet.
#ifndef ISODEX_CORE_SYMMETRY_COMPLETION_H_
#define ISODEX_CORE_SYMMETRY_COMPLETION_H_

#include <cstdint>

#include "core/geometry.h"
#include "core/sample_net.h"
#include "core/validation.h"

namespace isodex {

struct CompletionOptions {
  // Symmetries that can be whole-part ones (reflections, rotations,
  // rotoreflections and the inversion; translations, glides and screws of
  // a bounded part never are) covering at least min_coverage are
  // completed, at most max_symmetries of them (largest coverage first);
  // those covering max_coverage already are not grown again.
  double min_coverage = 0.85;
  double max_coverage = 0.999;
  int32_t max_symmetries = 4;
  // Seeds: up to this many of the symmetry's correspondences (evenly
  // spread), and up to seeds_per_face points of every face with less than
  // half of its points matched, each paired with the net point nearest its
  // image (within the validation's seed radius).
  int32_t kept_seeds = 200;
  int32_t seeds_per_face = 3;
};

// Completes the symmetries of `result` (as ValidateClustersWithin returns
// it for `net`): a regrowth that covers more replaces the symmetry's
// patches, transform, parameters, RMS and coverage (its id and support
// stay) and its correspondences. The correspondences of a completed
// involution (a reflection, a half-turn, the inversion: T(p) near q
// implies T(q) near p), grown or not, are made symmetric, so its two
// patches are one point set: growth from one side leaves faces in only one
// patch, which the whole-part rule's face overlap reads as a partial map
// (a terminal block's mirror: 0.85 overlap at 0.994 coverage). Then, when
// one grew, the symmetries are ordered again by
// coverage, largest first (ties: more support first), with
// cluster_symmetry renumbered. `reference` and `box` as for
// ValidateClustersWithin. Returns the number of symmetries that grew.
int32_t CompleteSymmetries(const SampleNet& net, const Vec3& reference, const Box3& box,
                           const ValidationOptions& validation, ValidationResult* result,
                           const CompletionOptions& options = {});

}  // namespace isodex

#endif  // ISODEX_CORE_SYMMETRY_COMPLETION_H_

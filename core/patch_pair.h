// The growth of one cluster's patch pair (internal to core/; the contract
// is GrowPatchPair's in core/validation.h).
#ifndef ISODEX_CORE_PATCH_PAIR_H_
#define ISODEX_CORE_PATCH_PAIR_H_

#include <cstdint>
#include <optional>
#include <vector>

#include "core/validation.h"

namespace isodex {

class SurfaceTest;

// GrowPatchPair, adding the surface tests it ran (growth visits and
// refinement matches) to *work (may be null). `test` (may be null) is a
// SurfaceTest of (a, b) under `options` built once for many growths (its
// index over b costs as much as a small growth); the result is the same
// with or without it.
std::optional<GrownPatchPair> GrowPatchPairCounted(
    const SampleNet& a, const SampleNet& b, const RigidTransform& t,
    IsometryClass cls, const std::vector<Vote>& seeds, const Vec3& reference,
    double diagonal, const ValidationOptions& options, int64_t* work,
    SurfaceTest* test = nullptr);

}  // namespace isodex

#endif  // ISODEX_CORE_PATCH_PAIR_H_

// The growth of one cluster's patch pair (internal to core/; the contract
// is GrowPatchPair's in core/validation.h).
#ifndef ISODEX_CORE_PATCH_PAIR_H_
#define ISODEX_CORE_PATCH_PAIR_H_

#include <cstdint>
#include <optional>
#include <vector>

#include "core/validation.h"

namespace isodex {

// GrowPatchPair, adding the surface tests it ran (growth visits and
// refinement matches) to *work (may be null).
std::optional<GrownPatchPair> GrowPatchPairCounted(
    const SampleNet& a, const SampleNet& b, const RigidTransform& t,
    IsometryClass cls, const std::vector<Vote>& seeds, const Vec3& reference,
    double diagonal, const ValidationOptions& options, int64_t* work);

}  // namespace isodex

#endif  // ISODEX_CORE_PATCH_PAIR_H_

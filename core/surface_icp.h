// Point-to-surface ICP of a grown patch's isometry (internal to core/
// validation; core/validation.h describes where it runs). Pure computation
// over SampleNet.
#ifndef ISODEX_CORE_SURFACE_ICP_H_
#define ISODEX_CORE_SURFACE_ICP_H_

#include "core/geometry.h"
#include "core/growth.h"
#include "core/isometry.h"
#include "core/sample_net.h"
#include "core/validation.h"

namespace isodex {

// Point-to-surface least squares (ICP): Gauss-Newton steps on the heights
// of (a subset of, at most max(3, options.max_refine_points)) the accepted
// points' images above their matches' local surfaces, the matches found
// again under each new T; after each step T is brought back into class
// `cls` (FitRigidInClass of the points onto their images under the step's
// T). A slide along the surface leaves the heights unchanged: the damping
// keeps such undetermined motions at zero. At most options.refine_iterations
// steps; stops when no point moves by more than 1e-6 h, and keeps the last
// T when a step moves the points more than the one before (not converging).
// `start` itself when fewer than 6 points match. `growth` must be the
// growth under `start` by `test` (Grow): the first step takes its matches
// instead of testing the points again (the same test under the same T).
RigidTransform RefineOnSurface(const SampleNet& a, const SampleNet& b,
                               SurfaceTest& test, const RigidTransform& start,
                               IsometryClass cls, const Growth& growth,
                               const Vec3& reference, double diagonal,
                               double h, const ValidationOptions& options);

}  // namespace isodex

#endif  // ISODEX_CORE_SURFACE_ICP_H_

// The sample net as a surface for the symmetry labels
// (eval/symmetry_labels.h): whether a point lies on it, the area fraction
// an isometry maps onto it, and the refinement of an element's fixed
// point. Pure computation over a SampleNet (points with area, outward
// normal, principal frame and curvatures; mm).
#ifndef ISODEX_EVAL_SAMPLED_SURFACE_H_
#define ISODEX_EVAL_SAMPLED_SURFACE_H_

#include <array>
#include <cstdint>
#include <vector>

#include "core/geometry.h"
#include "core/isometry.h"
#include "core/sample_net.h"

namespace isodex {

// A point x (with unit normal m) is on the surface when it is within a
// tolerance of the second-order patch of a sample within 1.5 spacings and
// the patch normal at its foot is within normal_tolerance_deg of m (either
// sign: the faces of a read model need not be oriented consistently). The
// patch of a sample p is the biconic
//   z(a, b) = (k1 a^2 + k2 b^2) / (1 + sqrt(1 - k1^2 a^2 - k2^2 b^2))
// over its principal frame (a along t1, b along t2, z along the outward
// normal; k = II / I against that normal, so z is exact for spheres and
// cylinders up to their equator). The samples are ~h apart, several times
// a typical tolerance, so a plain distance to the nearest sample would
// reject true symmetries. The patches sit in a dense uniform grid (cells
// of 1.5 spacings plus 3 tolerances, at most 4M cells, coarser beyond).
class SampledSurface {
 public:
  // Keeps a reference to `net`: it must outlive the surface. `tolerance`
  // in mm (> 0); `seed` fixes the order in which Coverage visits samples.
  SampledSurface(const SampleNet& net, double tolerance, double normal_tolerance_deg,
                 uint64_t seed);

  double area() const { return area_; }
  double tolerance() const { return tolerance_; }

  // Whether x (unit normal m) is within `tolerance` (at most 3 times the
  // constructor's: the grid's cells) of the surface.
  bool Contains(const Vec3& x, const Vec3& m, double tolerance) const;

  // Area fraction of the samples that t maps onto the surface (within the
  // tolerance), in [0, 1]. With `early_stop`, returns as soon as the answer
  // is known to be below `min_coverage` (the value is then below it but
  // not exact): after 64 and 256 samples in the shuffled order when more
  // than 50% and 25% failed (a true symmetry fails at most 1 -
  // min_coverage of the area), then as soon as the failed area exceeds
  // 1 - min_coverage. 0 for an empty net.
  double Coverage(const RigidTransform& t, double min_coverage, bool early_stop) const;

  // Moves the fixed point of x -> linear (x - point) + point so that the
  // samples it maps near the surface land on it: Gauss-Newton on the
  // point-to-patch residuals r of a 2,048-sample prefix, the point's
  // shift t entering as r + m . (I - linear) t (m the patch normal),
  // inliers within 10, 5, 2.5 and 1.5 tolerances in turn (pseudo-inverse:
  // the shifts that do not change the map, along a mirror plane or an
  // axis, stay 0). Only for maps that take at least `promising` of a
  // 128-sample prefix within 10 tolerances; the point moves at most
  // `max_shift`. Returns false, leaving *point, when it is not worth a
  // retest (not promising, too few inliers, too far, or no move).
  bool Refine(const Mat3& linear, double promising, double max_shift, Vec3* point) const;

 private:
  struct Patch {
    Vec3 position, normal, t1, t2;
    double k1, k2;
  };

  void BuildGrid(const Box3& box);
  bool InCell(int64_t ix, int64_t iy, int64_t iz, const Vec3& x, const Vec3& m,
              double tolerance) const;
  bool OnPatch(const Patch& p, const Vec3& x, const Vec3& m, double tolerance) const;
  // The smallest-magnitude residual (at most `bound`) of x over the
  // patches near it whose foot normal matches m; that normal.
  bool Residual(const Vec3& x, const Vec3& m, double bound, double* r, Vec3* normal) const;
  // x's height above p's patch along p's normal and the patch's unit
  // normal at the foot; false beyond the patch's equator.
  static bool PatchResidual(const Patch& p, const Vec3& x, double* r, Vec3* normal);

  const SampleNet& net_;
  std::vector<Patch> patches_;       // in cell order
  std::vector<int32_t> cell_start_;  // compressed rows over the cells
  Vec3 origin_ = Vec3::Zero();
  double cell_ = 1.0;
  std::array<int64_t, 3> dims_ = {0, 0, 0};
  std::vector<int32_t> order_;  // shuffled sample indices
  double area_ = 0.0;
  double tolerance_;
  double cos_normal_;
  double reach_ = 0.0;  // tangential search radius: 1.5 spacings
};

}  // namespace isodex

#endif  // ISODEX_EVAL_SAMPLED_SURFACE_H_

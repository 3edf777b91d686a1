// Differential signature of a surface point from its derivatives
// (method.md section 2; paper section 4.2). Pure Eigen.
#ifndef ISODEX_CORE_SIGNATURE_H_
#define ISODEX_CORE_SIGNATURE_H_

#include "core/geometry.h"

namespace isodex {

// First and second partial derivatives of S(u, v) at one point.
struct SurfaceDerivatives {
  Vec3 su, sv, suu, suv, svv;
};

// Result of PrincipalFrame: outward normal, k1 >= k2 against that normal
// (L = Suu . n; see SamplePoint for the sign convention), principal
// directions with t2 = n x t1. `umbilic` is set when the two curvatures
// cannot be told apart (see SignatureOptions); t1 is then an arbitrary unit
// tangent (Su normalised). `valid` is false at a singular point
// (|Su x Sv| vanishes, e.g. a sphere's pole), where nothing else is set.
struct PrincipalFrame {
  Vec3 normal = Vec3::UnitZ();
  Vec3 t1 = Vec3::UnitX();
  Vec3 t2 = Vec3::UnitY();
  double k1 = 0.0;
  double k2 = 0.0;
  bool umbilic = true;
  bool valid = false;
};

struct SignatureOptions {
  // Umbilic when |k1 - k2| <= relative_umbilic * max(|k1|, |k2|) ...
  double relative_umbilic = 1e-3;
  // ... or when |k1 - k2| <= absolute_umbilic (1/model units). Set from the
  // model size by the sampler: curvature radii far beyond the model are flat.
  double absolute_umbilic = 0.0;
};

// Computes the principal frame from the fundamental forms: F1 = [[E,F],[F,G]],
// F2 = [[L,M],[M,N]], the generalised symmetric eigenproblem F2 x = k F1 x.
// `reversed` flips the normal (a TopAbs_REVERSED face), which flips the signs
// of k1 and k2 and swaps their roles.
PrincipalFrame ComputePrincipalFrame(const SurfaceDerivatives& d, bool reversed,
                                     const SignatureOptions& options = {});

}  // namespace isodex

#endif  // ISODEX_CORE_SIGNATURE_H_

// The eigenvectors of spectral clustering (step 4 of
// core/spectral_clustering.h): the dense solver for small components,
// Spectra's Lanczos above. Internal to core/.
#ifndef ISODEX_CORE_SPECTRAL_EIGEN_H_
#define ISODEX_CORE_SPECTRAL_EIGEN_H_

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "core/spectral_graph.h"

namespace isodex {
namespace spectral {

// The top `nev` eigenvectors (largest eigenvalues first, n x nev) of the
// symmetric n x n matrix l (both triangles stored). Up to 400 rows: Eigen's
// dense solver; above: Lanczos (Spectra, tolerance 1e-5), its Krylov space
// doubled on each of up to 3 attempts. Internal when it does not converge.
absl::StatusOr<Eigen::MatrixXd> TopEigenvectors(const SparseMatrix& l,
                                                int nev);

}  // namespace spectral
}  // namespace isodex

#endif  // ISODEX_CORE_SPECTRAL_EIGEN_H_

#include "core/spectral_eigen.h"

#include <Spectra/MatOp/SparseGenMatProd.h>
#include <Spectra/SymEigsSolver.h>

#include <Eigen/Eigenvalues>
#include <algorithm>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"

namespace isodex {
namespace spectral {
namespace {

// Components up to this size use the dense symmetric eigensolver.
constexpr int kDenseEigenLimit = 400;

}  // namespace

absl::StatusOr<Eigen::MatrixXd> TopEigenvectors(const SparseMatrix& l,
                                                int nev) {
  const int n = static_cast<int>(l.rows());
  if (n <= kDenseEigenLimit) {
    const Eigen::MatrixXd dense(l);
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(dense);
    if (solver.info() != Eigen::Success) {
      return absl::InternalError("dense eigensolver failed");
    }
    Eigen::MatrixXd top(n, nev);
    for (int c = 0; c < nev; ++c) {
      top.col(c) = solver.eigenvectors().col(n - 1 - c);
    }
    return top;
  }
  // Both triangles are stored: the general product is the faster one.
  // Tolerance 1e-5: the Rayleigh quotients (eigengaps) come out accurate to
  // ~1e-10 and k-means needs no more; tighter costs twice the restarts on
  // flat spectra.
  Spectra::SparseGenMatProd<double> op(l);
  int ncv = std::min(n, std::max(2 * nev + 1, nev + 40));
  for (int attempt = 0; attempt < 3; ++attempt) {
    Spectra::SymEigsSolver<Spectra::SparseGenMatProd<double>> solver(op, nev,
                                                                     ncv);
    solver.init();
    solver.compute(Spectra::SortRule::LargestAlge, 1000, 1e-5);
    if (solver.info() == Spectra::CompInfo::Successful) {
      return Eigen::MatrixXd(solver.eigenvectors());
    }
    ncv = std::min(n, 2 * ncv);  // a larger Krylov space converges faster
  }
  return absl::InternalError(
      absl::StrCat("Lanczos did not converge on ", n, " items"));
}

}  // namespace spectral
}  // namespace isodex

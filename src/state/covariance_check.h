// Positive semi-definiteness tests of the state covariance, tolerant to rounding.
//
// The MSCKF covariance is legitimately singular right after a clone augmentation (Li &
// Mourikis eq. 36: the clone is a linear function of the IMU pose and td), so a plain
// Cholesky fails on rounding alone (docs/math/msckf.md, "Full-Cholesky PD check"). The
// criterion here is
//     lambda_min(P) >= -relative_tolerance * lambda_max(P)
// (and P finite, symmetric, with a positive diagonal). Two levels:
//  - cheap, O(n^2): finite, symmetric, diagonal > 0 and every 2x2 principal minor
//    PSD up to t = relative_tolerance * trace(P). Necessary for the criterion (a principal
//    submatrix's smallest eigenvalue is >= lambda_min, and trace >= lambda_max).
//  - full, O(n^3/3): the cheap test, then a Cholesky of the shifted P + t I with
//    t = relative_tolerance * max diag(P). Since max diag(P) <= lambda_max, success gives
//    lambda_min(P) > -t >= -relative_tolerance * lambda_max (up to the Cholesky's backward
//    error, ~n eps ||P||, far below the tolerance), without an eigen-decomposition; an exactly
//    singular P (after an augmentation) passes, since lambda_min(P + t I) = t > 0.
//    Otherwise the eigenvalues decide (SelfAdjointEigenSolver) and give the reason.
//    (Until 2026-12 a pivoted-LDLT bound, lambda_min >= min(0, min D) ||L||_F^2, was used:
//    on the just-augmented, exactly singular MSCKF covariance the rounding-size pivots make
//    ||L|| large, so it fell back to the eigenvalues on 73% of the corridor updates.)
// Derivation and measurements: docs/math/error_state.md ("Covariance checks").
#pragma once

#include <string>

#include <Eigen/Core>

namespace tdvio {

struct CovarianceCheckOptions {
  /// Accept lambda_min >= -relative_tolerance * lambda_max. Rounding after an augmentation
  /// gives ~1e-16 relative (measured in docs/math/msckf.md); 1e-9 leaves a wide margin.
  double relative_tolerance = 1e-9;
  /// StateHelper::EkfUpdate(..., check_full_pd = true) runs the full test at every N-th such
  /// update (the cheap test runs at every update). 1 = every update.
  int full_check_interval = 1;
  /// "" when valid, else the reason (names the option).
  std::string validate() const;
};

struct CovarianceCheckResult {
  bool ok = true;
  /// "" when ok; else what failed, starting with "covariance not positive semi-definite".
  std::string reason;
  bool full = false;          ///< the full (shifted Cholesky / eigenvalue) test ran
  bool used_eigen = false;    ///< the shifted Cholesky failed: eigenvalues were computed
  double min_eigenvalue = 0;  ///< when used_eigen
  double max_eigenvalue = 0;  ///< when used_eigen
};

/// The O(n^2) necessary test above.
CovarianceCheckResult CheckCovarianceCheap(const Eigen::MatrixXd& P, double relative_tolerance);

/// The full test above (includes the cheap one).
CovarianceCheckResult CheckCovarianceFull(const Eigen::MatrixXd& P, double relative_tolerance);

}  // namespace tdvio

#include "state/covariance_check.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

namespace tdvio {

namespace {

constexpr const char* kPrefix = "covariance not positive semi-definite: ";

CovarianceCheckResult Fail(CovarianceCheckResult r, const std::string& why) {
  r.ok = false;
  r.reason = kPrefix + why;
  return r;
}

}  // namespace

std::string CovarianceCheckOptions::validate() const {
  std::ostringstream why;
  if (!(std::isfinite(relative_tolerance) && relative_tolerance >= 0.0 && relative_tolerance < 1.0)) {
    why << "relative_tolerance must be finite and in [0, 1) (got " << relative_tolerance << ")";
  } else if (full_check_interval < 1) {
    why << "full_check_interval must be >= 1 (got " << full_check_interval << ")";
  }
  return why.str();
}

CovarianceCheckResult CheckCovarianceCheap(const Eigen::MatrixXd& P, double relative_tolerance) {
  CovarianceCheckResult r;
  const Eigen::Index n = P.rows();
  if (P.cols() != n) return Fail(r, "not square");
  if (n == 0) return r;
  if (!P.allFinite()) return Fail(r, "non-finite entry");
  double max_abs = 0.0, trace = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double d = P(i, i);
    if (!(d > 0.0)) {
      std::ostringstream os;
      os << "diagonal " << i << " is not positive (" << d << ")";
      return Fail(r, os.str());
    }
    trace += d;
  }
  max_abs = P.cwiseAbs().maxCoeff();
  const double t = relative_tolerance * trace;
  for (Eigen::Index j = 0; j < n; ++j) {
    const double ajj = P(j, j) + t;
    for (Eigen::Index i = j + 1; i < n; ++i) {
      const double b = P(i, j);
      if (std::abs(b - P(j, i)) > relative_tolerance * max_abs) {
        std::ostringstream os;
        os << "not symmetric at (" << i << ", " << j << "): " << b << " vs " << P(j, i);
        return Fail(r, os.str());
      }
      // [[a_ii + t, b], [b, a_jj + t]] PSD <=> b^2 <= (a_ii + t)(a_jj + t) (diagonal > 0).
      if (b * b > (P(i, i) + t) * ajj) {
        std::ostringstream os;
        os << "2x2 principal minor (" << i << ", " << j << ") is indefinite: correlation "
           << b / std::sqrt(P(i, i) * P(j, j)) << " (|rho| > 1 beyond tolerance "
           << relative_tolerance << " of the trace)";
        return Fail(r, os.str());
      }
    }
  }
  return r;
}

CovarianceCheckResult CheckCovarianceFull(const Eigen::MatrixXd& P, double relative_tolerance) {
  CovarianceCheckResult r = CheckCovarianceCheap(P, relative_tolerance);
  r.full = true;
  if (!r.ok || P.rows() == 0) return r;
  // Shifted Cholesky (header): P + t I = L L^T with t = tol max diag(P) <= tol lambda_max.
  const double t = relative_tolerance * P.diagonal().maxCoeff();
  Eigen::MatrixXd Ps = P;
  Ps.diagonal().array() += t;
  const Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(Ps);
  if (llt.info() == Eigen::Success) return r;
  // The shifted Cholesky failed: the eigenvalues decide.
  r.used_eigen = true;
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(P, Eigen::EigenvaluesOnly);
  if (es.info() != Eigen::Success) return Fail(r, "eigenvalue decomposition failed");
  r.min_eigenvalue = es.eigenvalues()(0);
  r.max_eigenvalue = es.eigenvalues()(P.rows() - 1);
  if (r.min_eigenvalue >= -relative_tolerance * r.max_eigenvalue) return r;
  std::ostringstream os;
  os << "smallest eigenvalue " << r.min_eigenvalue << " against a largest "
     << r.max_eigenvalue << " (relative " << r.min_eigenvalue / r.max_eigenvalue
     << ", tolerance -" << relative_tolerance << ")";
  return Fail(r, os.str());
}

}  // namespace tdvio

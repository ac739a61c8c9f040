// Central-difference Jacobians for the tests of analytic Jacobians, and a comparison that names
// the worst entry. Every analytic Jacobian of the library is checked against these.
//
//   // f: R^n -> R^m, differentiated at x (an Eigen vector):
//   const Eigen::MatrixXd num = testing::NumericJacobian(f, x, 1e-6);
//   // On a manifold: perturb with a box-plus, column j from x ⊞ (±h e_j), e.g. a left
//   // perturbation of a rotation, R ⊞ d = Exp(d) R (n = 3):
//   const Eigen::MatrixXd num = testing::NumericJacobian(
//       f, R, 3, [](const Eigen::Matrix3d& R, const Eigen::VectorXd& d) {
//         return Eigen::Matrix3d(so3::Exp(d) * R); }, 1e-6);
//   // A value that lives on a manifold (a rotation) is differentiated through f returning
//   // its tangent at a fixed reference, e.g. f(x) = Log(R_ref^T R(x)).
//
//   EXPECT_TRUE(testing::JacobianNear(J, num, 1e-6, 1e-4));  // |J - N| <= 1e-6 + 1e-4 |N|
//   EXPECT_LT((J - num).norm(), tol) << testing::CompareJacobians(J, num);  // norm criteria
//
// Column j of the numeric Jacobian is (f(x ⊞ h e_j) - f(x ⊞ -h e_j)) / (2 h): truncation error
// O(h^2 f'''), rounding error O(eps |f| / h). f runs 2 n times and returns a value, so it
// cannot use ASSERT_*: check inside it with EXPECT_*.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <ostream>

#include <Eigen/Core>
#include <gtest/gtest.h>

namespace tdvio {
namespace testing {

/// Central-difference Jacobian of f at x, where x has n tangent coordinates and is perturbed
/// by plus(x, delta) with delta an n-vector (Eigen::VectorXd); f(X) returns an Eigen vector
/// (any size, the same at every call). The result is m x n.
template <typename F, typename X, typename Plus>
Eigen::MatrixXd NumericJacobian(const F& f, const X& x, Eigen::Index n, const Plus& plus,
                                double h) {
  Eigen::MatrixXd J;
  for (Eigen::Index j = 0; j < n; ++j) {
    Eigen::VectorXd d = Eigen::VectorXd::Zero(n);
    d(j) = h;
    const Eigen::VectorXd fp = f(plus(x, d));
    const Eigen::VectorXd fm = f(plus(x, Eigen::VectorXd(-d)));
    if (j == 0) J.setZero(fp.size(), n);
    EXPECT_EQ(fp.size(), J.rows()) << "f changed its output size";
    EXPECT_EQ(fm.size(), J.rows()) << "f changed its output size";
    if (fp.size() != J.rows() || fm.size() != J.rows()) {
      return Eigen::MatrixXd::Constant(J.rows(), n, std::numeric_limits<double>::quiet_NaN());
    }
    J.col(j) = (fp - fm) / (2.0 * h);
  }
  return J;
}

/// Central-difference Jacobian of f at the vector x (the plain box-plus x + delta).
template <typename F, typename Derived>
Eigen::MatrixXd NumericJacobian(const F& f, const Eigen::MatrixBase<Derived>& x, double h) {
  using Vec = Eigen::Matrix<typename Derived::Scalar, Derived::RowsAtCompileTime, 1>;
  static_assert(Derived::ColsAtCompileTime == 1, "x must be a column vector");
  const Vec x0 = x;
  return NumericJacobian(
      f, x0, x0.size(), [](const Vec& v, const Eigen::VectorXd& d) { return Vec(v + d); }, h);
}

/// Central-difference derivative of f: R -> R^m at the scalar t (an m x 1 Jacobian).
template <typename F>
Eigen::VectorXd NumericDerivative(const F& f, double t, double h) {
  return NumericJacobian(
      [&f](const Eigen::Matrix<double, 1, 1>& s) { return Eigen::VectorXd(f(s(0))); },
      Eigen::Matrix<double, 1, 1>(t), h);
}

/// Where an analytic Jacobian A and a numeric one N differ most.
struct JacobianDiff {
  Eigen::Index rows = 0, cols = 0;
  double max_abs = 0.0;  ///< max |A - N| over the entries
  Eigen::Index abs_row = -1, abs_col = -1;
  double max_rel = 0.0;  ///< max |A - N| / max(|N|, 1e-3 max|N|)
  Eigen::Index rel_row = -1, rel_col = -1;
  double norm = 0.0;     ///< Frobenius norm of A - N
  bool finite = true;    ///< false when A or N holds a NaN or infinity (then max_abs = inf)
  bool same_size = true;
};

/// Compares A with N entry by entry. The relative difference of an entry divides by
/// max(|N(r,c)|, 1e-3 max|N|): entries far below the Jacobian's scale (often zero up to the
/// rounding of the differences) are measured against that scale instead of themselves.
template <typename DA, typename DN>
JacobianDiff CompareJacobians(const Eigen::MatrixBase<DA>& analytic,
                              const Eigen::MatrixBase<DN>& numeric) {
  JacobianDiff d;
  d.rows = numeric.rows();
  d.cols = numeric.cols();
  if (analytic.rows() != numeric.rows() || analytic.cols() != numeric.cols()) {
    d.same_size = false;
    d.finite = false;
    d.max_abs = d.max_rel = d.norm = std::numeric_limits<double>::infinity();
    return d;
  }
  double scale = 0.0;
  for (Eigen::Index c = 0; c < numeric.cols(); ++c) {
    for (Eigen::Index r = 0; r < numeric.rows(); ++r) {
      if (std::isfinite(numeric(r, c))) scale = std::max(scale, std::abs(numeric(r, c)));
    }
  }
  const double rel_floor = scale > 0.0 ? 1e-3 * scale : 1.0;
  double sq = 0.0;
  for (Eigen::Index c = 0; c < numeric.cols(); ++c) {
    for (Eigen::Index r = 0; r < numeric.rows(); ++r) {
      const double a = analytic(r, c), n = numeric(r, c);
      double e = std::abs(a - n);
      if (!std::isfinite(a) || !std::isfinite(n)) {
        d.finite = false;
        e = std::numeric_limits<double>::infinity();
      }
      const double rel = e / std::max(std::abs(n), rel_floor);
      if (e > d.max_abs || d.abs_row < 0) {
        d.max_abs = e;
        d.abs_row = r;
        d.abs_col = c;
      }
      if (rel > d.max_rel || d.rel_row < 0) {
        d.max_rel = rel;
        d.rel_row = r;
        d.rel_col = c;
      }
      sq += e * e;
    }
  }
  d.norm = std::sqrt(sq);
  return d;
}

inline std::ostream& operator<<(std::ostream& os, const JacobianDiff& d) {
  if (!d.same_size) return os << "analytic and numeric Jacobians differ in size";
  os << d.rows << "x" << d.cols << " Jacobian: max |A - N| = " << d.max_abs << " at (" << d.abs_row
     << ", " << d.abs_col << "), max relative = " << d.max_rel << " at (" << d.rel_row << ", "
     << d.rel_col << "), |A - N|_F = " << d.norm;
  if (!d.finite) os << " (non-finite entries)";
  return os;
}

/// Success when every entry satisfies |A(r,c) - N(r,c)| <= abs_tol + rel_tol |N(r,c)| (and
/// both are finite); the failure message names the worst entry (the largest ratio of the
/// difference to its tolerance) with both values, and the JacobianDiff.
template <typename DA, typename DN>
::testing::AssertionResult JacobianNear(const Eigen::MatrixBase<DA>& analytic,
                                        const Eigen::MatrixBase<DN>& numeric, double abs_tol,
                                        double rel_tol) {
  const JacobianDiff d = CompareJacobians(analytic, numeric);
  if (!d.same_size) {
    return ::testing::AssertionFailure()
           << "analytic " << analytic.rows() << "x" << analytic.cols() << " vs numeric "
           << numeric.rows() << "x" << numeric.cols();
  }
  bool all_ok = true;
  double worst = -1.0;  // largest difference / tolerance
  Eigen::Index wr = -1, wc = -1;
  for (Eigen::Index c = 0; c < numeric.cols(); ++c) {
    for (Eigen::Index r = 0; r < numeric.rows(); ++r) {
      const double a = analytic(r, c), n = numeric(r, c);
      const double e = std::abs(a - n), tol = abs_tol + rel_tol * std::abs(n);
      const bool ok = std::isfinite(a) && std::isfinite(n) && e <= tol;
      all_ok = all_ok && ok;
      double ratio = std::numeric_limits<double>::infinity();
      if (ok) {
        ratio = tol > 0.0 ? e / tol : 0.0;
      } else if (std::isfinite(e) && tol > 0.0) {
        ratio = e / tol;
      }
      if (ratio > worst) {
        worst = ratio;
        wr = r;
        wc = c;
      }
    }
  }
  if (all_ok) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << "entry (" << wr << ", " << wc << "): analytic " << analytic(wr, wc) << " vs numeric "
         << numeric(wr, wc) << ", difference " << std::abs(analytic(wr, wc) - numeric(wr, wc))
         << " > tolerance " << abs_tol + rel_tol * std::abs(numeric(wr, wc)) << " (" << abs_tol
         << " + " << rel_tol << " |N|); " << d;
}

}  // namespace testing
}  // namespace tdvio

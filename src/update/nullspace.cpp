#include "update/nullspace.h"

#include <cmath>
#include <sstream>

#include "tdvio/core/error.h"

namespace tdvio {

namespace {

// Rotates rows (i, i+1) of M by G = [c s; -s c] from column col0 on.
template <typename Derived>
void RotateRows(Eigen::MatrixBase<Derived>& M, int i, int col0, double c, double s) {
  for (int j = col0; j < M.cols(); ++j) {
    const double a = M(i, j);
    const double b = M(i + 1, j);
    M(i, j) = c * a + s * b;
    M(i + 1, j) = -s * a + c * b;
  }
}

}  // namespace

void FeatureQrInPlace(Eigen::MatrixXd* H_f, Eigen::MatrixXd* H_x, Eigen::VectorXd* r) {
  if (H_f == nullptr || H_x == nullptr || r == nullptr) {
    throw InputError("NullspaceProjectInPlace: null argument");
  }
  const int rows = static_cast<int>(H_f->rows());
  if (H_f->cols() != 3 || H_x->rows() != rows || r->rows() != rows || rows <= 3) {
    std::ostringstream os;
    os << "FeatureQrInPlace / NullspaceProjectInPlace: expected H_f (2M x 3) with 2M > 3, H_x and r with the same "
          "rows; got H_f "
       << H_f->rows() << "x" << H_f->cols() << ", H_x " << H_x->rows() << "x" << H_x->cols()
       << ", r " << r->rows();
    throw InputError(os.str());
  }
  Eigen::MatrixXd& Hf = *H_f;
  Eigen::MatrixXd& Hx = *H_x;
  Eigen::VectorXd& res = *r;
  // Zero H_f below its diagonal, column by column, bottom up (Golub & Van Loan alg. 5.2.4).
  for (int n = 0; n < 3; ++n) {
    for (int m = rows - 1; m > n; --m) {
      const double a = Hf(m - 1, n);
      const double b = Hf(m, n);
      if (b == 0.0) continue;
      const double h = std::hypot(a, b);
      const double c = a / h;
      const double s = b / h;
      RotateRows(Hf, m - 1, n, c, s);
      RotateRows(Hx, m - 1, 0, c, s);
      const double ra = res(m - 1);
      const double rb = res(m);
      res(m - 1) = c * ra + s * rb;
      res(m) = -s * ra + c * rb;
    }
  }
}

void NullspaceProjectInPlace(Eigen::MatrixXd* H_f, Eigen::MatrixXd* H_x, Eigen::VectorXd* r) {
  FeatureQrInPlace(H_f, H_x, r);
  Eigen::MatrixXd& Hx = *H_x;
  Eigen::VectorXd& res = *r;
  const int rows = static_cast<int>(Hx.rows());
  // Rows 3.. of Q^T H_f are zero: they are the left null-space projection.
  Hx = Hx.bottomRows(rows - 3).eval();
  res = res.tail(rows - 3).eval();
}

}  // namespace tdvio

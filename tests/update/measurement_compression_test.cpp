// QR measurement compression keeps H^T H and H^T r, hence the Kalman update.
#include "update/measurement_compression.h"

#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <gtest/gtest.h>

#include "tdvio/core/error.h"
#include "test_support/test_rng.h"
#include "update/random_matrix.h"

namespace tdvio {
namespace {

using testing::RandomMatrix;

TEST(MeasurementCompression, KeepsInformationAndProjectedResidual) {
  sim::SimRng rng = testing::TestRng(4);
  // 1000 x 12 takes the dense blocked QR (more than 8 rows per column, no zeros).
  for (auto [rows, cols] :
       {std::pair<int, int>{40, 12}, {301, 60}, {13, 12}, {1000, 12}}) {
    const Eigen::MatrixXd H0 = RandomMatrix(rows, cols, &rng);
    const Eigen::VectorXd r0 = RandomMatrix(rows, 1, &rng);
    Eigen::MatrixXd H = H0;
    Eigen::VectorXd r = r0;
    double dropped = -1.0;
    CompressMeasurementInPlace(&H, &r, &dropped);
    ASSERT_EQ(H.rows(), cols);
    ASSERT_EQ(H.cols(), cols);
    ASSERT_EQ(r.rows(), cols);
    EXPECT_LT((H.transpose() * H - H0.transpose() * H0).norm(), 1e-9) << rows << "x" << cols;
    EXPECT_LT((H.transpose() * r - H0.transpose() * r0).norm(), 1e-9) << rows << "x" << cols;
    EXPECT_NEAR(r.squaredNorm() + dropped, r0.squaredNorm(), 1e-9);
    EXPECT_GT(dropped, 0.0);
    // Upper triangular.
    EXPECT_EQ(H.triangularView<Eigen::StrictlyLower>().toDenseMatrix().norm(), 0.0);
  }
}

TEST(MeasurementCompression, KalmanUpdateUnchanged) {
  sim::SimRng rng = testing::TestRng(5);
  const int rows = 80, n = 15;
  const double sigma2 = 0.3;
  const Eigen::MatrixXd A = RandomMatrix(n, n, &rng);
  const Eigen::MatrixXd P = A * A.transpose() + Eigen::MatrixXd::Identity(n, n);
  const Eigen::MatrixXd H0 = RandomMatrix(rows, n, &rng);
  const Eigen::VectorXd r0 = RandomMatrix(rows, 1, &rng);
  auto update = [&](const Eigen::MatrixXd& H, const Eigen::VectorXd& r, Eigen::MatrixXd* P_new,
                    Eigen::VectorXd* dx) {
    const Eigen::MatrixXd S =
        H * P * H.transpose() + sigma2 * Eigen::MatrixXd::Identity(H.rows(), H.rows());
    const Eigen::MatrixXd K = P * H.transpose() * S.ldlt().solve(Eigen::MatrixXd::Identity(H.rows(), H.rows()));
    *dx = K * r;
    *P_new = P - K * H * P;
  };
  Eigen::MatrixXd P_full, P_comp;
  Eigen::VectorXd dx_full, dx_comp;
  update(H0, r0, &P_full, &dx_full);
  Eigen::MatrixXd H = H0;
  Eigen::VectorXd r = r0;
  CompressMeasurementInPlace(&H, &r);
  update(H, r, &P_comp, &dx_comp);
  EXPECT_LT((P_full - P_comp).norm(), 1e-9 * P.norm());
  EXPECT_LT((dx_full - dx_comp).norm(), 1e-9 * (1.0 + dx_full.norm()));
}

// The MSCKF layout the row sort exploits: blocks of rows (tracks) that are zero left of their
// oldest clone's columns, in mixed order, blocks with an inner zero column, all-zero rows.
// Against a dense Householder QR of the same H: same H^T H, H^T r, dropped residual and
// |diag T_H|. Then with column 0 zero (rank deficient: no reflector there, T_H(0, 0) = 0):
// H^T H and H^T r still kept (Q1 then spans more than range(H), so the split of |r|^2 is
// not unique).
TEST(MeasurementCompression, StaircaseRowsMatchDenseQr) {
  sim::SimRng rng = testing::TestRng(7);
  const int cols = 4 * 6 + 6;  // 4 clones, extrinsics last
  std::vector<Eigen::MatrixXd> blocks;
  for (int len : {2, 4, 1, 3, 4, 2, 0, 3, 1, 4}) {
    Eigen::MatrixXd B = Eigen::MatrixXd::Zero(2 * len + 1, cols);
    if (len > 0) {
      B.middleCols(6 * (4 - len), 6 * len) = RandomMatrix(2 * len + 1, 6 * len, &rng);
      B.rightCols(6) = RandomMatrix(2 * len + 1, 6, &rng);
      if (len < 4) B.col(6 * (4 - len) + 1).setZero();  // an inner zero column
    }
    blocks.push_back(B);
  }
  int rows = 0;
  for (const auto& B : blocks) rows += static_cast<int>(B.rows());
  Eigen::MatrixXd H0(rows, cols);
  int row = 0;
  for (const auto& B : blocks) {
    H0.middleRows(row, B.rows()) = B;
    row += static_cast<int>(B.rows());
  }
  const Eigen::VectorXd r0 = RandomMatrix(rows, 1, &rng);
  for (const bool deficient : {false, true}) {
    if (deficient) H0.col(0).setZero();
    Eigen::MatrixXd H = H0;
    Eigen::VectorXd r = r0;
    double dropped = -1.0;
    CompressMeasurementInPlace(&H, &r, &dropped);
    ASSERT_EQ(H.rows(), cols);
    ASSERT_EQ(r.size(), cols);
    EXPECT_EQ(H.triangularView<Eigen::StrictlyLower>().toDenseMatrix().norm(), 0.0);
    const double scale = (H0.transpose() * H0).norm();
    EXPECT_LT((H.transpose() * H - H0.transpose() * H0).norm(), 1e-13 * scale) << deficient;
    EXPECT_LT((H.transpose() * r - H0.transpose() * r0).norm(), 1e-13 * scale) << deficient;
    EXPECT_NEAR(r.squaredNorm() + dropped, r0.squaredNorm(), 1e-12 * r0.squaredNorm());
    if (deficient) {
      EXPECT_EQ(H(0, 0), 0.0);
      continue;
    }
    Eigen::HouseholderQR<Eigen::MatrixXd> qr(H0);
    Eigen::VectorXd qtr = r0;
    qtr.applyOnTheLeft(qr.householderQ().adjoint());
    EXPECT_NEAR(dropped, qtr.tail(rows - cols).squaredNorm(), 1e-12 * r0.squaredNorm());
    EXPECT_GT(dropped, 0.0);
    const Eigen::MatrixXd Rd = qr.matrixQR().topRows(cols).triangularView<Eigen::Upper>();
    EXPECT_LT((H.diagonal().cwiseAbs() - Rd.diagonal().cwiseAbs()).norm(), 1e-12 * H0.norm());
  }
}

TEST(MeasurementCompression, WideOrSquareUnchanged) {
  sim::SimRng rng = testing::TestRng(6);
  const Eigen::MatrixXd H0 = RandomMatrix(5, 9, &rng);
  const Eigen::VectorXd r0 = RandomMatrix(5, 1, &rng);
  Eigen::MatrixXd H = H0;
  Eigen::VectorXd r = r0;
  double dropped = -1.0;
  CompressMeasurementInPlace(&H, &r, &dropped);
  EXPECT_EQ(H, H0);
  EXPECT_EQ(r, r0);
  EXPECT_EQ(dropped, 0.0);
}

TEST(MeasurementCompression, MismatchThrows) {
  Eigen::MatrixXd H(5, 2);
  Eigen::VectorXd r(4);
  EXPECT_THROW(CompressMeasurementInPlace(&H, &r), InputError);
  EXPECT_THROW(CompressMeasurementInPlace(nullptr, &r), InputError);
}

}  // namespace
}  // namespace tdvio

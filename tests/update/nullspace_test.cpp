// Left null-space projection: Givens result against an explicit SVD null space.
#include "update/nullspace.h"


#include <Eigen/SVD>
#include <gtest/gtest.h>

#include "tdvio/core/error.h"
#include "test_support/test_rng.h"
#include "update/random_matrix.h"

namespace tdvio {
namespace {

using testing::RandomMatrix;

// Orthonormal basis of the left null space of A (rows x 3), from the full SVD.
Eigen::MatrixXd SvdLeftNullspace(const Eigen::MatrixXd& A, int rank) {
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullU);
  return svd.matrixU().rightCols(A.rows() - rank);
}

TEST(Nullspace, ProjectedRowsAnnihilateHfAndAreOrthonormal) {
  sim::SimRng rng = testing::TestRng(1);
  for (int m : {2, 3, 7, 15}) {
    const int rows = 2 * m;
    Eigen::MatrixXd H_f = RandomMatrix(rows, 3, &rng);
    const Eigen::MatrixXd H_f0 = H_f;
    // Projecting the identity gives the operator Q2^T itself.
    Eigen::MatrixXd Q2t = Eigen::MatrixXd::Identity(rows, rows);
    Eigen::VectorXd r = Eigen::VectorXd::Zero(rows);
    NullspaceProjectInPlace(&H_f, &Q2t, &r);
    ASSERT_EQ(Q2t.rows(), rows - 3);
    ASSERT_EQ(r.rows(), rows - 3);
    EXPECT_LT((Q2t * H_f0).norm(), 1e-12 * H_f0.norm()) << "M = " << m;
    EXPECT_LT((Q2t * Q2t.transpose() - Eigen::MatrixXd::Identity(rows - 3, rows - 3)).norm(), 1e-12);
  }
}

TEST(Nullspace, InformationMatchesExplicitSvdNullspace) {
  sim::SimRng rng = testing::TestRng(2);
  for (int m : {2, 5, 11}) {
    const int rows = 2 * m;
    const int cols = 21;
    Eigen::MatrixXd H_f = RandomMatrix(rows, 3, &rng);
    Eigen::MatrixXd H_x = RandomMatrix(rows, cols, &rng);
    Eigen::VectorXd r = RandomMatrix(rows, 1, &rng);
    const Eigen::MatrixXd N = SvdLeftNullspace(H_f, 3);
    ASSERT_LT((N.transpose() * H_f).norm(), 1e-12);  // the oracle itself
    const Eigen::MatrixXd NHx = N.transpose() * H_x;
    const Eigen::VectorXd Nr = N.transpose() * r;

    Eigen::MatrixXd Hf = H_f, Hx = H_x;
    Eigen::VectorXd rr = r;
    // Carry H_f along as extra columns of H_x: its projection must vanish.
    Eigen::MatrixXd Hx_aug(rows, cols + 3);
    Hx_aug << H_x, H_f;
    Eigen::VectorXd r_aug = r;
    NullspaceProjectInPlace(&Hf, &Hx_aug, &r_aug);
    EXPECT_LT(Hx_aug.rightCols(3).norm(), 1e-12 * H_f.norm());
    Hf = H_f;
    NullspaceProjectInPlace(&Hf, &Hx, &rr);
    ASSERT_EQ(Hx.rows(), rows - 3);
    // Basis-independent quantities: H^T H, H^T r, r^T r.
    EXPECT_LT((Hx.transpose() * Hx - NHx.transpose() * NHx).norm(), 1e-9);
    EXPECT_LT((Hx.transpose() * rr - NHx.transpose() * Nr).norm(), 1e-9);
    EXPECT_NEAR(rr.squaredNorm(), Nr.squaredNorm(), 1e-9);
  }
}

TEST(Nullspace, RankDeficientHfStillAnnihilated) {
  sim::SimRng rng = testing::TestRng(3);
  const int rows = 10;
  Eigen::MatrixXd H_f = RandomMatrix(rows, 3, &rng);
  H_f.col(2) = 0.5 * H_f.col(0) - 2.0 * H_f.col(1);  // rank 2
  const Eigen::MatrixXd H_f0 = H_f;
  Eigen::MatrixXd Q2t = Eigen::MatrixXd::Identity(rows, rows);
  Eigen::VectorXd r = Eigen::VectorXd::Zero(rows);
  NullspaceProjectInPlace(&H_f, &Q2t, &r);
  EXPECT_LT((Q2t * H_f0).norm(), 1e-12 * H_f0.norm());
}

TEST(Nullspace, BadSizesThrow) {
  Eigen::MatrixXd H_f(6, 3), H_x(6, 4);
  Eigen::VectorXd r(5);
  H_f.setOnes();
  H_x.setOnes();
  r.setOnes();
  EXPECT_THROW(NullspaceProjectInPlace(&H_f, &H_x, &r), InputError);
  Eigen::MatrixXd H_f2(3, 3), H_x2(3, 4);
  Eigen::VectorXd r2(3);
  EXPECT_THROW(NullspaceProjectInPlace(&H_f2, &H_x2, &r2), InputError);
  Eigen::MatrixXd H_f3(6, 2);
  EXPECT_THROW(NullspaceProjectInPlace(&H_f3, &H_x, &r), InputError);
  EXPECT_THROW(NullspaceProjectInPlace(nullptr, &H_x, &r), InputError);
}

}  // namespace
}  // namespace tdvio

// Left null-space projection of a stacked feature Jacobian (MSCKF, Mourikis & Roumeliotis
// 2007 eq. 23-24; used unchanged by Li & Mourikis 2014 sec. 5.2). Math: docs/math/msckf.md,
// section "Null-space projection".
//
// The linearised residual of one feature seen in M views is r = H_x dx + H_f dp_f + n with
// H_f of size 2M x 3. With the QR factorisation H_f = [Q1 Q2] [R1; 0], the rows of Q2^T span
// the left null space of H_f, so Q2^T r = Q2^T H_x dx + Q2^T n no longer depends on the
// feature error, and Q2^T n keeps the isotropic covariance sigma^2 I (Q2 has orthonormal
// columns). Q is built from Givens rotations and applied in place; it is never formed.
// The bottom-up Givens order keeps the projected rows sparse: a row mixes only the later
// observations, so it is zero on the older clones' columns, which CompressMeasurementInPlace
// skips. (Measured on the corridor, 2026-12: three Householder reflectors instead cut this
// function by 20% but fill those zeros and double the compression, +9% back end overall.)
#pragma once

#include <Eigen/Core>

namespace tdvio {

/// Applies Q^T (QR of H_f by Givens rotations) to H_f, H_x and r in place and keeps the last
/// rows - 3 rows of H_x and r: on return H_x is (rows-3) x cols, r has rows-3 entries and
/// H_f is its (destroyed) triangular factor. Rows of H_f, H_x and r must agree and be > 3,
/// H_f must have 3 columns; otherwise throws tdvio::InputError naming the sizes. If H_f is
/// rank deficient the result is still in its left null space (one more direction of the
/// null space is then simply not used).
void NullspaceProjectInPlace(Eigen::MatrixXd* H_f, Eigen::MatrixXd* H_x, Eigen::VectorXd* r);

/// The same Givens rotations Q^T applied to H_f, H_x and r in place, keeping every row: on
/// return H_f is upper triangular (its top 3 rows are R1, the rest zero), the top 3 rows of
/// H_x and r are Q1^T H_x and Q1^T r (they involve the feature error: the rows of a delayed
/// landmark initialisation, docs/math/slam.md) and the rows below are the null-space
/// projection of NullspaceProjectInPlace. Same size checks.
void FeatureQrInPlace(Eigen::MatrixXd* H_f, Eigen::MatrixXd* H_x, Eigen::VectorXd* r);

}  // namespace tdvio

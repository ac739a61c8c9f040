// QR measurement compression (Mourikis & Roumeliotis 2007 sec. III-C, eq. 26-28): a stacked
// update r = H dx + n, n ~ N(0, sigma^2 I), with more rows than columns is replaced by
// r' = Q1^T r = T_H dx + Q1^T n, where H = [Q1 Q2] [T_H; 0] and T_H is upper triangular. The
// noise of r' is again sigma^2 I (of the smaller size). Math: docs/math/msckf.md, section
// "Measurement compression".
//
// Preserved exactly (to rounding): H^T R^-1 H and H^T R^-1 r, i.e. everything the EKF update
// uses; the Kalman update with (T_H, r') equals the one with (H, r). Of r^T R^-1 r only the
// part in the range of H is kept: the discarded |Q2^T r|^2 is reported, so a caller that
// still needs the full Mahalanobis distance can add it back (gate *before* compressing).
#pragma once

#include <Eigen/Core>

namespace tdvio {

/// Compresses (H, r) in place with a Householder QR of H that skips known zeros: rows are
/// sorted by their first non-zero column (the stacked MSCKF H is zero left of each track's
/// oldest clone) and each column's reflector spans only the rows that can be non-zero there
/// (corridor: 2.7M -> 1.1M instructions per call). When H has more rows than
/// columns, on return H has min(rows, cols) = cols rows (upper triangular) and r as many
/// entries; otherwise H and r are left unchanged. Optional output: |Q2^T r|^2, the squared
/// residual norm that was dropped (0 when nothing was compressed). Throws
/// tdvio::InputError if H and r have different numbers of rows.
void CompressMeasurementInPlace(Eigen::MatrixXd* H, Eigen::VectorXd* r,
                                double* discarded_residual_sq = nullptr);

}  // namespace tdvio

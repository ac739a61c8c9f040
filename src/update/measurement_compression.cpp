#include "update/measurement_compression.h"

#include <algorithm>
#include <numeric>
#include <sstream>
#include <vector>

#include <Eigen/Householder>
#include <Eigen/QR>

#include "tdvio/core/error.h"

namespace tdvio {

namespace {

// The dense blocked QR for more rows than this per column unless the profile QR needs at
// most kMaxProfileFraction of its flops.
constexpr Eigen::Index kMaxRowsPerColumn = 8;
constexpr double kMaxProfileFraction = 0.5;

}  // namespace

void CompressMeasurementInPlace(Eigen::MatrixXd* H, Eigen::VectorXd* r,
                                double* discarded_residual_sq) {
  if (H == nullptr || r == nullptr) throw InputError("CompressMeasurementInPlace: null argument");
  if (H->rows() != r->rows()) {
    std::ostringstream os;
    os << "CompressMeasurementInPlace: H has " << H->rows() << " rows but r has " << r->rows();
    throw InputError(os.str());
  }
  if (discarded_residual_sq) *discarded_residual_sq = 0.0;
  const Eigen::Index rows = H->rows();
  const Eigen::Index cols = H->cols();
  if (rows <= cols || cols == 0) return;
  // H = Q [T_H; 0] (Householder); r <- Q^T r without forming Q (eq. 27-28 of Mourikis &
  // Roumeliotis 2007). The stacked MSCKF H is zero left of each track's oldest clone, so the
  // rows are sorted by their first non-zero column (a permutation, part of Q) and the
  // reflector of column j spans only the rows that can be non-zero there: rows [j, last_j)
  // with last_j = #rows whose first non-zero column is <= j. A reflector on rows [j, last_j)
  // touches no row that is zero in column j, so this profile is kept as j advances.
  std::vector<Eigen::Index> first(rows, cols);
  for (Eigen::Index i = 0; i < rows; ++i) {
    for (Eigen::Index j = 0; j < cols; ++j) {
      if ((*H)(i, j) != 0.0) {
        first[i] = j;
        break;
      }
    }
  }
  // Tall and not sparse enough (e.g. 1881 x 72 from 100 full-window tracks): Eigen's blocked
  // (level-3) QR beats these column-by-column reflectors (measured ~8% there), while on the
  // corridor's ~145 x 72 the profile QR takes 2.5x fewer instructions.
  if (rows > kMaxRowsPerColumn * cols) {
    std::vector<Eigen::Index> sorted = first;
    std::sort(sorted.begin(), sorted.end());
    double profile = 0.0, dense = 0.0;  // sum over columns of rows x columns touched
    Eigen::Index last = 0;
    for (Eigen::Index j = 0; j < cols; ++j) {
      while (last < rows && sorted[last] <= j) ++last;
      profile += static_cast<double>(std::max<Eigen::Index>(last - j, 0)) * (cols - j);
      dense += static_cast<double>(rows - j) * (cols - j);
    }
    if (profile > kMaxProfileFraction * dense) {
      Eigen::HouseholderQR<Eigen::Ref<Eigen::MatrixXd>> qr(*H);
      r->applyOnTheLeft(qr.householderQ().adjoint());
      if (discarded_residual_sq) *discarded_residual_sq = r->tail(rows - cols).squaredNorm();
      const Eigen::MatrixXd T = H->topRows(cols).triangularView<Eigen::Upper>();
      *H = T;
      r->conservativeResize(cols);
      return;
    }
  }
  std::vector<Eigen::Index> order(rows);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](Eigen::Index a, Eigen::Index b) { return first[a] < first[b]; });
  Eigen::MatrixXd A(rows, cols);
  Eigen::VectorXd b(rows);
  for (Eigen::Index k = 0; k < rows; ++k) {
    A.row(k) = H->row(order[k]);
    b(k) = (*r)(order[k]);
  }
  Eigen::VectorXd workspace(cols);
  Eigen::Index last = 0;  // rows [0, last) have their first non-zero column <= j
  for (Eigen::Index j = 0; j < cols; ++j) {
    while (last < rows && first[order[last]] <= j) ++last;
    const Eigen::Index len = last - j;  // rows j .. last-1
    if (len < 2) continue;              // nothing below the diagonal to annihilate
    double tau = 0.0, beta = 0.0;
    A.col(j).segment(j, len).makeHouseholderInPlace(tau, beta);
    const auto essential = A.col(j).segment(j + 1, len - 1);
    A.block(j, j + 1, len, cols - j - 1).applyHouseholderOnTheLeft(essential, tau, workspace.data());
    b.segment(j, len).applyHouseholderOnTheLeft(essential, tau, workspace.data());
    A(j, j) = beta;
    A.col(j).segment(j + 1, len - 1).setZero();
  }
  if (discarded_residual_sq) *discarded_residual_sq = b.tail(rows - cols).squaredNorm();
  *H = A.topRows(cols).triangularView<Eigen::Upper>();
  *r = b.head(cols);
}

}  // namespace tdvio

#include "tdvio/update/measurement_compression.h"

#include <sstream>

#include <Eigen/Householder>
#include <Eigen/QR>

#include "tdvio/core/error.h"

namespace tdvio {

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
  // Roumeliotis 2007).
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(*H);
  Eigen::VectorXd qtr = *r;
  qtr.applyOnTheLeft(qr.householderQ().adjoint());
  if (discarded_residual_sq) *discarded_residual_sq = qtr.tail(rows - cols).squaredNorm();
  *H = qr.matrixQR().topRows(cols).triangularView<Eigen::Upper>();
  *r = qtr.head(cols);
}

}  // namespace tdvio

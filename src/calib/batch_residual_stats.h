// Residual statistics of the batch calibration's report (Kalibr-style: per sensor, in its
// unit), evaluated on a built problem without the robust loss.
#pragma once

#include <cstddef>
#include <utility>
#include <vector>

#include <ceres/ceres.h>

#include "tdvio/calib/batch_calibration.h"

namespace tdvio {
namespace calib {

/// Statistics of the norm of samples (mean, rms, median, p95, max); count = size.
BatchResidualStats NormStats(std::vector<double> norms);

/// The corners' reprojection errors [px] (residuals whitened by sigma_px are scaled back);
/// outliers: norm above outlier_sigmas * sigma_px.
BatchResidualStats CornerStats(const ceres::Problem& problem,
                               const std::vector<std::pair<ceres::ResidualBlockId, size_t>>& ids,
                               double sigma_px, double outlier_sigmas);

/// Norms of whitened residual blocks [sigma].
BatchResidualStats WhitenedStats(const ceres::Problem& problem,
                                 const std::vector<ceres::ResidualBlockId>& ids);

}  // namespace calib
}  // namespace tdvio

// The cross-correlation baseline of TD-ICP's tables and its coarse initial tau: the angular
// rate norms of the two curves (finite differences of consecutive points, which the choice
// of frames does not affect), resampled on a uniform grid, normalised cross-correlation over
// the lags [-max_delay_s, max_delay_s], and a parabola through the peak and its neighbours
// for the sub-sample lag. Derivation: docs/math/tdicp.md ("Cross-correlation").
#pragma once

#include "tdvio/calib/orientation_curve.h"

namespace tdvio {

struct CrossCorrelationResult {
  bool ok = false;
  double tau_s = 0;        ///< Kelly's tau: source stamp - target stamp of the same instant
  double peak = 0;         ///< normalised correlation at the peak (in [-1, 1])
  double grid_step_s = 0;
};

/// grid_step_s <= 0: the median sample period of the target curve.
CrossCorrelationResult CrossCorrelateRateNorms(const OrientationCurve& source,
                                               const OrientationCurve& target,
                                               double max_delay_s, double grid_step_s = 0.0);

}  // namespace tdvio

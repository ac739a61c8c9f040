// Monte Carlo of the batch calibration beside the map filter, on the same trials: each trial
// is the Monte Carlo setup of eval/monte_carlo.h (a simulated run with its own td, the
// initial calibration guess drawn around the truth), calibrated by the map filter as
// tdvio_replay runs it on a board recording (static init, board frame, the same guess; the
// priors are the guess's sigmas) and by the batch (CalibrateBatch from the same guess).
// Both: the final td and extrinsic errors and their NEES against the estimator's own
// covariance (ErrorAgainst for the filter; the batch's tangent for the batch).
#pragma once

#include <ostream>
#include <string>
#include <vector>

#include "tdvio/calib/batch_calibration.h"
#include "eval/monte_carlo.h"

namespace tdvio {

/// One estimator's final calibration on one trial.
struct CalibrationTrialError {
  bool ok = false;
  std::string failure;
  double td_error_s = 0, td_sigma_s = 0;
  double rot_error_rad = 0, trans_error_m = 0;
  double nees_td = 0, nees_extrinsics = 0;  ///< 1 and 6 dof
  double wall_s = 0;
};

struct BatchTrialResult {
  int index = 0;
  double true_td_s = 0;
  CalibrationTrialError batch, filter;
};

/// Averages of one estimator over the trials it finished.
struct CalibrationMonteCarloStats {
  int ok = 0;
  double rmse_td_ms = 0, rmse_q_CI_deg = 0, rmse_p_CI_mm = 0;
  double nees_td = 0, nees_extrinsics = 0;
  double mean_wall_s = 0;
};

struct BatchMonteCarloSummary {
  int trials = 0;
  CalibrationMonteCarloStats batch, filter;
  std::vector<BatchTrialResult> results;
};

/// One trial: the filter and the batch on SetUpMonteCarloTrial(options, index).
BatchTrialResult RunBatchMonteCarloTrial(const MonteCarloOptions& options,
                                         const BatchCalibrationOptions& batch, int index);

/// All trials on options.threads joined threads, then the averages (over the trials each
/// estimator finished: a filter run that stopped or lost track is left out of its averages
/// and listed).
BatchMonteCarloSummary RunBatchMonteCarlo(const MonteCarloOptions& options,
                                          const BatchCalibrationOptions& batch);

void PrintBatchMonteCarloTable(const BatchMonteCarloSummary& s, std::ostream& os);
void WriteBatchMonteCarloJson(const BatchMonteCarloSummary& s, const MonteCarloOptions& options,
                              std::ostream& os);

}  // namespace tdvio

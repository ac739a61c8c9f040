// Monte Carlo of TD-ICP in the conditions of Kelly & Sukhatme 2010, sec. 6 (Table 1):
// the ks-board1..3 trajectories, camera 15 Hz, IMU 100 Hz, 0.5 px, true delay ~ N(0, 25 ms),
// initial rotation perturbed 5 deg per axis, true rho_D^S = -[0.33 0.33 0.33]. Each trial
// simulates once and runs both variants of TD-ICP and the cross-correlation baseline on the
// same data (tdvio_tdicp_montecarlo; results in docs/RESULTS.md sec. 10).
#pragma once

#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

#include "tdvio/calib/tdicp_calibration.h"
#include "tdvio/calib/tdicp_encoder.h"
#include "tdvio/core/constants.h"
#include "tdvio/core/options_table.h"
#include "sim/sim_config.h"

namespace tdvio {

/// sim::KsPaperBoard (ks-board<which> with K&S' true rotation).
sim::SimulationConfig PaperBoardConfig(int which);

/// The target sensor's scenario: PaperBoardConfig (imu), ks-wheel<which> or ks-pantilt<which>
/// (sim/scenarios.h: without pitch and roll, resp. without roll, with the encoder).
sim::SimulationConfig EncoderBoardConfig(int which, TdIcpSensor sensor);

struct TdIcpMonteCarloOptions {
  TdIcpSensor sensor = TdIcpSensor::kImu;
  double encoder_sigma_rad = 1e-3;  ///< wheel / pan-tilt angle noise
  std::vector<int> boards = {1, 2, 3};
  int trials = 100;
  uint64_t seed = 1;
  int threads = 1;
  double td_sigma_s = 0.025;
  double rotation_sigma_rad = 5.0 * kPi / 180.0;  ///< per axis
  TdIcpCalibrationOptions calibration;            ///< variant set per run
  std::string validate() const;
};

/// One method's answer in one trial.
struct TdIcpMethodResult {
  bool ok = false;
  double tau_error_s = 0;       ///< estimated tau - true tau (Kelly's sign)
  /// IMU, pan-tilt: angle of R_C_D's error; wheel: of the yaw axis in C (the rotation about
  /// it is not observable from yaw alone).
  double rotation_error_deg = 0;
  int iterations = 0;
  double wall_s = 0;
};

struct TdIcpTrial {
  int board = 0, index = 0;
  double true_td_s = 0;
  /// refined: the interpolated variant's answer refined over the corners (IMU target only;
  /// board.refine_corners).
  TdIcpMethodResult paper, interpolated, refined, cross_correlation;
};

/// Statistics of one method over one board's trials (the columns of Table 1).
struct TdIcpMethodStats {
  int trials = 0, failed = 0;
  double avg_iterations = 0;
  double tau_mean_ms = 0, tau_std_ms = 0, tau_mean_abs_ms = 0, tau_max_abs_ms = 0;
  double rot_mean_abs_deg = 0, rot_std_deg = 0;
  double mean_wall_s = 0;
  double corr_initial_delay = 0;  ///< correlation of the true delay with the error
};

struct TdIcpMonteCarloSummary {
  TdIcpMonteCarloOptions options;
  std::vector<TdIcpTrial> trials;
  /// Per board (options.boards order): paper, interpolated, refined (IMU target only),
  /// cross-correlation.
  std::vector<TdIcpMethodStats> paper, interpolated, refined, cross_correlation;
  double wall_s = 0;
};

TdIcpTrial RunTdIcpTrial(const TdIcpMonteCarloOptions& options, int board, int index);
TdIcpMonteCarloSummary RunTdIcpMonteCarlo(const TdIcpMonteCarloOptions& options);
void PrintTdIcpMonteCarloTable(const TdIcpMonteCarloSummary& summary, std::ostream& os);
void WriteTdIcpMonteCarloJson(const TdIcpMonteCarloSummary& summary, std::ostream& os);

}  // namespace tdvio

// What the batch calibration's motion models (discrete nodes, batch_calibration.cpp; the
// spline, batch_spline.cpp) share: the frames used, the noise and the loss of the options,
// the solver's settings, and the covariance of td and the extrinsics at the solution.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <ceres/ceres.h>

#include "tdvio/calib/batch_calibration.h"
#include "calib/batch_seed.h"

namespace tdvio {
namespace calib {

/// The frames with at least `min_corners` corners of the board whose capture time, with td
/// moving by up to `margin_s`, stays inside the IMU's span; *skipped counts the others.
std::vector<BoardFrame> BoardFrames(const Dataset& data, double td_s, int min_corners,
                                    double margin_s, int64_t* skipped);

/// Where both motion models start: the frames used, the nodes (one per frame, at
/// t_cam + td of the seed) from the seed trajectory or a PnP of every frame, gravity in B
/// as the rotation q_B_G (g_B = R_B_G (0, 0, -g)).
struct BatchStart {
  std::vector<BoardFrame> frames;
  std::vector<int64_t> node_t_ns;
  std::vector<NodeState> nodes;
  Eigen::Quaterniond q_B_G = Eigen::Quaterniond::Identity();
};

/// The start of a batch problem; sets result->seed_calib, frames_used, frames_skipped and
/// says the seed line. Throws InputError with fewer than 3 usable frames.
BatchStart StartBatch(const Dataset& data, const CameraModel& camera, const BatchSeed& seed,
                      const BatchCalibrationOptions& options, const BatchProgress& progress,
                      BatchCalibrationResult* result);

/// imu.yaml's densities times the options' scales.
ImuNoise ScaledNoise(const ImuNoise& noise, const BatchCalibrationOptions& options);

/// The robust loss on the corners (nullptr for none), in corner sigmas.
std::unique_ptr<ceres::LossFunction> MakeLoss(const BatchCalibrationOptions& options);

/// Levenberg-Marquardt on SuiteSparse with the options' linear solver and threads.
ceres::Solver::Options SolverOptions(const BatchCalibrationOptions& options);

/// One solve of `problem` with SolverOptions: records the costs (cost_seed at solve 0),
/// iterations, solves, convergence, message and reduced chi2 into *result, adds its time to
/// *solve_s, and returns the progress line (td moved from td_lin_s to td_s).
std::string RunSolve(ceres::Problem* problem, const BatchCalibrationOptions& options, int solve,
                     const double* td, double td_lin_s, BatchCalibrationResult* result,
                     double* solve_s);

/// The covariance of [dphi_I, p_C_I, td] of the blocks `extrinsics` and `td` into
/// result->covariance and ->sigmas (covariance_ok), and, when `intrinsics` is given, the
/// sigmas of its first n_intrinsics entries; the time in result->covariance_s.
void ComputeCalibrationCovariance(ceres::Problem* problem, const double* extrinsics,
                                  const double* td, const double* intrinsics, int n_intrinsics,
                                  const BatchCalibrationOptions& options,
                                  BatchCalibrationResult* result);

}  // namespace calib
}  // namespace tdvio

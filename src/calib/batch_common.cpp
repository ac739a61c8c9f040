#include "calib/batch_common.h"

#include <chrono>
#include <cmath>
#include <map>
#include <sstream>
#include <string>
#include <utility>

#include "tdvio/core/error.h"
#include "tdvio/core/time.h"

namespace tdvio {
namespace calib {

std::vector<BoardFrame> BoardFrames(const Dataset& data, double td_s, int min_corners,
                                    double margin_s, int64_t* skipped) {
  std::map<int64_t, Eigen::Vector3d> board;
  for (const Landmark& l : data.landmarks) board[l.id] = l.p_m;
  const int64_t lo = data.imu.front().t_ns + SecondsToNs(margin_s);
  const int64_t hi = data.imu.back().t_ns - SecondsToNs(margin_s);
  std::vector<BoardFrame> frames;
  *skipped = 0;
  for (const CameraFrame& f : data.frames) {
    const int64_t t_imu = f.t_ns + SecondsToNs(td_s);
    BoardFrame b;
    b.t_cam_ns = f.t_ns;
    for (const FeatureObservation& o : f.features) {
      auto it = board.find(o.feature_id);
      if (it == board.end() || !o.uv_px.allFinite()) continue;
      b.p_B.push_back(it->second);
      b.uv_px.push_back(o.uv_px);
    }
    if (static_cast<int>(b.p_B.size()) < min_corners || t_imu < lo || t_imu > hi) {
      ++*skipped;
      continue;
    }
    frames.push_back(std::move(b));
  }
  return frames;
}

BatchStart StartBatch(const Dataset& data, const CameraModel& camera, const BatchSeed& seed,
                      const BatchCalibrationOptions& options, const BatchProgress& progress,
                      BatchCalibrationResult* result) {
  result->seed_calib = seed.calib;
  const double margin_s = 0.2;  // td may move this far without a frame leaving the IMU's span
  BatchStart st;
  st.frames = BoardFrames(data, seed.calib.td_s, options.min_corners_per_frame, margin_s,
                          &result->frames_skipped);
  if (st.frames.size() < 3) {
    throw InputError("batch calibration: " + std::to_string(st.frames.size()) +
                     " frames with at least " + std::to_string(options.min_corners_per_frame) +
                     " board corners inside the IMU's span; 3 needed");
  }
  result->frames_used = static_cast<int64_t>(st.frames.size());
  st.node_t_ns.resize(st.frames.size());
  for (size_t k = 0; k < st.frames.size(); ++k) {
    st.node_t_ns[k] = st.frames[k].t_cam_ns + SecondsToNs(seed.calib.td_s);
  }
  int pnp_failures = 0;
  st.nodes = InitialNodes(camera, seed, st.frames, st.node_t_ns, &pnp_failures);
  const Eigen::Vector3d g0 =
      seed.g_B ? Eigen::Vector3d(seed.g_B->normalized() * options.gravity_mps2)
               : GravityFromSpecificForce(data.imu, st.nodes, st.node_t_ns, options.gravity_mps2);
  st.q_B_G = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d(0, 0, -1), g0.normalized());
  if (progress) {
    std::ostringstream os;
    os << "seed (" << seed.source << "): " << st.frames.size() << " frames ("
       << result->frames_skipped << " left out), td " << seed.calib.td_s * 1e3 << " ms, "
       << (seed.trajectory.empty() ? "poses by PnP" : "poses from the seed trajectory");
    if (pnp_failures > 0) os << " (" << pnp_failures << " PnP failures)";
    progress(os.str());
  }
  return st;
}

ImuNoise ScaledNoise(const ImuNoise& noise_in, const BatchCalibrationOptions& options) {
  ImuNoise noise = noise_in;
  noise.gyro_noise_density *= options.imu_noise_scale;
  noise.accel_noise_density *= options.imu_noise_scale;
  noise.gyro_random_walk *= options.imu_random_walk_scale;
  noise.accel_random_walk *= options.imu_random_walk_scale;
  return noise;
}

std::unique_ptr<ceres::LossFunction> MakeLoss(const BatchCalibrationOptions& o) {
  switch (o.robust_loss) {
    case BatchRobustLoss::kHuber: return std::make_unique<ceres::HuberLoss>(o.robust_loss_sigmas);
    case BatchRobustLoss::kCauchy: return std::make_unique<ceres::CauchyLoss>(o.robust_loss_sigmas);
    case BatchRobustLoss::kNone: break;
  }
  return nullptr;
}

ceres::Solver::Options SolverOptions(const BatchCalibrationOptions& options) {
  ceres::Solver::Options so;
  so.linear_solver_type = options.linear_solver == BatchLinearSolver::kSparseSchur
                              ? ceres::SPARSE_SCHUR
                              : ceres::SPARSE_NORMAL_CHOLESKY;
  so.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
  so.num_threads = options.threads;
  so.max_num_iterations = options.max_iterations;
  so.function_tolerance = 1e-9;
  so.gradient_tolerance = 1e-12;
  so.parameter_tolerance = 1e-10;
  so.logging_type = ceres::SILENT;
  return so;
}

std::string RunSolve(ceres::Problem* problem, const BatchCalibrationOptions& options, int solve,
                     const double* td, double td_lin_s, BatchCalibrationResult* result,
                     double* solve_s) {
  ceres::Solver::Summary summary;
  const auto t0 = std::chrono::steady_clock::now();
  ceres::Solve(SolverOptions(options), problem, &summary);
  *solve_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (solve == 0) result->cost_seed = summary.initial_cost;
  result->cost_final = summary.final_cost;
  result->iterations += static_cast<int>(summary.iterations.size()) - 1;
  result->solves = solve + 1;
  result->converged = summary.termination_type == ceres::CONVERGENCE;
  result->message = summary.message;
  const double dof = static_cast<double>(summary.num_residuals_reduced -
                                         summary.num_effective_parameters_reduced);
  result->reduced_chi2 = dof > 0 ? 2.0 * summary.final_cost / dof : 0.0;
  std::ostringstream os;
  os << "solve " << solve + 1 << ": cost " << summary.initial_cost << " -> " << summary.final_cost
     << " in " << summary.iterations.size() - 1 << " iterations, "
     << summary.total_time_in_seconds << " s (Jacobians "
     << summary.jacobian_evaluation_time_in_seconds << " s, residuals "
     << summary.residual_evaluation_time_in_seconds << " s, linear solver "
     << summary.linear_solver_time_in_seconds << " s); td " << td[0] * 1e3 << " ms (moved "
     << (td[0] - td_lin_s) * 1e3 << " ms)";
  return os.str();
}

void ComputeCalibrationCovariance(ceres::Problem* problem, const double* extrinsics,
                                  const double* td, const double* intrinsics, int n_intrinsics,
                                  const BatchCalibrationOptions& options,
                                  BatchCalibrationResult* result) {
  const auto t0 = std::chrono::steady_clock::now();
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::SPARSE_QR;
  co.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
  co.num_threads = options.threads;
  ceres::Covariance covariance(co);
  std::vector<std::pair<const double*, const double*>> pairs = {
      {extrinsics, extrinsics}, {extrinsics, td}, {td, td}};
  if (intrinsics != nullptr) pairs.emplace_back(intrinsics, intrinsics);
  if (covariance.Compute(pairs, problem)) {
    Eigen::Matrix<double, 7, 7, Eigen::RowMajor> C;
    result->covariance_ok = covariance.GetCovarianceMatrixInTangentSpace({extrinsics, td}, C.data());
    if (result->covariance_ok) {
      result->covariance = C;
      result->sigmas.rot_sigma_rad = C.diagonal().head<3>().cwiseSqrt();
      result->sigmas.trans_sigma_m = C.diagonal().segment<3>(3).cwiseSqrt();
      result->sigmas.td_sigma_s = std::sqrt(C(6, 6));
    }
    if (result->covariance_ok && intrinsics != nullptr) {
      const int n = n_intrinsics;
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> Cr(n, n);
      if (covariance.GetCovarianceBlockInTangentSpace(intrinsics, intrinsics, Cr.data())) {
        result->imu_intrinsics_sigma.head(n) = Cr.diagonal().cwiseMax(0.0).cwiseSqrt();
      }
    }
  }
  result->covariance_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace calib
}  // namespace tdvio

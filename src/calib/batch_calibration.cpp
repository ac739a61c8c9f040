// The batch calibration's driver: frames and nodes, the Ceres problem, the solves with the
// nodes re-placed at t_cam + td, the covariance and the residual statistics.
// docs/math/batch_calibration.md.
#include "tdvio/calib/batch_calibration.h"

#include <array>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <sstream>

#include <ceres/ceres.h>

#include "tdvio/core/error.h"
#include "tdvio/core/time.h"
#include "calib/batch_ceres_terms.h"
#include "calib/batch_common.h"
#include "calib/batch_spline.h"
#include "calib/batch_residual_stats.h"
#include "calib/batch_seed.h"
#include "core/option_check.h"
#include "math/so3.h"

namespace tdvio {

std::string BatchCalibrationOptions::validate() const { return CheckOptions(*this); }

namespace {

using calib::BoardFrame;
using calib::MakeLoss;
using calib::NodeState;

double Seconds(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

constexpr double kFirstOrderMove_s = 0.005;

// The node states moved from their times `from_t_ns` to `to_t_ns` with the IMU: from the
// last old node at or before the new time by preintegration (exact up to the IMU model),
// before the first old node (or by less than kFirstOrderMove_s) by first order from the node.
std::vector<NodeState> MoveNodes(const std::vector<ImuSample>& imu, const ImuNoise& noise,
                                 const ImuIntrinsicsVector& intrinsics,
                                 const calib::ImuInterpolation& interp,
                                 const std::vector<NodeState>& nodes,
                                 const std::vector<int64_t>& from_t_ns,
                                 const std::vector<int64_t>& to_t_ns, const Eigen::Vector3d& g_B) {
  std::vector<NodeState> out(nodes.size());
  size_t j = 0;
  for (size_t k = 0; k < nodes.size(); ++k) {
    while (j + 1 < nodes.size() && from_t_ns[j + 1] <= to_t_ns[k]) ++j;
    // A small move stays with the node itself (first order: its own estimate beats the IMU
    // integrated from a neighbour); a large one integrates the IMU from the node before.
    const bool small = std::abs(DtSeconds(to_t_ns[k], from_t_ns[k])) < kFirstOrderMove_s;
    if (small) j = k;
    const NodeState& x = nodes[j];
    NodeState y = x;
    if (from_t_ns[j] == to_t_ns[k]) {
      out[k] = y;
      continue;
    }
    if (!small && from_t_ns[j] < to_t_ns[k]) {
      const calib::Preintegrated pre =
          calib::Preintegrate(imu, from_t_ns[j], to_t_ns[k], x.bg_rad_s, x.ba_mps2, noise,
                              intrinsics, interp);
      const Eigen::Matrix3d R = x.q_B_I.toRotationMatrix();
      y.q_B_I = Eigen::Quaterniond(R * pre.dR).normalized();
      y.v_B_I = x.v_B_I + g_B * pre.dt_s + R * pre.dv;
      y.p_B_I = x.p_B_I + x.v_B_I * pre.dt_s + 0.5 * g_B * pre.dt_s * pre.dt_s + R * pre.dp;
    } else {
      const double dt = DtSeconds(to_t_ns[k], from_t_ns[j]);
      const ImuSample s = calib::InterpolateImu(imu, from_t_ns[j]);
      const Eigen::Vector3d a_B = x.q_B_I * (s.a_I_mps2 - x.ba_mps2) + g_B;
      y.q_B_I = (x.q_B_I * so3::ExpQuat((s.w_I_rad_s - x.bg_rad_s) * dt)).normalized();
      y.p_B_I = x.p_B_I + x.v_B_I * dt + 0.5 * a_B * dt * dt;
      y.v_B_I = x.v_B_I + a_B * dt;
    }
    out[k] = y;
  }
  return out;
}

// The variables of one solve, in the blocks' ambient layouts (batch_ceres_terms.h).
struct Blocks {
  std::vector<std::array<double, 7>> pose;
  std::vector<std::array<double, 9>> speed;
  std::array<double, 7> extrinsics{};
  std::array<double, 1> td{};
  std::array<double, 4> gravity{};
  std::array<double, kImuIntrinsicsDim> intrinsics{};
};

Blocks ToBlocks(const std::vector<NodeState>& nodes, const Eigen::Quaterniond& q_C_I,
                const Eigen::Vector3d& p_C_I, double td_s, const Eigen::Quaterniond& q_B_G,
                const ImuIntrinsicsVector& intrinsics) {
  Blocks b;
  b.pose.resize(nodes.size());
  b.speed.resize(nodes.size());
  for (size_t k = 0; k < nodes.size(); ++k) {
    Eigen::Map<Eigen::Quaterniond>(b.pose[k].data()) = nodes[k].q_B_I;
    Eigen::Map<Eigen::Vector3d>(b.pose[k].data() + 4) = nodes[k].p_B_I;
    Eigen::Map<Eigen::Vector3d>(b.speed[k].data()) = nodes[k].v_B_I;
    Eigen::Map<Eigen::Vector3d>(b.speed[k].data() + 3) = nodes[k].bg_rad_s;
    Eigen::Map<Eigen::Vector3d>(b.speed[k].data() + 6) = nodes[k].ba_mps2;
  }
  Eigen::Map<Eigen::Quaterniond>(b.extrinsics.data()) = q_C_I;
  Eigen::Map<Eigen::Vector3d>(b.extrinsics.data() + 4) = p_C_I;
  b.td[0] = td_s;
  Eigen::Map<Eigen::Quaterniond>(b.gravity.data()) = q_B_G;
  Eigen::Map<ImuIntrinsicsVector>(b.intrinsics.data()) = intrinsics;
  return b;
}

}  // namespace

BatchCalibrationResult CalibrateBatch(const Dataset& data, const ImuNoise& noise_in,
                                      const BatchSeed& seed,
                                      const BatchCalibrationOptions& options,
                                      const BatchProgress& progress) {
  const auto t_start = std::chrono::steady_clock::now();
  auto say = [&](const std::string& s) { if (progress) progress(s); };
  std::string why = options.validate();
  if (!why.empty()) throw InputError("batch calibration options: " + why);
  why = noise_in.validate();
  if (!why.empty()) throw InputError("batch calibration IMU noise: " + why);
  if (data.landmarks.empty()) throw InputError("batch calibration: no board corners (landmarks)");
  if (data.imu.size() < 10) throw InputError("batch calibration: fewer than 10 IMU samples");
  const CameraModel camera(seed.calib.intrinsics);

  const ImuNoise noise = calib::ScaledNoise(noise_in, options);
  if (options.motion == BatchMotionModel::kSpline) {
    return calib::CalibrateBatchSpline(data, noise, seed, options, progress);
  }

  BatchCalibrationResult result;
  calib::BatchStart start = calib::StartBatch(data, camera, seed, options, progress, &result);
  const std::vector<BoardFrame>& frames = start.frames;
  double td_s = seed.calib.td_s;
  Eigen::Quaterniond q_C_I = seed.calib.q_C_I.normalized();
  Eigen::Vector3d p_C_I = seed.calib.p_C_I;
  std::vector<int64_t> node_t = start.node_t_ns;
  std::vector<NodeState> nodes = start.nodes;
  Eigen::Quaterniond q_B_G = start.q_B_G;

  calib::PoseManifold pose_manifold;
  calib::GravityManifold gravity_manifold;
  std::vector<int> size_effect_indices;
  for (int i = kSizeEffectOffset; i < kImuIntrinsicsDim; ++i) size_effect_indices.push_back(i);
  ceres::SubsetManifold no_size_effect(kImuIntrinsicsDim, size_effect_indices);
  const bool estimate_intrinsics = options.imu_model != BatchImuModel::kCalibrated;
  calib::ImuInterpolation interp;
  interp.cubic = options.imu_interpolation == BatchImuInterpolation::kCubic;
  interp.substeps = options.imu_substeps;
  interp.box_averaged = options.imu_samples == BatchImuSamples::kAverage;
  ImuIntrinsicsVector intrinsics = ImuIntrinsicsVector::Zero();
  ImuIntrinsicsVector prior_sigma;
  prior_sigma.head<kSizeEffectOffset>().setConstant(options.intrinsics_prior_sigma);
  prior_sigma.tail<kImuIntrinsicsDim - kSizeEffectOffset>().setConstant(
      options.size_effect_prior_sigma_m);
  const std::unique_ptr<ceres::LossFunction> loss = MakeLoss(options);

  Blocks b;
  std::unique_ptr<ceres::Problem> problem;
  std::vector<std::pair<ceres::ResidualBlockId, size_t>> corner_ids;  // (block, frame)
  std::vector<ceres::ResidualBlockId> imu_ids;
  double solve_s = 0;
  for (int solve = 0; solve < options.max_solves; ++solve) {
    if (solve > 0) {
      std::vector<int64_t> new_t(frames.size());
      for (size_t k = 0; k < frames.size(); ++k) new_t[k] = frames[k].t_cam_ns + SecondsToNs(td_s);
      const Eigen::Vector3d g_B = q_B_G * Eigen::Vector3d(0, 0, -options.gravity_mps2);
      nodes = MoveNodes(data.imu, noise, intrinsics, interp, nodes, node_t, new_t, g_B);
      node_t = new_t;
    }
    const double td_lin_s = td_s;
    b = ToBlocks(nodes, q_C_I, p_C_I, td_s, q_B_G, intrinsics);
    ceres::Problem::Options po;
    po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    problem = std::make_unique<ceres::Problem>(po);
    for (size_t k = 0; k < nodes.size(); ++k) {
      problem->AddParameterBlock(b.pose[k].data(), 7, &pose_manifold);
      problem->AddParameterBlock(b.speed[k].data(), 9);
    }
    problem->AddParameterBlock(b.extrinsics.data(), 7, &pose_manifold);
    problem->AddParameterBlock(b.td.data(), 1);
    problem->AddParameterBlock(b.gravity.data(), 4, &gravity_manifold);
    if (!options.estimate_extrinsics) problem->SetParameterBlockConstant(b.extrinsics.data());
    if (!options.estimate_td) problem->SetParameterBlockConstant(b.td.data());
    problem->AddParameterBlock(b.intrinsics.data(), kImuIntrinsicsDim,
                               options.imu_model == BatchImuModel::kScaleMisalignment
                                   ? &no_size_effect
                                   : nullptr);
    if (estimate_intrinsics) {
      problem->AddResidualBlock(new calib::IntrinsicsPriorCost(prior_sigma), nullptr,
                                b.intrinsics.data());
    } else {
      problem->SetParameterBlockConstant(b.intrinsics.data());
    }

    corner_ids.clear();
    imu_ids.clear();
    for (size_t k = 0; k < frames.size(); ++k) {
      const Eigen::Vector3d w_m = calib::InterpolateImu(data.imu, node_t[k]).w_I_rad_s;
      for (size_t i = 0; i < frames[k].p_B.size(); ++i) {
        calib::CornerMeasurement m;
        m.p_B = frames[k].p_B[i];
        m.uv_px = frames[k].uv_px[i];
        m.w_m_rad_s = w_m;
        m.td_lin_s = td_lin_s;
        auto* cost = new calib::CornerCost(&camera, m, options.corner_sigma_px);
        corner_ids.emplace_back(
            problem->AddResidualBlock(cost, loss.get(), b.pose[k].data(), b.speed[k].data(),
                                      b.extrinsics.data(), b.td.data()),
            k);
      }
    }
    for (size_t k = 0; k + 1 < frames.size(); ++k) {
      calib::Preintegrated pre = calib::Preintegrate(data.imu, node_t[k], node_t[k + 1],
                                                     nodes[k].bg_rad_s, nodes[k].ba_mps2, noise,
                                                     intrinsics, interp);
      const double dt = pre.dt_s;
      imu_ids.push_back(problem->AddResidualBlock(
          new calib::ImuCost(std::move(pre), options.gravity_mps2), nullptr, b.pose[k].data(),
          b.speed[k].data(), b.pose[k + 1].data(), b.speed[k + 1].data(), b.gravity.data(),
          b.intrinsics.data()));
      problem->AddResidualBlock(
          new calib::BiasWalkCost(dt, noise.gyro_random_walk, noise.accel_random_walk), nullptr,
          b.speed[k].data(), b.speed[k + 1].data());
    }
    if (solve == 0) {
      result.reprojection_seed =
          calib::CornerStats(*problem, corner_ids, options.corner_sigma_px,
                             options.outlier_report_sigmas);
    }

    const std::string line = calib::RunSolve(problem.get(), options, solve, b.td.data(), td_lin_s,
                                             &result, &solve_s);

    for (size_t k = 0; k < nodes.size(); ++k) {
      nodes[k] = calib::NodeFromBlocks(b.pose[k].data(), b.speed[k].data());
    }
    q_C_I = Eigen::Map<const Eigen::Quaterniond>(b.extrinsics.data()).normalized();
    p_C_I = Eigen::Map<const Eigen::Vector3d>(b.extrinsics.data() + 4);
    q_B_G = Eigen::Map<const Eigen::Quaterniond>(b.gravity.data()).normalized();
    intrinsics = Eigen::Map<const ImuIntrinsicsVector>(b.intrinsics.data());
    const double td_new = b.td[0];
    say(line);
    td_s = td_new;
    // Done when td has settled; with intrinsics, re-preintegrate at least once at the new
    // intrinsics (their first-order correction is exact only at the linearisation point).
    const bool intrinsics_settled = !estimate_intrinsics || solve > 0;
    if (std::abs(td_new - td_lin_s) < options.relinearize_td_s && intrinsics_settled) break;
  }
  result.solve_s = solve_s;

  result.calib = seed.calib;
  result.calib.q_C_I = q_C_I;
  result.calib.p_C_I = p_C_I;
  result.calib.td_s = td_s;
  result.g_B = q_B_G * Eigen::Vector3d(0, 0, -options.gravity_mps2);
  result.imu_model = options.imu_model;
  result.imu_intrinsics = intrinsics;
  result.reprojection = calib::CornerStats(*problem, corner_ids, options.corner_sigma_px,
                                           options.outlier_report_sigmas);
  result.imu = calib::WhitenedStats(*problem, imu_ids);
  result.corners_used = static_cast<int64_t>(corner_ids.size());
  result.trajectory.resize(nodes.size());
  for (size_t k = 0; k < nodes.size(); ++k) {
    BatchSeedState& s = result.trajectory[k];
    s.t_ns = node_t[k];
    s.q_B_I = nodes[k].q_B_I;
    s.p_B_I = nodes[k].p_B_I;
    s.v_B_I = nodes[k].v_B_I;
    s.bg_rad_s = nodes[k].bg_rad_s;
    s.ba_mps2 = nodes[k].ba_mps2;
  }

  if (options.compute_covariance) {
    const int n = options.imu_model == BatchImuModel::kScaleMisalignment ? kSizeEffectOffset
                                                                         : kImuIntrinsicsDim;
    calib::ComputeCalibrationCovariance(problem.get(), b.extrinsics.data(), b.td.data(),
                                        estimate_intrinsics ? b.intrinsics.data() : nullptr, n,
                                        options, &result);
    if (!result.covariance_ok) say("covariance: not computed (rank-deficient problem)");
  }
  result.wall_s = Seconds(t_start, std::chrono::steady_clock::now());
  return result;
}

}  // namespace tdvio

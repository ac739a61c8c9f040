#include "calib/batch_spline.h"

#include <array>
#include <chrono>
#include <cmath>
#include <memory>
#include <sstream>

#include <ceres/ceres.h>

#include "tdvio/core/error.h"
#include "tdvio/core/time.h"
#include "calib/batch_ceres_terms.h"
#include "calib/batch_common.h"
#include "calib/batch_residual_stats.h"
#include "calib/batch_spline_terms.h"
#include "calib/spline_motion.h"

namespace tdvio {
namespace calib {

namespace {

double Since(std::chrono::steady_clock::time_point a) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count();
}

// The variables of one solve, in the blocks' ambient layouts (batch_spline_terms.h).
struct SplineBlocks {
  std::vector<std::array<double, 7>> pose;
  std::vector<std::array<double, 6>> bias;
  std::array<double, 7> extrinsics{};
  std::array<double, 1> td{};
  std::array<double, 4> gravity{};
};

// The pose spline's control points at the seed nodes interpolated at the times they are
// centred on (docs/math/batch_calibration.md, "Seeding the spline"); quaternions kept in one
// hemisphere so that neighbours' Log is the short way.
void SeedPoseKnots(const std::vector<NodeState>& nodes, const std::vector<int64_t>& node_t_ns,
                   const PoseSpline& shape, int count, SplineBlocks* b) {
  std::vector<BatchSeedState> trajectory(nodes.size());
  for (size_t k = 0; k < nodes.size(); ++k) {
    trajectory[k].t_ns = node_t_ns[k];
    trajectory[k].q_B_I = nodes[k].q_B_I;
    trajectory[k].p_B_I = nodes[k].p_B_I;
  }
  b->pose.resize(static_cast<size_t>(count));
  Eigen::Quaterniond previous = nodes.front().q_B_I;
  for (int j = 0; j < count; ++j) {
    const NodeState x =
        InterpolateSeed(trajectory, shape.epoch_ns + SecondsToNs(shape.ControlTime(j)));
    Eigen::Quaterniond q = x.q_B_I.normalized();
    if (q.coeffs().dot(previous.coeffs()) < 0) q.coeffs() = -q.coeffs();
    previous = q;
    Eigen::Map<Eigen::Quaterniond>(b->pose[j].data()) = q;
    Eigen::Map<Eigen::Vector3d>(b->pose[j].data() + 4) = x.p_B_I;
  }
}

// The discrete white-noise sigma of one sample: density / sqrt(sample period) (Kalibr's).
double SamplePeriod(const ImuNoise& noise, const std::vector<ImuSample>& imu) {
  if (noise.rate_hz > 0) return 1.0 / noise.rate_hz;
  return DtSeconds(imu.back().t_ns, imu.front().t_ns) / static_cast<double>(imu.size() - 1);
}

template <int K>
BatchCalibrationResult Solve(const Dataset& data, const ImuNoise& noise, const BatchSeed& seed,
                             const BatchCalibrationOptions& options,
                             const BatchProgress& progress) {
  const auto t_start = std::chrono::steady_clock::now();
  auto say = [&](const std::string& s) { if (progress) progress(s); };
  const CameraModel camera(seed.calib.intrinsics);
  BatchCalibrationResult result;
  const BatchStart start = StartBatch(data, camera, seed, options, progress, &result);
  const std::vector<BoardFrame>& frames = start.frames;

  // The splines span the frames' capture times with a pad for td to move, inside the IMU.
  const int64_t pad_ns = SecondsToNs(0.1);
  const int64_t epoch_ns = std::max(data.imu.front().t_ns, start.node_t_ns.front() - pad_ns);
  const int64_t end_ns = std::min(data.imu.back().t_ns, start.node_t_ns.back() + pad_ns);
  const double span_s = DtSeconds(end_ns, epoch_ns);
  PoseSpline shape;
  shape.order = K;
  shape.epoch_ns = epoch_ns;
  shape.dt_s = 1.0 / options.spline_knots_per_s;
  const int segments = std::max(1, static_cast<int>(std::ceil(span_s / shape.dt_s)));
  const double bias_dt_s = 1.0 / options.spline_bias_knots_per_s;
  const int bias_segments = std::max(1, static_cast<int>(std::ceil(segments * shape.dt_s / bias_dt_s)));
  const Eigen::MatrixXd Mc = CumulativeBlendingMatrix(K);
  const Eigen::MatrixXd M = SplineBlendingMatrix(K);

  SplineBlocks b;
  SeedPoseKnots(start.nodes, start.node_t_ns, shape, segments + K - 1, &b);
  b.bias.assign(static_cast<size_t>(bias_segments + K - 1), std::array<double, 6>{});
  double td_s = seed.calib.td_s;
  Eigen::Map<Eigen::Quaterniond>(b.extrinsics.data()) = seed.calib.q_C_I.normalized();
  Eigen::Map<Eigen::Vector3d>(b.extrinsics.data() + 4) = seed.calib.p_C_I;
  Eigen::Map<Eigen::Quaterniond>(b.gravity.data()) = start.q_B_G;
  {
    std::ostringstream os;
    os << "spline: order " << K << ", " << b.pose.size() << " pose knots ("
       << options.spline_knots_per_s << "/s), " << b.bias.size() << " bias knots ("
       << options.spline_bias_knots_per_s << "/s) over " << span_s << " s";
    say(os.str());
  }

  const double period_s = SamplePeriod(noise, data.imu);
  const double gyro_sigma = noise.gyro_noise_density / std::sqrt(period_s);
  const double accel_sigma = noise.accel_noise_density / std::sqrt(period_s);
  PoseManifold pose_manifold;
  GravityManifold gravity_manifold;
  const std::unique_ptr<ceres::LossFunction> loss = MakeLoss(options);
  std::unique_ptr<ceres::Problem> problem;
  std::vector<std::unique_ptr<SplineFramePose<K>>> frame_poses;  // outlive the problem's costs
  std::vector<std::pair<ceres::ResidualBlockId, size_t>> corner_ids;
  std::vector<ceres::ResidualBlockId> imu_ids;
  double solve_s = 0;
  for (int solve = 0; solve < options.max_solves; ++solve) {
    const double td_lin_s = td_s;
    ceres::Problem::Options po;
    po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    problem.reset();
    frame_poses.clear();
    problem = std::make_unique<ceres::Problem>(po);
    for (auto& x : b.pose) problem->AddParameterBlock(x.data(), 7, &pose_manifold);
    for (auto& x : b.bias) problem->AddParameterBlock(x.data(), 6);
    problem->AddParameterBlock(b.extrinsics.data(), 7, &pose_manifold);
    problem->AddParameterBlock(b.td.data(), 1);
    problem->AddParameterBlock(b.gravity.data(), 4, &gravity_manifold);
    b.td[0] = td_s;
    if (!options.estimate_extrinsics) problem->SetParameterBlockConstant(b.extrinsics.data());
    if (!options.estimate_td) problem->SetParameterBlockConstant(b.td.data());

    corner_ids.clear();
    imu_ids.clear();
    std::vector<double*> blocks;
    for (size_t k = 0; k < frames.size(); ++k) {
      const SplinePlace place =
          PlaceOnSpline(DtSeconds(frames[k].t_cam_ns, epoch_ns) + td_lin_s, shape.dt_s, segments);
      frame_poses.push_back(std::make_unique<SplineFramePose<K>>(
          &Mc, SplineAt{place.segment, place.u, shape.dt_s}, td_lin_s));
      blocks.clear();
      for (int j = 0; j < K; ++j) blocks.push_back(b.pose[place.segment + j].data());
      blocks.push_back(b.extrinsics.data());
      blocks.push_back(b.td.data());
      for (size_t i = 0; i < frames[k].p_B.size(); ++i) {
        auto* cost = new SplineCornerCost<K>(&camera, frame_poses.back().get(), frames[k].p_B[i],
                                             frames[k].uv_px[i], options.corner_sigma_px);
        corner_ids.emplace_back(problem->AddResidualBlock(cost, loss.get(), blocks), k);
      }
    }
    for (const ImuSample& s : data.imu) {
      if (s.t_ns < epoch_ns) continue;
      const double t = DtSeconds(s.t_ns, epoch_ns);
      if (t >= segments * shape.dt_s) break;
      const SplinePlace pose_place = PlaceOnSpline(t, shape.dt_s, segments);
      const SplinePlace bias_place = PlaceOnSpline(t, bias_dt_s, bias_segments);
      blocks.clear();
      for (int j = 0; j < K; ++j) blocks.push_back(b.pose[pose_place.segment + j].data());
      for (int j = 0; j < K; ++j) blocks.push_back(b.bias[bias_place.segment + j].data());
      blocks.push_back(b.gravity.data());
      auto* cost = new SplineImuCost<K>(s.w_I_rad_s, s.a_I_mps2, gyro_sigma, accel_sigma,
                                        options.gravity_mps2, &Mc,
                                        SplineAt{pose_place.segment, pose_place.u, shape.dt_s}, M,
                                        bias_place.u);
      imu_ids.push_back(problem->AddResidualBlock(cost, nullptr, blocks));
    }
    for (int s = 0; s < bias_segments; ++s) {
      blocks.clear();
      for (int j = 0; j < K; ++j) blocks.push_back(b.bias[s + j].data());
      problem->AddResidualBlock(
          new SplineBiasWalkCost(K, bias_dt_s, noise.gyro_random_walk, noise.accel_random_walk),
          nullptr, blocks);
    }
    if (solve == 0) {
      result.reprojection_seed =
          CornerStats(*problem, corner_ids, options.corner_sigma_px, options.outlier_report_sigmas);
    }

    const std::string line = RunSolve(problem.get(), options, solve, b.td.data(), td_lin_s,
                                             &result, &solve_s);
    td_s = b.td[0];
    say(line);
    // The corners' segments were placed at td_lin: done when td has settled.
    if (std::abs(td_s - td_lin_s) < options.relinearize_td_s) break;
  }
  result.solve_s = solve_s;

  result.calib = seed.calib;
  result.calib.q_C_I = Eigen::Map<const Eigen::Quaterniond>(b.extrinsics.data()).normalized();
  result.calib.p_C_I = Eigen::Map<const Eigen::Vector3d>(b.extrinsics.data() + 4);
  result.calib.td_s = td_s;
  result.g_B = GravityInBoard(b.gravity.data(), options.gravity_mps2);
  result.imu_model = options.imu_model;
  result.imu_samples = options.imu_samples;
  result.motion = BatchMotionModel::kSpline;
  result.spline_order = K;
  result.spline_knots_per_s = options.spline_knots_per_s;
  result.spline_bias_knots_per_s = options.spline_bias_knots_per_s;
  result.spline_pose_knots = static_cast<int64_t>(b.pose.size());
  result.spline_bias_knots = static_cast<int64_t>(b.bias.size());
  result.reprojection =
      CornerStats(*problem, corner_ids, options.corner_sigma_px, options.outlier_report_sigmas);
  result.imu = WhitenedStats(*problem, imu_ids);
  result.corners_used = static_cast<int64_t>(corner_ids.size());

  PoseSpline pose = shape;
  for (const auto& x : b.pose) {
    pose.q.push_back(Eigen::Map<const Eigen::Quaterniond>(x.data()).normalized());
    pose.p.push_back(Eigen::Map<const Eigen::Vector3d>(x.data() + 4));
  }
  BiasSpline bias;
  bias.order = K;
  bias.epoch_ns = epoch_ns;
  bias.dt_s = bias_dt_s;
  for (const auto& x : b.bias) bias.c.push_back(Eigen::Map<const Eigen::Matrix<double, 6, 1>>(x.data()));
  for (const BoardFrame& f : frames) {
    BatchSeedState s;
    s.t_ns = f.t_cam_ns + SecondsToNs(td_s);
    const SplineState<double> x = pose.Evaluate(s.t_ns);
    s.q_B_I = x.q_B_I.normalized();
    s.p_B_I = x.p_B_I;
    s.v_B_I = x.v_B_I;
    const Eigen::Matrix<double, 6, 1> bb = bias.Evaluate(s.t_ns);
    s.bg_rad_s = bb.head<3>();
    s.ba_mps2 = bb.tail<3>();
    result.trajectory.push_back(s);
  }

  if (options.compute_covariance) {
    ComputeCalibrationCovariance(problem.get(), b.extrinsics.data(), b.td.data(), nullptr, 0,
                                 options, &result);
    if (!result.covariance_ok) say("covariance: not computed (rank-deficient problem)");
  }
  result.wall_s = Since(t_start);
  return result;
}

}  // namespace

BatchCalibrationResult CalibrateBatchSpline(const Dataset& data, const ImuNoise& noise,
                                            const BatchSeed& seed,
                                            const BatchCalibrationOptions& options,
                                            const BatchProgress& progress) {
  if (options.spline_order == 4) return Solve<4>(data, noise, seed, options, progress);
  return Solve<6>(data, noise, seed, options, progress);
}

}  // namespace calib
}  // namespace tdvio

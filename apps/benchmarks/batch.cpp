// Batch calibration benchmarks: one corner residual with its Jacobians, one preintegration
// of an inter-frame interval (10 IMU samples; linear readings / the default cubic in 4
// sub-steps), and the whole calibration of the real
// imu_april recording (1,406 frames, 178,088 corners; seeded 5 deg / 5 cm off the published
// calibration, as the demo's initial guess) with each sparse linear solver; the spline
// motion model's pieces (a frame's pose with its Jets over the knots and td, a corner at a
// cached pose, one IMU sample; orders 4 and 6) and its whole calibration of the recording.
// Data: ../shared/data/euroc_imu_april (skipped with a message when absent).
#include <array>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "tdvio/calib/batch_calibration.h"
#include "tdvio/core/constants.h"
#include "tdvio/core/time.h"
#include "tdvio/io/dataset.h"
#include "tdvio/io/kalibr.h"
#include "calib/batch_preintegration.h"
#include "calib/batch_residuals.h"
#include "calib/batch_spline_terms.h"
#include "calib/spline_motion.h"
#include "camera/camera_model.h"
#include "sim/sim_config.h"

namespace {

const std::string kImuApril = std::string(TDVIO_SHARED_DATA_DIR) + "/euroc_imu_april";

void BM_CornerResidualWithJacobians(benchmark::State& state) {
  const tdvio::CameraModel camera(tdvio::sim::CameraSimConfig::EurocIntrinsics());
  tdvio::calib::CornerMeasurement m;
  m.p_B = Eigen::Vector3d(0.2, 0.1, 0.0);
  m.uv_px = Eigen::Vector2d(300, 200);
  m.w_m_rad_s = Eigen::Vector3d(1, -2, 0.5);
  tdvio::calib::NodeState x;
  x.p_B_I = Eigen::Vector3d(0.1, 0.0, -0.8);
  x.v_B_I = Eigen::Vector3d(0.3, 0.1, 0.0);
  const Eigen::Quaterniond q_C_I = Eigen::Quaterniond::Identity();
  const Eigen::Vector3d p_C_I(0.05, 0.0, 0.0);
  Eigen::Vector2d r, J_td;
  Eigen::Matrix<double, 2, 6> J_pose, J_ext;
  Eigen::Matrix<double, 2, 9> J_speed;
  for (auto _ : state) {
    benchmark::DoNotOptimize(tdvio::calib::ReprojectionResidual(
        camera, m, x, q_C_I, p_C_I, 0.001, &r, &J_pose, &J_speed, &J_ext, &J_td));
  }
}
BENCHMARK(BM_CornerResidualWithJacobians);

void BM_PreintegrateFrameInterval(benchmark::State& state) {
  std::vector<tdvio::ImuSample> imu;
  for (int k = 0; k <= 12; ++k) {
    tdvio::ImuSample s;
    s.t_ns = tdvio::SecondsToNs(0.005 * k);
    s.w_I_rad_s = Eigen::Vector3d(std::sin(k), 1.0, 0.5);
    s.a_I_mps2 = Eigen::Vector3d(0.1 * k, -1.0, 9.81);
    imu.push_back(s);
  }
  tdvio::ImuNoise n;
  n.gyro_noise_density = 1.7e-4;
  n.accel_noise_density = 2e-3;
  tdvio::calib::ImuInterpolation interp;  // 0: linear, 1 step; 1: cubic, 4 sub-steps (default)
  if (state.range(0) == 1) {
    interp.cubic = true;
    interp.substeps = 4;
  }
  for (auto _ : state) {
    benchmark::DoNotOptimize(tdvio::calib::Preintegrate(
        imu, 2500000, 52500000, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), n,
        tdvio::ImuIntrinsicsVector::Zero(), interp));
  }
}
BENCHMARK(BM_PreintegrateFrameInterval)->Arg(0)->Arg(1);

// K knots of a spline turning at ~1 rad/s and moving, as blocks [q (x y z w), p].
template <int K>
std::vector<std::array<double, 7>> SplineKnots() {
  std::vector<std::array<double, 7>> knots(K);
  for (int j = 0; j < K; ++j) {
    const Eigen::Quaterniond q(Eigen::AngleAxisd(0.01 * j, Eigen::Vector3d(0.3, 1, 0.2).normalized()));
    knots[j] = {q.x(), q.y(), q.z(), q.w(), 0.1 + 0.003 * j, 0.0, -0.8 + 0.001 * j * j};
  }
  return knots;
}

template <int K>
void BM_SplineFramePoseWithJets(benchmark::State& state) {
  const Eigen::MatrixXd Mc = tdvio::calib::CumulativeBlendingMatrix(K);
  std::vector<std::array<double, 7>> knots = SplineKnots<K>();
  double td = 0.001;
  std::array<double, 7> ext{};
  std::vector<const double*> p;
  for (auto& k : knots) p.push_back(k.data());
  p.push_back(ext.data());
  p.push_back(&td);
  Eigen::Quaterniond q;
  Eigen::Vector3d pos;
  typename tdvio::calib::SplineFramePose<K>::Jacobian D;
  for (auto _ : state) {
    // A new frame each time: no cached evaluation.
    const tdvio::calib::SplineFramePose<K> pose(&Mc, {0, 0.4, 0.01}, 0.0);
    pose.Evaluate(p.data(), &q, &pos, &D);
    benchmark::DoNotOptimize(D.data());
  }
}
BENCHMARK_TEMPLATE(BM_SplineFramePoseWithJets, 4);
BENCHMARK_TEMPLATE(BM_SplineFramePoseWithJets, 6);

template <int K>
void BM_SplineCornerAtCachedPose(benchmark::State& state) {
  const tdvio::CameraModel camera(tdvio::sim::CameraSimConfig::EurocIntrinsics());
  const Eigen::MatrixXd Mc = tdvio::calib::CumulativeBlendingMatrix(K);
  std::vector<std::array<double, 7>> knots = SplineKnots<K>();
  double td = 0.001;
  std::array<double, 7> ext{0, 0, 0, 1, 0.05, 0, 0};
  std::vector<const double*> p;
  for (auto& k : knots) p.push_back(k.data());
  p.push_back(ext.data());
  p.push_back(&td);
  const tdvio::calib::SplineFramePose<K> pose(&Mc, {0, 0.4, 0.01}, 0.0);
  const tdvio::calib::SplineCornerCost<K> cost(&camera, &pose, Eigen::Vector3d(0.2, 0.1, 0.0),
                                              Eigen::Vector2d(300, 200), 1.0);
  std::vector<std::vector<double>> J(K + 2);
  std::vector<double*> jp;
  for (int b = 0; b < K + 2; ++b) {
    J[b].resize(2 * (b == K + 1 ? 1 : 7));
    jp.push_back(J[b].data());
  }
  double r[2];
  for (auto _ : state) benchmark::DoNotOptimize(cost.Evaluate(p.data(), r, jp.data()));
}
BENCHMARK_TEMPLATE(BM_SplineCornerAtCachedPose, 4);
BENCHMARK_TEMPLATE(BM_SplineCornerAtCachedPose, 6);

template <int K>
void BM_SplineImuSampleWithJacobians(benchmark::State& state) {
  const Eigen::MatrixXd Mc = tdvio::calib::CumulativeBlendingMatrix(K);
  const Eigen::MatrixXd M = tdvio::calib::SplineBlendingMatrix(K);
  std::vector<std::array<double, 7>> knots = SplineKnots<K>();
  std::vector<std::array<double, 6>> bias(K, std::array<double, 6>{});
  std::array<double, 4> gravity{0, 0, 0, 1};
  std::vector<const double*> p;
  for (auto& k : knots) p.push_back(k.data());
  for (auto& b : bias) p.push_back(b.data());
  p.push_back(gravity.data());
  const tdvio::calib::SplineImuCost<K> cost(Eigen::Vector3d(0.1, 1.0, 0.2),
                                           Eigen::Vector3d(0.1, -0.2, 9.8), 2.4e-3, 2.8e-2, 9.81,
                                           &Mc, {0, 0.4, 0.01}, M, 0.3);
  std::vector<std::vector<double>> J;
  std::vector<double*> jp;
  for (int b = 0; b < 2 * K + 1; ++b) J.emplace_back(6 * (b < K ? 7 : b < 2 * K ? 6 : 4));
  for (auto& j : J) jp.push_back(j.data());
  double r[6];
  for (auto _ : state) benchmark::DoNotOptimize(cost.Evaluate(p.data(), r, jp.data()));
}
BENCHMARK_TEMPLATE(BM_SplineImuSampleWithJacobians, 4);
BENCHMARK_TEMPLATE(BM_SplineImuSampleWithJacobians, 6);

void BM_CalibrateImuApril(benchmark::State& state) {
  if (!std::filesystem::exists(kImuApril)) {
    state.SkipWithError("../shared/data/euroc_imu_april absent");
    return;
  }
  const tdvio::Dataset data = tdvio::ReadDataset(kImuApril);
  const tdvio::ImuNoise noise = tdvio::LoadKalibrImu(kImuApril + "/imu.yaml");
  // The demo's kind of guess: the published calibration rotated by 5 deg and moved by 5 cm.
  tdvio::CameraImuCalibration guess =
      tdvio::LoadKalibrCamchain(kImuApril + "/reference-camchain-imucam.yaml");
  guess.q_C_I = (Eigen::Quaterniond(Eigen::AngleAxisd(5.0 * tdvio::kDegToRad,
                                                      Eigen::Vector3d(1, -1, 1).normalized())) *
                 guess.q_C_I).normalized();
  guess.p_C_I += Eigen::Vector3d(0.03, -0.03, 0.025);
  const tdvio::BatchSeed seed = tdvio::BatchSeedFromCamchain(guess);
  tdvio::BatchCalibrationOptions o;
  o.linear_solver = static_cast<tdvio::BatchLinearSolver>(state.range(0));
  o.compute_covariance = state.range(1) != 0;
  // Third argument: 0 discrete; 4 or 6: the spline of that order at 100 knots/s.
  if (state.range(2) != 0) {
    o.motion = tdvio::BatchMotionModel::kSpline;
    o.spline_order = static_cast<int>(state.range(2));
  }
  for (auto _ : state) {
    const tdvio::BatchCalibrationResult r = tdvio::CalibrateBatch(data, noise, seed, o);
    state.counters["solve_s"] = r.solve_s;
    state.counters["iterations"] = r.iterations;
  }
  state.SetLabel(std::string(tdvio::ChoiceName(tdvio::kBatchLinearSolverChoices, o.linear_solver)) +
                 (o.compute_covariance ? " + covariance" : "") +
                 (state.range(2) != 0 ? ", spline order " + std::to_string(state.range(2)) : ""));
}
BENCHMARK(BM_CalibrateImuApril)
    ->Args({0, 0, 0})
    ->Args({1, 0, 0})
    ->Args({0, 1, 0})
    ->Args({0, 0, 4})
    ->Args({0, 0, 6})
    ->Unit(benchmark::kSecond)
    ->Iterations(1);

}  // namespace

BENCHMARK_MAIN();

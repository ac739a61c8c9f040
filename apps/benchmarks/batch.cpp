// Batch calibration benchmarks: one corner residual with its Jacobians, one preintegration
// of an inter-frame interval (10 IMU samples; linear readings / the default cubic in 4
// sub-steps), and the whole calibration of the real
// imu_april recording (1,406 frames, 178,088 corners; seeded 5 deg / 5 cm off the published
// calibration, as the demo's initial guess) with each sparse linear solver.
// Data: ../shared/data/euroc_imu_april (skipped with a message when absent).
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
  for (auto _ : state) {
    const tdvio::BatchCalibrationResult r = tdvio::CalibrateBatch(data, noise, seed, o);
    state.counters["solve_s"] = r.solve_s;
    state.counters["iterations"] = r.iterations;
  }
  state.SetLabel(std::string(tdvio::ChoiceName(tdvio::kBatchLinearSolverChoices, o.linear_solver)) +
                 (o.compute_covariance ? " + covariance" : ""));
}
BENCHMARK(BM_CalibrateImuApril)
    ->Args({0, 0})
    ->Args({1, 0})
    ->Args({0, 1})
    ->Unit(benchmark::kSecond)
    ->Iterations(1);

}  // namespace

BENCHMARK_MAIN();

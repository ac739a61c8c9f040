// Filter core benchmarks: one IMU propagation step (state, Phi, Qd), one camera interval of
// Propagator::Propagate (10 steps + covariance), and one map update
// (linearise + gate + Joseph EKF update) with 6 and with 140 landmarks (lm-map has 6 per
// image; the EuRoC AprilGrid has ~140 corners per frame), with and without QR compression.
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>

#include "camera/camera_model.h"
#include "math/so3.h"
#include "propagation/imu_integrator.h"
#include "propagation/propagator.h"
#include "sim/sim_config.h"
#include "state/state_helper.h"
#include "update/map_updater.h"

namespace {

using namespace tdvio;

ImuNoise Noise() {
  ImuNoise n;
  n.gyro_noise_density = 1.7e-4;
  n.gyro_random_walk = 2e-5;
  n.accel_noise_density = 2e-3;
  n.accel_random_walk = 3e-3;
  n.rate_hz = 200;
  return n;
}

void BM_PropagateImuStep(benchmark::State& bs) {
  ImuStateValue x;
  x.q_G_I = so3::ExpQuat(Eigen::Vector3d(0.1, 0.2, 0.3));
  x.v_G_I = Eigen::Vector3d(1, 0, 0);
  ImuSample s0{0, Eigen::Vector3d(0.1, -0.2, 0.3), Eigen::Vector3d(0.1, 0.2, 9.8)};
  ImuSample s1{5000000, Eigen::Vector3d(0.12, -0.25, 0.31), Eigen::Vector3d(0.2, 0.1, 9.7)};
  const ImuNoise n = Noise();
  const Eigen::Vector3d g(0, 0, -9.81);
  ImuStateValue x1;
  Matrix15d Phi, Qd;
  for (auto _ : bs) {
    PropagateImuStep(x, s0, s1, n, g, &x1, &Phi, &Qd);
    benchmark::DoNotOptimize(x1);
    benchmark::DoNotOptimize(Phi);
    benchmark::DoNotOptimize(Qd);
  }
}
BENCHMARK(BM_PropagateImuStep);

// Propagator::Propagate over one camera interval (50 ms of 200 Hz IMU: 10 steps, composed Phi
// and Qd, covariance of a 15 + 6 + 1 + 6 x 11 clone state); arg 1 = FEJ on.
void BM_PropagateFrameInterval(benchmark::State& bs) {
  const ImuNoise n = Noise();
  ImuBuffer buffer;
  for (int i = 0; i <= 400; ++i) {
    const double t = 0.005 * i;
    buffer.Add({static_cast<int64_t>(5000000) * i, Eigen::Vector3d(0.1 * std::sin(t), -0.2, 0.3 * std::cos(t)),
                Eigen::Vector3d(0.1 * std::cos(2 * t), 0.2, 9.8)});
  }
  PropagatorOptions po;
  po.use_fej = bs.range(0) != 0;
  const Propagator prop(po, n);
  ImuStateValue x;
  x.q_G_I = so3::ExpQuat(Eigen::Vector3d(0.1, 0.2, 0.3));
  x.v_G_I = Eigen::Vector3d(1, 0, 0);
  State st(x, Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero(), 0.0, 0);
  StateHelper::AddToCovariance(&st, &st.imu(), Eigen::MatrixXd::Identity(15, 15) * 1e-3);
  StateHelper::AddToCovariance(&st, &st.extrinsics(), Eigen::MatrixXd::Identity(6, 6) * 1e-4);
  StateHelper::AddToCovariance(&st, &st.td(), Eigen::MatrixXd::Identity(1, 1) * 1e-4);
  for (int k = 0; k < 11; ++k) StateHelper::AugmentClone(&st, k, Eigen::Vector3d(0.1, 0.2, 0.3));
  int64_t t = 0;
  for (auto _ : bs) {
    if (t + 50000000 > buffer.newest_t_ns()) {
      bs.PauseTiming();
      st.imu().set_value(x);
      StateHelper::Propagate(&st, {}, Eigen::MatrixXd(0, 0), Eigen::MatrixXd(0, 0), 0);
      t = 0;
      bs.ResumeTiming();
    }
    t += 50000000;
    benchmark::DoNotOptimize(prop.Propagate(buffer, t, &st));
  }
}
BENCHMARK(BM_PropagateFrameInterval)->Arg(0)->Arg(1);

void BM_MapUpdate(benchmark::State& bs) {
  const int n_landmarks = static_cast<int>(bs.range(0));
  const CameraIntrinsics intr = sim::CameraSimConfig::EurocIntrinsics();
  const CameraModel cam(intr);
  ImuStateValue x;
  x.q_G_I = so3::ExpQuat(Eigen::Vector3d(0.2, -0.4, 0.9));
  x.p_G_I = Eigen::Vector3d(0.5, -1.0, 1.2);
  x.v_G_I = Eigen::Vector3d(0.8, -0.3, 0.2);
  const Eigen::Quaterniond q_C_I = so3::ExpQuat(Eigen::Vector3d(1.5, 0.1, -0.2));
  const Eigen::Vector3d p_C_I(0.05, -0.03, 0.1);
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Landmark> lms;
  CameraFrame frame;
  for (int i = 0; i < n_landmarks; ++i) {
    const Eigen::Vector3d p_C(-1.5 + 3 * u(rng), -1.0 + 2 * u(rng), 3 + 5 * u(rng));
    const Eigen::Vector3d p_G = x.q_G_I * (q_C_I.conjugate() * (p_C - p_C_I)) + x.p_G_I;
    lms.push_back({i, p_G});
    Eigen::Vector2d z;
    cam.Project(p_C, &z);
    frame.features.push_back({i, z + Eigen::Vector2d(0.5 * (u(rng) - 0.5), 0.5 * (u(rng) - 0.5))});
  }
  MapUpdater up(MapUpdaterOptions(), intr);
  up.SetLandmarks(lms, LandmarkFrame::kWorld);
  const Eigen::Vector3d w(0.5, -1.2, 2.0);
  for (auto _ : bs) {
    bs.PauseTiming();
    State st(x, q_C_I, p_C_I, 0.01, 0);
    StateHelper::AddToCovariance(&st, &st.imu(), 1e-4 * Eigen::MatrixXd::Identity(15, 15));
    StateHelper::AddToCovariance(&st, &st.extrinsics(), 1e-4 * Eigen::MatrixXd::Identity(6, 6));
    StateHelper::AddToCovariance(&st, &st.td(), 1e-4 * Eigen::MatrixXd::Identity(1, 1));
    bs.ResumeTiming();
    MapLinearization lin = up.Linearize(&st, frame, w);
    if (bs.range(1) != 0) up.Compress(&lin);
    StateHelper::EkfUpdate(&st, lin.vars, lin.H, lin.r, lin.R);
    benchmark::DoNotOptimize(st.covariance().data());
  }
  bs.SetLabel(std::to_string(n_landmarks) + " landmarks" +
              (bs.range(1) != 0 ? ", QR-compressed" : ", uncompressed"));
}
BENCHMARK(BM_MapUpdate)
    ->Args({6, 1})
    ->Args({140, 1})
    ->Args({140, 0})
    ->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();

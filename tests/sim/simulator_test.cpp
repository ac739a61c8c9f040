// The simulator as an oracle: noiseless IMU integrates back to the ground truth, noiseless
// observations are the projections at t_cam + td, the td sign, determinism, noise levels.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <map>

#include "tdvio/core/error.h"
#include "camera/camera_model.h"
#include "math/so3.h"
#include "sim/imu_sim.h"
#include "sim/landmark_layout.h"
#include "sim/scenarios.h"
#include "sim/simulator.h"

namespace tdvio {
namespace sim {
namespace {

// ---- a reference integrator written for this test -----------------------------------
// RK4 on (q_G_I, p, v) with the IMU signal interpolated by Catmull-Rom cubics between
// samples (O(dt^4)), so that the integration error is far below the tolerances.
struct NavState {
  Eigen::Quaterniond q;
  Eigen::Vector3d p, v;
};

Eigen::Matrix<double, 6, 1> Signal(const std::vector<ImuSample>& imu, size_t k, double u,
                                   const Eigen::Vector3d& bg, const Eigen::Vector3d& ba) {
  const long n = static_cast<long>(imu.size());
  auto sample = [&](long i) {
    Eigen::Matrix<double, 6, 1> s;
    s << imu[i].w_I_rad_s - bg, imu[i].a_I_mps2 - ba;
    return s;
  };
  // Beyond the ends: quadratic extrapolation (clamping would cost O(dt^2) at the ends).
  auto at = [&](long i) -> Eigen::Matrix<double, 6, 1> {
    if (i < 0) return 3.0 * sample(0) - 3.0 * sample(1) + sample(2);
    if (i >= n) return 3.0 * sample(n - 1) - 3.0 * sample(n - 2) + sample(n - 3);
    return sample(i);
  };
  const long i = static_cast<long>(k);
  const auto p0 = at(i - 1), p1 = at(i), p2 = at(i + 1), p3 = at(i + 2);
  const double u2 = u * u, u3 = u2 * u;
  return 0.5 * ((2.0 * p1) + (-p0 + p2) * u + (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) * u2 +
                (-p0 + 3.0 * p1 - 3.0 * p2 + p3) * u3);
}

struct Deriv {
  Eigen::Vector4d dq;
  Eigen::Vector3d dp, dv;
};

Deriv F(const Eigen::Vector4d& q_wxyz, const Eigen::Vector3d& v,
        const Eigen::Matrix<double, 6, 1>& s, double g) {
  const Eigen::Quaterniond q(q_wxyz(0), q_wxyz(1), q_wxyz(2), q_wxyz(3));
  const Eigen::Quaterniond w(0.0, s(0), s(1), s(2));
  const Eigen::Quaterniond dq = q * w;
  Deriv d;
  d.dq = 0.5 * Eigen::Vector4d(dq.w(), dq.x(), dq.y(), dq.z());
  d.dp = v;
  d.dv = q.normalized() * s.tail<3>() + Eigen::Vector3d(0, 0, -g);
  return d;
}

// Integrates over all samples; returns the max position [m] and rotation [rad] errors.
std::pair<double, double> IntegrateAndCompare(const SimulatedRun& run) {
  const auto& imu = run.dataset.imu;
  const auto& gt = run.dataset.groundtruth;
  const double g = run.truth.gravity_mps2;
  const Eigen::Vector3d bg = run.truth.bg0_rad_s, ba = run.truth.ba0_mps2;
  Eigen::Vector4d q(gt[0].q_G_I.w(), gt[0].q_G_I.x(), gt[0].q_G_I.y(), gt[0].q_G_I.z());
  Eigen::Vector3d p = gt[0].p_G_I, v = gt[0].v_G_I;
  double max_p = 0, max_r = 0;
  for (size_t k = 0; k + 1 < imu.size(); ++k) {
    const double dt = 1e-9 * static_cast<double>(imu[k + 1].t_ns - imu[k].t_ns);
    const auto s0 = Signal(imu, k, 0.0, bg, ba), sh = Signal(imu, k, 0.5, bg, ba),
               s1 = Signal(imu, k, 1.0, bg, ba);
    const Deriv k1 = F(q, v, s0, g);
    const Deriv k2 = F(q + 0.5 * dt * k1.dq, v + 0.5 * dt * k1.dv, sh, g);
    const Deriv k3 = F(q + 0.5 * dt * k2.dq, v + 0.5 * dt * k2.dv, sh, g);
    const Deriv k4 = F(q + dt * k3.dq, v + dt * k3.dv, s1, g);
    q += dt / 6.0 * (k1.dq + 2 * k2.dq + 2 * k3.dq + k4.dq);
    p += dt / 6.0 * (k1.dp + 2 * k2.dp + 2 * k3.dp + k4.dp);
    v += dt / 6.0 * (k1.dv + 2 * k2.dv + 2 * k3.dv + k4.dv);
    q.normalize();
    const Eigen::Quaterniond qe(q(0), q(1), q(2), q(3));
    max_p = std::max(max_p, (p - gt[k + 1].p_G_I).norm());
    max_r = std::max(max_r, so3::LogQuat(gt[k + 1].q_G_I.conjugate() * qe).norm());
  }
  return {max_p, max_r};
}

TEST(SimulatorTest, NoiselessImuIntegratesToGroundTruth) {
  // Decimated output: samples are the exact signal, only the integrator's error remains.
  SimulationConfig c = Noiseless(ScenarioConfig("lm-map"));
  c.imu.average = false;
  const SimulatedRun run = Simulate(c, 3);
  ASSERT_EQ(run.dataset.imu.size(), 10001u);
  const auto [err_p, err_r] = IntegrateAndCompare(run);
  EXPECT_LT(err_p, 5e-4) << "position error over 100 s (measured 1.6e-4)";
  EXPECT_LT(err_r, 1e-7) << "rotation error over 100 s";

  // The same with a wrong gravity fails (the check can fail).
  SimulatedRun wrong = run;
  wrong.truth.gravity_mps2 = 9.80;
  EXPECT_GT(IntegrateAndCompare(wrong).first, 1.0);
}

TEST(SimulatorTest, AveragedImuIsCloseButNotIdentical) {
  const SimulationConfig c = Noiseless(ScenarioConfig("lm-map"));
  ASSERT_TRUE(c.imu.average);
  const SimulatedRun run = Simulate(c, 3);
  const auto [err_p, err_r] = IntegrateAndCompare(run);
  // The 10 ms box filter is a different discretisation: ~0.13 m after 100 s of dead
  // reckoning (measured), which is what an estimator sees from a real averaging IMU.
  EXPECT_LT(err_p, 0.5);
  EXPECT_LT(err_r, 1e-4);
  EXPECT_GT(err_p, 1e-3);
  // Box filter of 10 ms: differs from the point signal by ~ f'' w^2 / 24.
  SimulationConfig d = c;
  d.imu.average = false;
  const SimulatedRun point = Simulate(d, 3);
  double max_diff = 0;
  for (size_t k = 0; k < run.dataset.imu.size(); ++k) {
    max_diff = std::max(max_diff,
                        (run.dataset.imu[k].a_I_mps2 - point.dataset.imu[k].a_I_mps2).norm());
  }
  EXPECT_GT(max_diff, 1e-7);
  EXPECT_LT(max_diff, 1e-2);
}

// Max |observation - projection| over a run, projecting at t = stamp + sign * td.
double MaxReprojectionError(const SimulationConfig& config, const SimulatedRun& run,
                            double sign) {
  const Trajectory traj(config.trajectory);
  const CameraModel camera(run.truth.calib.intrinsics);
  const Eigen::Isometry3d T_I_C = run.truth.calib.T_C_I().inverse();
  std::map<int64_t, Eigen::Vector3d> p_G;
  for (const Landmark& lm : run.dataset.landmarks) p_G[lm.id] = run.truth.T_G_B * lm.p_m;
  double max_err = 0;
  size_t n = 0;
  for (size_t f = 0; f < run.dataset.frames.size(); ++f) {
    const CameraFrame& frame = run.dataset.frames[f];
    const double t_s = 1e-9 * static_cast<double>(frame.t_ns - run.truth.t0_ns) +
                       sign * run.truth.frame_td_s[f];
    const Eigen::Isometry3d T_C_G = (traj.Evaluate(t_s).T_G_I() * T_I_C).inverse();
    for (const FeatureObservation& obs : frame.features) {
      Eigen::Vector2d uv;
      EXPECT_TRUE(p_G.count(obs.feature_id)) << "observed id without a landmark";
      if (!camera.Project(T_C_G * p_G[obs.feature_id], &uv)) {
        max_err = std::max(max_err, 1e9);
        continue;
      }
      max_err = std::max(max_err, (uv - obs.uv_px).norm());
      ++n;
    }
  }
  EXPECT_GT(n, 100u);
  return max_err;
}

TEST(SimulatorTest, NoiselessObservationsAreProjectionsAtStampPlusTd) {
  for (const std::string name : {"lm-map", "lm-room", "ks-board1", "lm-drift"}) {
    SimulationConfig c = Noiseless(ScenarioConfig(name));
    if (name == "lm-drift") c.duration_s = 60.0;
    const SimulatedRun run = Simulate(c, 11);
    EXPECT_LT(MaxReprojectionError(c, run, +1.0), 1e-6) << name;
    // The opposite sign convention (t_imu = t_cam - td) does not fit.
    EXPECT_GT(MaxReprojectionError(c, run, -1.0), 1.0) << name;
  }
}

TEST(SimulatorTest, TdConventionWithInterpolatedGroundTruth) {
  // From the files' point of view only: interpolate the IMU-rate ground truth at
  // stamp + td and at stamp - td; only the first reproduces the observations.
  SimulationConfig c = Noiseless(ScenarioConfig("lm-map"));
  c.time_offset.td0_s = 0.05;
  const SimulatedRun run = Simulate(c, 5);
  const auto& gt = run.dataset.groundtruth;
  const CameraModel camera(run.truth.calib.intrinsics);
  const Eigen::Isometry3d T_I_C = run.truth.calib.T_C_I().inverse();
  std::map<int64_t, Eigen::Vector3d> p_G;
  for (const Landmark& lm : run.dataset.landmarks) p_G[lm.id] = lm.p_m;
  auto error_at = [&](double sign) {
    double sum = 0;
    size_t n = 0;
    for (size_t f = 0; f < run.dataset.frames.size(); ++f) {
      const CameraFrame& frame = run.dataset.frames[f];
      const int64_t t_ns = frame.t_ns + static_cast<int64_t>(std::llround(sign * 1e9 * run.truth.frame_td_s[f]));
      size_t k = 0;
      while (k + 2 < gt.size() && gt[k + 1].t_ns <= t_ns) ++k;
      const double u = static_cast<double>(t_ns - gt[k].t_ns) / static_cast<double>(gt[k + 1].t_ns - gt[k].t_ns);
      Eigen::Isometry3d T_G_I = Eigen::Isometry3d::Identity();
      T_G_I.linear() = gt[k].q_G_I.slerp(u, gt[k + 1].q_G_I).toRotationMatrix();
      T_G_I.translation() = (1 - u) * gt[k].p_G_I + u * gt[k + 1].p_G_I;
      const Eigen::Isometry3d T_C_G = (T_G_I * T_I_C).inverse();
      for (const FeatureObservation& obs : frame.features) {
        Eigen::Vector2d uv;
        if (camera.Project(T_C_G * p_G[obs.feature_id], &uv)) {
          sum += (uv - obs.uv_px).norm();
          ++n;
        }
      }
    }
    return sum / std::max<size_t>(n, 1);
  };
  const double right = error_at(+1.0), wrong = error_at(-1.0);
  EXPECT_LT(right, 0.05);
  EXPECT_GT(wrong, 20.0 * right);
}

TEST(SimulatorTest, DeterministicInSeed) {
  const SimulationConfig c = ScenarioConfig("qs-vio");
  const SimulatedRun a = Simulate(c, 123), b = Simulate(c, 123), d = Simulate(c, 124);
  ASSERT_EQ(a.dataset.imu.size(), b.dataset.imu.size());
  for (size_t k = 0; k < a.dataset.imu.size(); ++k) {
    ASSERT_EQ(a.dataset.imu[k].w_I_rad_s, b.dataset.imu[k].w_I_rad_s);
    ASSERT_EQ(a.dataset.imu[k].a_I_mps2, b.dataset.imu[k].a_I_mps2);
  }
  ASSERT_EQ(a.dataset.frames.size(), b.dataset.frames.size());
  for (size_t f = 0; f < a.dataset.frames.size(); ++f) {
    ASSERT_EQ(a.dataset.frames[f].t_ns, b.dataset.frames[f].t_ns);
    ASSERT_EQ(a.dataset.frames[f].features.size(), b.dataset.frames[f].features.size());
    for (size_t i = 0; i < a.dataset.frames[f].features.size(); ++i) {
      ASSERT_EQ(a.dataset.frames[f].features[i].feature_id, b.dataset.frames[f].features[i].feature_id);
      ASSERT_EQ(a.dataset.frames[f].features[i].uv_px, b.dataset.frames[f].features[i].uv_px);
    }
  }
  EXPECT_NE(a.dataset.imu[10].w_I_rad_s, d.dataset.imu[10].w_I_rad_s);
  EXPECT_NE(a.dataset.frames[3].features[0].uv_px, d.dataset.frames[3].features[0].uv_px);
}

TEST(SimulatorTest, NoiseLevelsMatchTheDensities) {
  SimulationConfig c = ScenarioConfig("lm-map");
  c.imu.noise.gyro_random_walk = 0.0;
  c.imu.noise.accel_random_walk = 0.0;
  const SimulatedRun noisy = Simulate(c, 9);
  const SimulatedRun clean = Simulate(Noiseless(c), 9);
  double sg = 0, sa = 0;
  const size_t n = noisy.dataset.imu.size();
  for (size_t k = 0; k < n; ++k) {
    sg += (noisy.dataset.imu[k].w_I_rad_s - clean.dataset.imu[k].w_I_rad_s).squaredNorm();
    sa += (noisy.dataset.imu[k].a_I_mps2 - clean.dataset.imu[k].a_I_mps2).squaredNorm();
  }
  const double dt = 1.0 / c.imu.rate_hz;
  EXPECT_NEAR(std::sqrt(sg / (3.0 * n)), c.imu.noise.gyro_noise_density / std::sqrt(dt),
              0.02 * c.imu.noise.gyro_noise_density / std::sqrt(dt));
  EXPECT_NEAR(std::sqrt(sa / (3.0 * n)), c.imu.noise.accel_noise_density / std::sqrt(dt),
              0.02 * c.imu.noise.accel_noise_density / std::sqrt(dt));
  // Pixel noise: same landmarks (own stream), 1 px per coordinate.
  double sp = 0;
  size_t m = 0;
  for (size_t f = 0; f < clean.dataset.frames.size(); ++f) {
    const auto& a = noisy.dataset.frames[f].features;
    const auto& b = clean.dataset.frames[f].features;
    ASSERT_EQ(a.size(), b.size());
    for (size_t i = 0; i < a.size(); ++i) {
      ASSERT_EQ(a[i].feature_id, b[i].feature_id);
      sp += (a[i].uv_px - b[i].uv_px).squaredNorm();
      m += 2;
    }
  }
  EXPECT_NEAR(std::sqrt(sp / m), 1.0, 0.03);
}

TEST(SimulatorTest, BiasRandomWalkGrowsAsExpected) {
  SimulationConfig c = ScenarioConfig("lm-drift");  // 500 s
  c.landmarks.features_per_frame = 1;
  double sum2 = 0;
  int runs = 0;
  for (uint64_t seed = 0; seed < 8; ++seed, ++runs) {
    const SimulatedRun r = Simulate(c, seed);
    sum2 += (r.dataset.groundtruth.back().bg_rad_s - r.truth.bg0_rad_s).squaredNorm();
  }
  const double expected = c.imu.noise.gyro_random_walk * std::sqrt(c.duration_s);
  const double rms = std::sqrt(sum2 / (3.0 * runs));
  EXPECT_GT(rms, 0.5 * expected);
  EXPECT_LT(rms, 1.6 * expected);
}

TEST(SimulatorTest, ScenarioCountsAndTracks) {
  const SimulationConfig map = ScenarioConfig("lm-map");
  const SimulatedRun run = Simulate(map, 1);
  size_t six = 0;
  for (const CameraFrame& f : run.dataset.frames) six += (f.features.size() == 6);
  EXPECT_EQ(six, run.dataset.frames.size()) << "lm-map: six landmarks in every image";
  // Depths 5-20 m at first sight.
  EXPECT_EQ(run.truth.landmark_frame, "world");

  const SimulationConfig vio = ScenarioConfig("qs-vio");
  const SimulatedRun v = Simulate(vio, 2);
  std::map<int64_t, int> length, last_frame;
  for (size_t f = 0; f < v.dataset.frames.size(); ++f) {
    for (const FeatureObservation& o : v.dataset.frames[f].features) {
      if (length.count(o.feature_id)) {
        EXPECT_EQ(last_frame[o.feature_id], static_cast<int>(f) - 1) << "tracks are contiguous";
      }
      ++length[o.feature_id];
      last_frame[o.feature_id] = static_cast<int>(f);
    }
    EXPECT_EQ(v.dataset.frames[f].features.size(), 80u);
  }
  int longest = 0;
  for (const auto& kv : length) longest = std::max(longest, kv.second);
  EXPECT_EQ(longest, vio.landmarks.max_track_length);

  const SimulatedRun board = Simulate(ScenarioConfig("ks-board2"), 1);
  EXPECT_EQ(board.truth.landmark_frame, "board");
  EXPECT_EQ(board.dataset.landmarks.size(), 144u);
  size_t seen = 0;
  for (const CameraFrame& f : board.dataset.frames) seen += f.features.size();
  EXPECT_GT(seen, 100u * board.dataset.frames.size()) << "the board is mostly in view";
  // The board is tilted: its plane normal is not horizontal.
  EXPECT_GT(std::abs(board.truth.T_G_B.linear().col(2).z()), 0.1);
}

TEST(SimulatorTest, LinearDriftOfTd) {
  const SimulatedRun r = Simulate(ScenarioConfig("lm-drift"), 1);
  const auto& td = r.truth.frame_td_s;
  ASSERT_GT(td.size(), 4000u);
  EXPECT_NEAR(td.front(), 0.020 + 0.001 * 0.5, 1e-12);
  EXPECT_NEAR(td.back(), 0.020 + 0.001 * 499.5, 1e-9);
  // Stamps advance slower than captures by the drift rate.
  const double dt_stamp = 1e-9 * static_cast<double>(r.dataset.frames[1].t_ns - r.dataset.frames[0].t_ns);
  EXPECT_NEAR(dt_stamp, 0.1 * (1.0 - 0.001), 2e-9);
}

TEST(SimulatorTest, InvalidConfigThrows) {
  SimulationConfig c = ScenarioConfig("lm-map");
  c.imu.internal_rate_hz = 150.0;
  EXPECT_THROW(Simulate(c, 0), InputError);
}

TEST(SimulatorTest, HundredSecondMapRunIsFast) {
  const SimulationConfig c = ScenarioConfig("lm-map");
  const auto t0 = std::chrono::steady_clock::now();
  const SimulatedRun r = Simulate(c, 77);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(r.dataset.imu.size(), 10001u);
  EXPECT_LT(s, 1.0) << "100 s lm-map took " << s << " s";
  std::cout << "[ timing ] lm-map 100 s simulated in " << s << " s\n";
}

}  // namespace
}  // namespace sim
}  // namespace tdvio

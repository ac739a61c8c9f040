// End-to-end MSCKF VIO with online td and extrinsics, driven directly on the State API (the
// clone management the Estimator is meant to do): for each frame stamped t_cam, propagate
// to t_cam + td_hat, augment a clone there (td column [R w; v], eq. 37), update with the
// tracks that ended (lost, or as long as the window), marginalise the oldest clone beyond
// the window. Oracle: the seeded simulator (qs-vio: true td 15 ms) and, when the shared data
// is present, the OpenVINS corridor run (true td 25 ms).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <map>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "tdvio/core/constants.h"
#include "tdvio/core/error.h"
#include "tdvio/core/time.h"
#include "tdvio/io/dataset.h"
#include "math/so3.h"
#include "propagation/imu_buffer.h"
#include "propagation/propagator.h"
#include "sim/scenarios.h"
#include "sim/sim_config.h"
#include "sim/simulator.h"
#include "state/state.h"
#include "state/state_helper.h"
#include "update/msckf_updater.h"
#include "test_support/shared_data.h"

namespace tdvio {
namespace {

struct VioConfig {
  int window = 11;                 ///< clones kept
  double td0_s = 0.0;              ///< initial td estimate
  Eigen::Quaterniond q_C_I;        ///< initial extrinsics
  Eigen::Vector3d p_C_I;
  bool estimate_td = true;         ///< false: td held at td0_s (not in the covariance)
  double sigma_td_s = 0.03;
  double sigma_ex_rot_rad = 1.0 * kPi / 180.0;
  double sigma_ex_pos_m = 0.02;
  MsckfOptions msckf;
  // IMU prior (1 sigma): the defaults suit a truth initialisation with velocity and biases.
  double sigma_theta_rad = 1e-3, sigma_p_m = 1e-3, sigma_v_mps = 0.02;
  double sigma_bg_rad_s = 2e-3, sigma_ba_mps2 = 0.05;
  /// > 0: static initialisation over the first this-many seconds of the ground truth (the
  /// platform must rest there): gyro bias = mean rate, roll/pitch from the mean specific
  /// force (yaw and position from the ground truth), velocity 0, accelerometer bias = the
  /// rest of the mean specific force (its magnitude error).
  double static_init_window_s = 0.0;
  /// Start this long after the first frame (e.g. once the platform moves).
  double start_offset_s = 0.0;
};

struct VioResult {
  double final_td_s = 0, final_sigma_td_s = 0;
  double final_position_error_m = 0;
  double max_position_error_m = 0;
  double final_ex_rot_error_rad = 0;
  int frames = 0, updates = 0;
  double mean_update_ms = 0;
  MsckfCounters counters;
};

const GroundTruthSample& TruthAtOrBefore(const std::vector<GroundTruthSample>& gt, int64_t t_ns) {
  auto it = std::upper_bound(gt.begin(), gt.end(), t_ns,
                             [](int64_t t, const GroundTruthSample& s) { return t < s.t_ns; });
  return it == gt.begin() ? *it : *(it - 1);
}

// Runs the loop over [first frame, last frame with t_cam <= t_end_ns].
VioResult RunMsckfVio(const Dataset& ds, const CameraIntrinsics& intrinsics,
                      const ImuNoise& noise, const VioConfig& cfg, int64_t t_end_ns,
                      const Eigen::Quaterniond& q_C_I_true) {
  VioResult out;
  ImuBuffer buffer;
  for (const ImuSample& s : ds.imu) buffer.Add(s);
  PropagatorOptions popt;
  Propagator prop(popt, noise);

  // Initialise from the truth at the first frame's IMU time (estimated td).
  const int64_t t_start_ns = ds.frames.front().t_ns + SecondsToNs(cfg.start_offset_s);
  const GroundTruthSample& g0 = TruthAtOrBefore(ds.groundtruth, t_start_ns + SecondsToNs(cfg.td0_s));
  ImuStateValue x0;
  x0.q_G_I = g0.q_G_I.normalized();
  x0.p_G_I = g0.p_G_I;
  x0.v_G_I = g0.v_G_I;
  if (!g0.has_velocity) {  // central difference of the ground-truth positions over 0.1 s
    const GroundTruthSample& a = TruthAtOrBefore(ds.groundtruth, g0.t_ns - SecondsToNs(0.05));
    const GroundTruthSample& b = TruthAtOrBefore(ds.groundtruth, g0.t_ns + SecondsToNs(0.05));
    if (b.t_ns > a.t_ns) x0.v_G_I = (b.p_G_I - a.p_G_I) / DtSeconds(b.t_ns, a.t_ns);
  }
  x0.bg_rad_s = g0.has_biases ? g0.bg_rad_s : Eigen::Vector3d::Zero();
  x0.ba_mps2 = g0.has_biases ? g0.ba_mps2 : Eigen::Vector3d::Zero();
  if (cfg.static_init_window_s > 0.0) {
    const int64_t t_gt0 = ds.groundtruth.front().t_ns;
    const int64_t t_gt1 = t_gt0 + SecondsToNs(cfg.static_init_window_s);
    Eigen::Vector3d w_sum = Eigen::Vector3d::Zero(), a_sum = Eigen::Vector3d::Zero();
    int n = 0;
    for (const ImuSample& s : ds.imu) {
      if (s.t_ns >= t_gt0 && s.t_ns <= t_gt1) {
        w_sum += s.w_I_rad_s;
        a_sum += s.a_I_mps2;
        ++n;
      }
    }
    EXPECT_GT(n, 10);
    x0.bg_rad_s = w_sum / n;
    // Tilt the ground-truth orientation so that the mean specific force points up in G.
    const Eigen::Vector3d f_G = g0.q_G_I.normalized() * (a_sum / n);
    const Eigen::Quaterniond align = Eigen::Quaterniond::FromTwoVectors(f_G, Eigen::Vector3d::UnitZ());
    x0.q_G_I = (align * g0.q_G_I.normalized()).normalized();
    x0.v_G_I.setZero();
    // The remaining specific-force magnitude error is taken as accelerometer bias.
    x0.ba_mps2 = a_sum / n - x0.q_G_I.conjugate() * Eigen::Vector3d(0, 0, popt.gravity_mps2);
  }
  State st(x0, cfg.q_C_I, cfg.p_C_I, cfg.td0_s, g0.t_ns);
  Eigen::Matrix<double, 15, 1> sig;
  sig << Eigen::Vector3d::Constant(cfg.sigma_theta_rad), Eigen::Vector3d::Constant(cfg.sigma_p_m),
      Eigen::Vector3d::Constant(cfg.sigma_v_mps), Eigen::Vector3d::Constant(cfg.sigma_bg_rad_s),
      Eigen::Vector3d::Constant(cfg.sigma_ba_mps2);
  StateHelper::AddToCovariance(&st, &st.imu(), sig.array().square().matrix().asDiagonal());
  Eigen::Matrix<double, 6, 1> sig_ex;
  sig_ex << Eigen::Vector3d::Constant(cfg.sigma_ex_rot_rad), Eigen::Vector3d::Constant(cfg.sigma_ex_pos_m);
  StateHelper::AddToCovariance(&st, &st.extrinsics(), sig_ex.array().square().matrix().asDiagonal());
  if (cfg.estimate_td) {
    StateHelper::AddToCovariance(&st, &st.td(),
                                 Eigen::MatrixXd::Constant(1, 1, cfg.sigma_td_s * cfg.sigma_td_s));
  }

  MsckfUpdater updater(cfg.msckf, intrinsics);
  MsckfTrackCollector tracks(cfg.window);
  double update_ms = 0.0;
  for (const CameraFrame& frame : ds.frames) {
    if (frame.t_ns > t_end_ns) break;
    if (frame.t_ns < t_start_ns) continue;
    const int64_t t_imu = frame.t_ns + SecondsToNs(st.td().td_s());
    if (t_imu <= st.t_ns() || !buffer.Covers(t_imu)) continue;
    const PropagationResult pr = prop.Propagate(buffer, t_imu, &st);
    EXPECT_TRUE(pr.ok) << pr.message;
    if (!pr.ok) break;
    StateHelper::AugmentClone(&st, frame.t_ns, pr.w_I_rad_s);
    ++out.frames;

    // Tracks that end with this frame: lost, or as long as the window.
    std::vector<MsckfTrack> ended = tracks.AddFrame(frame.t_ns, frame.features);
    if (!ended.empty()) {
      const auto t0 = std::chrono::steady_clock::now();
      const MsckfUpdateResult res = updater.Update(&st, ended);
      update_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      if (res.updated) ++out.updates;
    }
    // Marginalise the oldest clones beyond the window and forget their observations.
    while (static_cast<int>(st.clones().size()) > cfg.window) {
      const int64_t oldest = st.clones().begin()->first;
      StateHelper::Marginalize(&st, st.clone(oldest));
      tracks.RemoveFrame(oldest);
    }
    const GroundTruthSample& g = TruthAtOrBefore(ds.groundtruth, st.t_ns());
    const double err = (g.p_G_I - st.imu().value().p_G_I).norm();
    out.max_position_error_m = std::max(out.max_position_error_m, err);
    out.final_position_error_m = err;
  }
  out.final_td_s = st.td().td_s();
  out.final_sigma_td_s = cfg.estimate_td ? std::sqrt(st.Covariance(st.td())(0, 0)) : 0.0;
  out.final_ex_rot_error_rad = so3::LogQuat(q_C_I_true * st.extrinsics().q_C_I().conjugate()).norm();
  out.mean_update_ms = out.updates > 0 ? update_ms / out.updates : 0.0;
  out.counters = updater.counters();
  return out;
}

TEST(MsckfVio, SimulatedQsVioRecoversTimeOffset) {
  sim::SimulationConfig sc = sim::ScenarioConfig("qs-vio");
  const sim::SimulatedRun run = sim::Simulate(sc, 7);
  const sim::SimTruth& truth = run.truth;
  VioConfig cfg;
  cfg.td0_s = 0.0;  // true 15 ms
  // Extrinsics perturbed by 0.5 deg and 1 cm.
  cfg.q_C_I = Eigen::Quaterniond(so3::Exp(Eigen::Vector3d(0.005, -0.006, 0.004)) *
                                 truth.calib.q_C_I.toRotationMatrix());
  cfg.p_C_I = truth.calib.p_C_I + Eigen::Vector3d(0.01, -0.01, 0.005);
  cfg.msckf.pixel_sigma_px = truth.pixel_noise_px;
  const VioResult r = RunMsckfVio(run.dataset, truth.calib.intrinsics, truth.noise, cfg,
                                  run.dataset.frames.back().t_ns, truth.calib.q_C_I);
  std::printf("qs-vio: td %.3f ms (true %.3f, sigma %.3f), position error final %.3f max %.3f m, "
              "extrinsic rotation error %.3f deg, %d frames, %d updates, %.2f ms/update\n  %s\n",
              r.final_td_s * 1e3, truth.calib.td_s * 1e3, r.final_sigma_td_s * 1e3,
              r.final_position_error_m, r.max_position_error_m,
              r.final_ex_rot_error_rad * 180 / kPi, r.frames, r.updates, r.mean_update_ms,
              r.counters.Summary().c_str());
  EXPECT_GT(r.updates, r.frames / 2);
  EXPECT_NEAR(r.final_td_s, truth.calib.td_s, 0.002);
  EXPECT_NEAR(r.final_td_s, truth.calib.td_s, 4.0 * r.final_sigma_td_s + 1e-4);
  EXPECT_LT(r.max_position_error_m, 0.5);
  EXPECT_LT(r.final_ex_rot_error_rad, 0.005);
}

TEST(MsckfVio, OpenVinsCorridorRecoversTimeOffset) {
  TDVIO_SHARED_DATA_OR_RETURN(dir, "openvins_sim_corridor_td25");
  const Dataset ds = ReadDataset(dir);
  ASSERT_FALSE(ds.frames.empty());
  // EuRoC cam0 intrinsics and extrinsics, as in truth.yaml (read by hand for this test).
  const CameraIntrinsics intr = sim::CameraSimConfig::EurocIntrinsics();
  // T_cam_imu of truth.yaml.
  Eigen::Matrix3d R_C_I_raw;
  R_C_I_raw << 0.014865542982, 0.999557249008, -0.025774436697, -0.999880929698, 0.014967213325,
      0.003756188358, 0.004140296794, 0.025715529948, 0.999660727178;
  const Eigen::Matrix3d R_C_I = so3::Orthonormalize(R_C_I_raw);
  const Eigen::Vector3d p_C_I(0.065222909536, -0.020706385493, -0.008054602460);
  ImuNoise noise;
  noise.gyro_noise_density = 1.6968e-04;
  noise.gyro_random_walk = 1.9393e-05;
  noise.accel_noise_density = 2.0000e-3;
  noise.accel_random_walk = 3.0000e-3;
  noise.rate_hz = 400;
  VioConfig cfg;
  cfg.q_C_I = Eigen::Quaterniond(R_C_I);
  cfg.p_C_I = p_C_I;
  cfg.msckf.pixel_sigma_px = 1.0;
  // 60 s by default; TDVIO_MSCKF_CORRIDOR_S=292 runs the whole sequence (measurement).
  const char* env = std::getenv("TDVIO_MSCKF_CORRIDOR_S");
  const double seconds = env ? std::atof(env) : 60.0;
  const int64_t t_end = ds.frames.front().t_ns + SecondsToNs(seconds);
  const auto t0 = std::chrono::steady_clock::now();
  const VioResult r = RunMsckfVio(ds, intr, noise, cfg, t_end, Eigen::Quaterniond(R_C_I));
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("corridor %.0f s: td %.3f ms (true 25, sigma %.3f), position error final %.3f max "
              "%.3f m, %d frames, %d updates, %.2f ms/update, %.1f s wall\n  %s\n",
              seconds, r.final_td_s * 1e3, r.final_sigma_td_s * 1e3, r.final_position_error_m,
              r.max_position_error_m, r.frames, r.updates, r.mean_update_ms, wall_s,
              r.counters.Summary().c_str());
  EXPECT_NEAR(r.final_td_s, 0.025, 0.002);
  EXPECT_NEAR(r.final_td_s, 0.025, 4.0 * r.final_sigma_td_s + 1e-4);
  EXPECT_LT(r.max_position_error_m, 1.0);

  // Started 100 ms off (td0 = 125 ms, prior sigma 100 ms): converges as well.
  VioConfig off = cfg;
  off.td0_s = 0.125;
  off.sigma_td_s = 0.1;
  const VioResult ro = RunMsckfVio(ds, intr, noise, off, t_end, Eigen::Quaterniond(R_C_I));
  std::printf("corridor, td0 = 125 ms: td %.3f ms (sigma %.3f), position error max %.3f m\n",
              ro.final_td_s * 1e3, ro.final_sigma_td_s * 1e3, ro.max_position_error_m);
  EXPECT_NEAR(ro.final_td_s, 0.025, 0.002);
  EXPECT_LT(ro.max_position_error_m, 1.0);

  // The same run with td held at 0 (the true offset is 25 ms): much worse.
  VioConfig fixed = cfg;
  fixed.estimate_td = false;
  VioResult rf;
  std::string stopped;
  try {
    rf = RunMsckfVio(ds, intr, noise, fixed, t_end, Eigen::Quaterniond(R_C_I));
  } catch (const FilterError& e) {
    stopped = e.what();
  }
  std::printf("corridor, td fixed at 0: %s position error final %.3f max %.3f m\n  %s\n",
              stopped.empty() ? "" : ("stopped (" + stopped + ")").c_str(),
              rf.final_position_error_m, rf.max_position_error_m, rf.counters.Summary().c_str());
  // As the dataset README says of OpenVINS: without td estimation this run diverges.
  EXPECT_TRUE(!stopped.empty() || rf.max_position_error_m > 10.0 * r.max_position_error_m);
}

// EuRoC V1_01 with real feature tracks (occasional mis-associations), hardware-synchronised:
// td near 0. Recovery is tested by injection: shifting every camera stamp by +s makes the
// true td -s (t_imu = t_cam + td), so the estimate must move by -s.
Dataset ShiftCameraStamps(Dataset ds, int64_t shift_ns) {
  for (CameraFrame& f : ds.frames) f.t_ns += shift_ns;
  return ds;
}

TEST(MsckfVio, EurocV101TracksInjectedShift) {
  TDVIO_SHARED_DATA_OR_RETURN(dir, "euroc_v1_01_tracks");
  const Dataset ds = ReadDataset(dir);
  // camera-intrinsics.yaml
  const CameraIntrinsics intr = sim::CameraSimConfig::EurocIntrinsics();
  ImuNoise noise;  // imu.yaml
  noise.gyro_noise_density = 1.6968e-04;
  noise.gyro_random_walk = 1.9393e-05;
  noise.accel_noise_density = 2.0e-3;
  noise.accel_random_walk = 3.0e-3;
  noise.rate_hz = 200;
  // Published extrinsics (reference-camchain-imucam.yaml), perturbed by ~1 deg and 2 cm so
  // the test does not start from the answer.
  Eigen::Matrix3d R_C_I_raw;
  R_C_I_raw << 0.014865542982, 0.999557249008, -0.025774436697, -0.999880929699, 0.014967213325,
      0.003756188358, 0.004140296794, 0.025715529948, 0.999660727178;
  const Eigen::Matrix3d R_C_I = so3::Orthonormalize(R_C_I_raw);
  const Eigen::Vector3d p_C_I(0.065222909536, -0.020706385493, -0.008054602460);
  VioConfig cfg;
  cfg.q_C_I = Eigen::Quaterniond(so3::Exp(Eigen::Vector3d(0.01, -0.008, 0.012)) * R_C_I);
  cfg.p_C_I = p_C_I + Eigen::Vector3d(0.015, -0.01, 0.01);
  cfg.sigma_ex_rot_rad = 2.0 * kPi / 180.0;
  cfg.sigma_ex_pos_m = 0.03;
  cfg.msckf.pixel_sigma_px = 1.0;
  // Ground truth is pose only; the platform rests at the start.
  cfg.sigma_v_mps = 0.05;
  cfg.sigma_bg_rad_s = 0.01;
  cfg.sigma_ba_mps2 = 0.2;
  // At rest for the first ~4.5 s of the ground truth, whose world frame is ~2.7 deg off
  // gravity (measured: mean specific force in it): initialise statically, as a filter would.
  cfg.static_init_window_s = 3.0;
  const int64_t t_end = ds.frames.back().t_ns;
  const VioResult r0 = RunMsckfVio(ds, intr, noise, cfg, t_end, Eigen::Quaterniond(R_C_I));
  std::printf("euroc v1_01 tracks: td %.3f ms (sigma %.3f), position error final %.3f max %.3f m, "
              "extrinsic rotation error %.3f deg, %d frames, %d updates, %.2f ms/update\n  %s\n",
              r0.final_td_s * 1e3, r0.final_sigma_td_s * 1e3, r0.final_position_error_m,
              r0.max_position_error_m, r0.final_ex_rot_error_rad * 180 / kPi, r0.frames,
              r0.updates, r0.mean_update_ms, r0.counters.Summary().c_str());
  const int64_t shift_ns = SecondsToNs(0.020);
  const VioResult r1 = RunMsckfVio(ShiftCameraStamps(ds, shift_ns), intr, noise, cfg,
                                   t_end + shift_ns, Eigen::Quaterniond(R_C_I));
  std::printf("  camera stamps +20 ms: td %.3f ms (sigma %.3f), moved by %.3f ms (expected -20), "
              "position error final %.3f max %.3f m\n",
              r1.final_td_s * 1e3, r1.final_sigma_td_s * 1e3, (r1.final_td_s - r0.final_td_s) * 1e3,
              r1.final_position_error_m, r1.max_position_error_m);
  EXPECT_NEAR(r0.final_td_s, 0.0, 0.005);  // hardware-synchronised
  EXPECT_NEAR(r1.final_td_s - r0.final_td_s, -0.020, 0.003);
  EXPECT_LT(r0.max_position_error_m, 1.0);
  EXPECT_LT(r1.max_position_error_m, 1.0);
}

}  // namespace
}  // namespace tdvio

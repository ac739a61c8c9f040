// The deterministic window scene of the filter benchmarks (msckf.cpp, slam.cpp): a window of
// `clones` frames at 20 Hz (td 10 ms) on a smooth sim::Trajectory (~1 m/s forward, gentle
// sway and attitude oscillation), `features` landmarks 4-12 m ahead, each seen in every frame
// with 1 px Gaussian pixel noise (seeded), and the filter State over that window built through
// StateHelper. Estimates equal the truth.
#pragma once

#include <cstdint>
#include <memory>
#include <random>
#include <vector>

#include "tdvio/core/time.h"
#include "camera/camera_model.h"
#include "math/so3.h"
#include "sim/sim_config.h"
#include "sim/trajectory.h"
#include "state/state.h"
#include "state/state_helper.h"
#include "update/msckf_linearization.h"
#include "update/msckf_tracks.h"

namespace tdvio {
namespace bench {

constexpr int64_t kFramePeriodNs = 50000000;  // 20 Hz
constexpr int64_t kFirstFrameNs = 1000000000;

inline sim::TrajectoryConfig SmoothMotion() {
  sim::TrajectoryConfig t;
  t.position_m[0].rate = 1.0;
  t.position_m[0].terms = {{0.1, 0.5, 0.0}};
  t.position_m[1].terms = {{0.2, 0.4, 0.3}};
  t.position_m[2].offset = 1.5;
  t.position_m[2].terms = {{0.1, 0.7, 1.0}};
  t.yaw_rad.terms = {{0.15, 0.3, 0.2}};
  t.pitch_rad.terms = {{0.05, 0.6, 0.0}};
  t.roll_rad.terms = {{0.05, 0.5, 0.5}};
  return t;
}

struct Scene {
  int clones = 0;
  CameraModel camera{sim::CameraSimConfig::EurocIntrinsics()};
  Eigen::Quaterniond q_C_I;
  Eigen::Vector3d p_C_I;
  double td_s = 0.01;
  std::vector<int64_t> keys;                // t_cam of each frame
  std::vector<sim::TrajectoryState> poses;  // truth at t_cam + td
  std::vector<MsckfTrack> tracks;
};

inline Scene MakeScene(int clones, int features, uint64_t seed = 7) {
  Scene s;
  s.clones = clones;
  // EuRoC cam0 T_I_C, inverted to T_C_I.
  Eigen::Matrix3d R_I_C;
  R_I_C << 0.0148655429818, -0.999880929698, 0.00414029679422, 0.999557249008, 0.0149672133247,
      0.025715529948, -0.0257744366974, 0.00375618835797, 0.999660727178;
  const Eigen::Vector3d p_I_C(-0.0216401454975, -0.064676986768, 0.00981073058949);
  const Eigen::Matrix3d R_C_I = so3::Orthonormalize(R_I_C.transpose());
  s.q_C_I = Eigen::Quaterniond(R_C_I);
  s.p_C_I = -R_C_I * p_I_C;

  const sim::Trajectory traj(SmoothMotion());
  for (int k = 0; k < clones; ++k) {
    s.keys.push_back(kFirstFrameNs + k * kFramePeriodNs);
    s.poses.push_back(traj.Evaluate(NsToSeconds(s.keys.back()) + s.td_s));
  }

  std::mt19937 rng(static_cast<std::mt19937::result_type>(seed));
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> n(0.0, 1.0);
  const sim::TrajectoryState& mid = s.poses[clones / 2];
  const Eigen::Matrix3d R_G_Cm = mid.R_G_I * R_C_I.transpose();
  const Eigen::Vector3d p_G_Cm = mid.p_G_I - R_G_Cm * s.p_C_I;
  while (static_cast<int>(s.tracks.size()) < features) {
    const double depth = 8.0 + 4.0 * u(rng);
    const Eigen::Vector3d p_G_f =
        R_G_Cm * Eigen::Vector3d(0.6 * u(rng) * depth, 0.4 * u(rng) * depth, depth) + p_G_Cm;
    MsckfTrack tr;
    tr.feature_id = static_cast<int64_t>(s.tracks.size());
    for (int k = 0; k < clones; ++k) {
      Eigen::Vector2d uv;
      if (!PredictPixel(s.camera, s.poses[k].R_G_I, s.poses[k].p_G_I, R_C_I, s.p_C_I, p_G_f,
                        &uv) ||
          !s.camera.InImage(uv, 5.0)) {
        break;
      }
      tr.observations.push_back({s.keys[k], uv + Eigen::Vector2d(n(rng), n(rng))});  // 1 px
    }
    if (static_cast<int>(tr.observations.size()) == clones) s.tracks.push_back(tr);
  }
  return s;
}

// The filter state over the scene's window: IMU prior, extrinsics and td in the covariance;
// per frame the IMU is set to the true pose, its covariance grown (Phi = I, Q > 0) and a clone
// augmented with the true rate (td column [R w; v], eq. 37); one last propagation makes P PD.
inline std::unique_ptr<State> MakeState(const Scene& s) {
  auto value = [](const sim::TrajectoryState& p) {
    ImuStateValue x;
    x.q_G_I = p.q_G_I();
    x.p_G_I = p.p_G_I;
    x.v_G_I = p.v_G_I;
    return x;
  };
  auto st = std::make_unique<State>(value(s.poses[0]), s.q_C_I, s.p_C_I, s.td_s,
                                    s.keys[0] + SecondsToNs(s.td_s));
  Eigen::Matrix<double, 15, 1> sig;
  sig << 0.01, 0.01, 0.03, 0.05, 0.05, 0.05, 0.1, 0.1, 0.1, 1e-3, 1e-3, 1e-3, 0.02, 0.02, 0.02;
  StateHelper::AddToCovariance(st.get(), &st->imu(), sig.array().square().matrix().asDiagonal());
  StateHelper::AddToCovariance(st.get(), &st->extrinsics(),
                               Eigen::MatrixXd::Identity(6, 6) * 1e-4);
  StateHelper::AddToCovariance(st.get(), &st->td(), Eigen::MatrixXd::Constant(1, 1, 4e-6));
  Eigen::Matrix<double, 15, 1> q;
  q << 1e-3, 1e-3, 1e-3, 3e-3, 3e-3, 3e-3, 0.02, 0.02, 0.02, 1e-4, 1e-4, 1e-4, 1e-3, 1e-3, 1e-3;
  const Eigen::MatrixXd Q = q.array().square().matrix().asDiagonal();
  const Eigen::MatrixXd I15 = Eigen::MatrixXd::Identity(15, 15);
  for (int k = 0; k < s.clones; ++k) {
    st->imu().set_value(value(s.poses[k]));
    const int64_t t_ns = s.keys[k] + SecondsToNs(s.td_s);
    if (k > 0) StateHelper::Propagate(st.get(), {&st->imu()}, I15, Q, t_ns);
    StateHelper::AugmentClone(st.get(), s.keys[k], s.poses[k].w_I);
  }
  StateHelper::Propagate(st.get(), {&st->imu()}, I15, Q, st->t_ns() + 1000000);
  return st;
}

}  // namespace bench
}  // namespace tdvio

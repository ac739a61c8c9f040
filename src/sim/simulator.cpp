#include "sim/simulator.h"

#include "tdvio/core/error.h"
#include "sim/camera_sim.h"
#include "sim/encoder_sim.h"
#include "sim/imu_sim.h"
#include "sim/trajectory.h"

namespace tdvio {
namespace sim {

double MeanTimeOffset(const TimeOffsetConfig& td, double t_s) {
  if (td.model == TimeOffsetConfig::Model::kLinear) return td.td0_s + td.rate_s_per_s * t_s;
  return td.td0_s;
}

SimulatedRun Simulate(const SimulationConfig& config, uint64_t seed) {
  const std::string why = config.validate();
  if (!why.empty()) throw InputError("simulation config '" + config.name + "': " + why);
  const Trajectory trajectory(config.trajectory);

  ImuSimOutput imu = SimulateImu(trajectory, config, seed);
  CameraSimOutput cam = SimulateCamera(trajectory, config, seed);

  SimulatedRun run;
  run.dataset.imu = std::move(imu.imu);
  run.dataset.groundtruth = std::move(imu.groundtruth);
  run.dataset.frames = std::move(cam.frames);
  run.dataset.landmarks = std::move(cam.landmarks);
  run.dataset.has_features = true;
  run.dataset.has_images = false;

  SimTruth& truth = run.truth;
  truth.scenario = config.name;
  truth.calib.intrinsics = config.camera.intrinsics;
  truth.calib.q_C_I = config.camera.q_C_I.normalized();
  truth.calib.p_C_I = config.camera.p_C_I;
  truth.calib.td_s = cam.frame_td_s.empty() ? config.time_offset.td0_s : cam.frame_td_s.front();
  truth.noise = config.imu.noise;
  truth.noise.rate_hz = config.imu.rate_hz;
  truth.frame_td_s = std::move(cam.frame_td_s);
  truth.td_model = config.time_offset;
  truth.landmark_frame = cam.landmark_frame;
  truth.T_G_B = cam.T_G_B;
  truth.bg0_rad_s = imu.bg0_rad_s;
  truth.ba0_mps2 = imu.ba0_mps2;
  truth.gravity_mps2 = config.imu.gravity_mps2;
  truth.pixel_noise_px = config.camera.pixel_noise_px;
  truth.t0_ns = config.t0_ns;
  truth.encoder = config.encoder;
  truth.q_C_E = Eigen::Quaterniond(truth.calib.q_C_I.toRotationMatrix() *
                                   config.trajectory.R_Y_I.transpose()).normalized();
  run.encoder = SimulateEncoder(run.dataset.groundtruth, config.trajectory.R_Y_I, config.encoder, seed);
  return run;
}

}  // namespace sim
}  // namespace tdvio

#include "sim/imu_sim.h"

#include <cmath>

#include "tdvio/core/time.h"
#include "sim/random.h"

namespace tdvio {
namespace sim {

void TrueImuSignal(const TrajectoryState& state, double gravity_mps2, Eigen::Vector3d* w_I,
                   Eigen::Vector3d* f_I) {
  const Eigen::Vector3d g_G(0.0, 0.0, -gravity_mps2);
  *w_I = state.w_I;
  *f_I = state.R_G_I.transpose() * (state.a_G_I - g_G);
}

ImuSimOutput SimulateImu(const Trajectory& trajectory, const SimulationConfig& config,
                         uint64_t seed) {
  const ImuSimConfig& ic = config.imu;
  const int64_t dt_ns = static_cast<int64_t>(std::llround(1e9 / ic.rate_hz));
  const double dt_s = NsToSeconds(dt_ns);
  const int64_t n_samples =
      static_cast<int64_t>(std::floor(config.duration_s / dt_s + 1e-9)) + 1;
  const int m = ic.average ? static_cast<int>(std::lround(ic.internal_rate_hz / ic.rate_hz)) : 1;

  SimRng noise_rng(seed, RngStream::kImuNoise);
  SimRng walk_rng(seed, RngStream::kBiasWalk);
  SimRng init_rng(seed, RngStream::kBiasInit);

  ImuSimOutput out;
  out.bg0_rad_s = ic.bg0_rad_s + ic.bg0_sigma_rad_s * init_rng.Normal3();
  out.ba0_mps2 = ic.ba0_mps2 + ic.ba0_sigma_mps2 * init_rng.Normal3();
  out.imu.reserve(static_cast<size_t>(n_samples));
  out.groundtruth.reserve(static_cast<size_t>(n_samples));

  const double sigma_g = ic.noise.gyro_noise_density / std::sqrt(dt_s);
  const double sigma_a = ic.noise.accel_noise_density / std::sqrt(dt_s);
  const double walk_g = ic.noise.gyro_random_walk * std::sqrt(dt_s);
  const double walk_a = ic.noise.accel_random_walk * std::sqrt(dt_s);

  Eigen::Vector3d bg = out.bg0_rad_s;
  Eigen::Vector3d ba = out.ba0_mps2;
  for (int64_t k = 0; k < n_samples; ++k) {
    const double t_s = NsToSeconds(k * dt_ns);
    if (k > 0) {
      bg += walk_g * walk_rng.Normal3();
      ba += walk_a * walk_rng.Normal3();
    }
    // True signal: mean of m internal samples centred on t_s (m = 1: the sample at t_s).
    Eigen::Vector3d w_sum = Eigen::Vector3d::Zero();
    Eigen::Vector3d f_sum = Eigen::Vector3d::Zero();
    for (int j = 0; j < m; ++j) {
      const double tj = t_s + (j - 0.5 * (m - 1)) * dt_s / m;
      Eigen::Vector3d w, f;
      TrueImuSignal(trajectory.Evaluate(tj), ic.gravity_mps2, &w, &f);
      w_sum += w;
      f_sum += f;
    }
    ImuSample s;
    s.t_ns = config.t0_ns + k * dt_ns;
    // Discrete white noise of the output rate (= the mean of the internal-rate white noise).
    s.w_I_rad_s = w_sum / m + bg + sigma_g * noise_rng.Normal3();
    s.a_I_mps2 = f_sum / m + ba + sigma_a * noise_rng.Normal3();
    out.imu.push_back(s);

    const TrajectoryState x = trajectory.Evaluate(t_s);
    GroundTruthSample gt;
    gt.t_ns = s.t_ns;
    gt.p_G_I = x.p_G_I;
    gt.q_G_I = x.q_G_I();
    gt.has_velocity = true;
    gt.v_G_I = x.v_G_I;
    gt.has_biases = true;
    gt.bg_rad_s = bg;
    gt.ba_mps2 = ba;
    out.groundtruth.push_back(gt);
  }
  return out;
}

}  // namespace sim
}  // namespace tdvio

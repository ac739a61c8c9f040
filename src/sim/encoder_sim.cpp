#include "sim/encoder_sim.h"

#include <cmath>

#include "sim/random.h"

namespace tdvio {
namespace sim {

std::vector<EncoderSample> SimulateEncoder(const SimulatedRun& run, const Eigen::Matrix3d& R_Y_I,
                                           EncoderKind kind, double sigma_rad, uint64_t seed) {
  SimRng rng(seed + 1, RngStream::kImuNoise);
  std::vector<EncoderSample> out;
  out.reserve(run.dataset.groundtruth.size());
  for (const GroundTruthSample& g : run.dataset.groundtruth) {
    const Eigen::Matrix3d R = g.q_G_I.toRotationMatrix() * R_Y_I.transpose();  // R_G_Y
    EncoderSample s;
    s.t_ns = g.t_ns;
    const double yaw = std::atan2(R(1, 0), R(0, 0));
    const double pitch = std::asin(std::max(-1.0, std::min(1.0, -R(2, 0))));
    s.angles_rad(0) = yaw + sigma_rad * rng.Normal();
    s.angles_rad(1) = kind == EncoderKind::kPanTilt ? pitch + sigma_rad * rng.Normal() : 0.0;
    out.push_back(s);
  }
  return out;
}

}  // namespace sim
}  // namespace tdvio

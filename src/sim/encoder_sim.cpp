#include "sim/encoder_sim.h"

#include <algorithm>
#include <cmath>

#include "sim/random.h"

namespace tdvio {
namespace sim {

std::vector<EncoderSample> SimulateEncoder(const std::vector<GroundTruthSample>& groundtruth,
                                           const Eigen::Matrix3d& R_Y_I,
                                           const EncoderSimConfig& encoder, uint64_t seed) {
  std::vector<EncoderSample> out;
  if (encoder.kind == EncoderSimConfig::Kind::kNone) return out;
  SimRng rng(seed + 1, RngStream::kImuNoise);
  const int64_t shift_ns = std::llround(encoder.td_s * 1e9);
  out.reserve(groundtruth.size());
  for (const GroundTruthSample& g : groundtruth) {
    const Eigen::Matrix3d R = g.q_G_I.toRotationMatrix() * R_Y_I.transpose();  // R_G_Y
    EncoderSample s;
    s.t_ns = g.t_ns - shift_ns;
    const double yaw = std::atan2(R(1, 0), R(0, 0));
    const double pitch = std::asin(std::max(-1.0, std::min(1.0, -R(2, 0))));
    s.angles_rad(0) = yaw + encoder.sigma_rad * rng.Normal();
    s.angles_rad(1) =
        encoder.kind == EncoderSimConfig::Kind::kPanTilt ? pitch + encoder.sigma_rad * rng.Normal() : 0.0;
    out.push_back(s);
  }
  return out;
}

std::string EncoderCsvPath(EncoderSimConfig::Kind kind) {
  switch (kind) {
    case EncoderSimConfig::Kind::kNone: return "";
    case EncoderSimConfig::Kind::kWheel: return kWheelCsvPath;
    case EncoderSimConfig::Kind::kPanTilt: return kPanTiltCsvPath;
  }
  return "";
}

}  // namespace sim
}  // namespace tdvio

#include "lcm/node_report.h"

#include <optional>

#include "tdvio/core/constants.h"
#include "tdvio/io/kalibr.h"
#include "pipeline/streamed_replay.h"

namespace tdvio {

void PrintNodeReport(std::ostream& os, const LcmNode& node, const StreamingEstimator& estimator) {
  const LcmNodeCounters& c = node.counters();
  os << "lcm: received " << c.imu_received << " IMU, " << c.images_received << " image and "
     << c.features_received << " features messages; skipped by decoding: "
     << c.decode.truncated << " truncated, " << c.decode.wrong_type << " wrong type, "
     << c.decode.wrong_size << " wrong size, " << c.decode.non_finite << " non-finite, "
     << c.decode.bad_encoding << " bad encoding\n";
  os << "lcm: published " << c.estimates_published << " estimates, " << c.imu_rate_published
     << " IMU-rate states (" << c.imu_rate_valid << " valid; largest gap " << c.imu_rate_max_gap_ms
     << " ms), " << c.status_published << " status messages; publish failures "
     << c.publish_failures << ", provider errors " << c.lcm_errors << "; shutdown flush "
     << (c.flushed ? "confirmed" : "NOT confirmed") << " after " << c.flush_ms << " ms\n";
  PrintStreamingStatus(os, estimator.Status());
  const std::optional<StreamOutput> latest = estimator.Latest();
  if (!latest) {
    os << "no estimate\n";
    return;
  }
  const EstimateSnapshot& s = latest->estimate;
  const Eigen::Vector3d rot_deg = s.sigma_phi_C_rad() * kRadToDeg;
  os.precision(6);
  os << "final td: " << 1e3 * s.td_s << " +- " << 1e3 * s.sigma_td_s() << " ms (frame "
     << latest->frame.t_cam_ns << ")\n";
  os << "final T_cam_imu: q_C_I (w x y z) " << s.q_C_I.w() << " " << s.q_C_I.x() << " "
     << s.q_C_I.y() << " " << s.q_C_I.z() << ", p_C_I " << s.p_C_I.transpose()
     << " m; sigmas " << rot_deg.transpose() << " deg, " << 1e3 * s.sigma_p_C_I_m().transpose()
     << " mm\n";
}

void WriteNodeCalibration(const std::string& path, const CameraImuCalibration& initial,
                          const StreamOutput& latest) {
  const EstimateSnapshot& s = latest.estimate;
  CameraImuCalibration c = initial;
  c.q_C_I = s.q_C_I;
  c.p_C_I = s.p_C_I;
  c.td_s = s.td_s;
  WriteKalibrCamchain(path, c, CameraImuSigmas{s.sigma_td_s(), s.sigma_phi_C_rad(),
                                               s.sigma_p_C_I_m()});
}

}  // namespace tdvio

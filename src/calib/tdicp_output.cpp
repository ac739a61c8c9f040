#include "tdvio/calib/tdicp_output.h"

#include <fstream>

#include "tdvio/core/constants.h"
#include "tdvio/core/error.h"
#include "tdvio/io/kalibr.h"
#include "io/json_writer.h"
#include "math/so3.h"

namespace tdvio {
namespace {

// Visitor of an options table (tdvio/core/options_table.h) printing "a.b: value".
class OptionLines {
 public:
  OptionLines(std::ostream* os, std::string prefix) : os_(os), prefix_(std::move(prefix)) {}
  template <class T>
  void Field(const char* key, const T& v, const OptionRange&, const char*) {
    *os_ << prefix_ << key << ": " << (std::is_same_v<T, bool> ? (v ? "true" : "false") : "");
    if constexpr (!std::is_same_v<T, bool>) *os_ << v;
    *os_ << "\n";
  }
  void Angle(const char* key, const double& v_rad, const OptionRange&, const char*) {
    *os_ << prefix_ << key << ": " << v_rad * kRadToDeg << "\n";
  }
  template <class E, class Choices>
  void Choice(const char* key, const E& v, const Choices& choices, const char*) {
    *os_ << prefix_ << key << ": " << ChoiceName(choices, v) << "\n";
  }
  template <class S>
  void Section(const char* key, const S& sub) {
    OptionLines inner(os_, prefix_ + key + ".");
    S::Fields(sub, inner);
  }
  void Require(bool, const char*, const std::string&) {}

 private:
  std::ostream* os_;
  std::string prefix_;
};

void WriteQuaternion(JsonWriter* j, const std::string& key, const Eigen::Quaterniond& q) {
  j->NumberArray(key, {q.x(), q.y(), q.z(), q.w()});
}

}  // namespace

void PrintTdIcpOptions(std::ostream& os, const TdIcpCalibrationOptions& options) {
  OptionLines lines(&os, "");
  TdIcpCalibrationOptions::Fields(options, lines);
}

void WriteTdIcpCamchain(const std::string& path, const TdIcpCalibration& c,
                        const std::string& target_sensor) {
  if (!c.ok) throw InputError("TD-ICP gave no calibration to write to " + path + ": " + c.message);
  CameraImuSigmas sigmas;
  sigmas.td_sigma_s = c.td_sigma_s;
  sigmas.rot_sigma_rad = c.rot_cov_rad2.diagonal().cwiseMax(0.0).cwiseSqrt();
  sigmas.trans_sigma_m.setZero();
  WriteKalibrCamchain(path, c.calib, sigmas);
  std::ofstream f(path, std::ios::app);
  f << "# Written by tdvio_tdicp (TD-ICP, Kelly & Sukhatme 2010): timeshift_cam_imu and the\n"
       "# rotation of T_cam_imu are TD-ICP's estimates (sigmas: timeshift_cam_imu_sigma, and\n"
       "# T_cam_imu_sigma.rot_rad of the right perturbation of R_cam_imu); the translation of\n"
       "# T_cam_imu is the INPUT's, not estimated (T_cam_imu_sigma.trans_m = 0).\n";
  if (c.refinement.ok) {
    f << "# Both refined over the board corners (board.refine_corners; TD-ICP's own timeshift:\n"
         "# " << c.refinement.tdicp_td_s << " s, in tdicp.json).\n";
  }
  if (target_sensor != "imu") {
    f << "# Target sensor: the " << target_sensor << " encoder, not the IMU: the rotation of\n"
         "# T_cam_imu is R_cam_encoder (camera from the encoder's frame) and timeshift_cam_imu\n"
         "# the camera's offset to the encoder's clock (t_encoder = t_cam + shift).\n";
  }
  if (!f) throw InputError("cannot write " + path);
}

void WriteTdIcpJson(std::ostream& os, const TdIcpRunInfo& info,
                    const TdIcpCalibrationOptions& options, const TdIcpCalibration& c) {
  JsonWriter j(&os);
  j.BeginObject();
  j.String("dataset", info.dataset).String("camchain", info.camchain).String("imu", info.imu);
  j.String("source", info.source).String("variant", TdIcpVariantName(options.tdicp.variant));
  j.String("target_sensor", info.target_sensor).String("target_csv", info.target_csv);
  j.Number("injected_shift_s", info.injected_shift_s);
  j.Number("rotation_offset_deg", info.rotation_offset_deg);
  j.Number("max_delay_s", options.tdicp.max_delay_s);
  j.Bool("ok", c.ok).String("message", c.message);
  j.Bool("converged", c.result.converged);
  j.Number("td_s", c.calib.td_s);  // the answer: refined when the refinement answered
  j.Number("td_sigma_s", c.td_sigma_s);
  j.Number("tdicp_td_s", c.ok ? c.result.td_s : c.calib.td_s);  // TD-ICP's own
  j.Number("tdicp_td_sigma_s", c.result.td_sigma_s);
  j.Number("tau_s", c.result.tau_s);
  j.Number("initial_tau_s", c.result.initial_tau_s);
  j.Number("cross_correlation_td_s", -c.result.cross_correlation_tau_s);
  WriteQuaternion(&j, "q_C_I_xyzw", c.calib.q_C_I);
  const Eigen::Vector3d rs = c.rot_cov_rad2.diagonal().cwiseMax(0.0).cwiseSqrt();
  j.NumberArray("rotation_sigma_deg", {rs.x() * kRadToDeg, rs.y() * kRadToDeg, rs.z() * kRadToDeg});
  j.Number("rotation_change_deg", c.rotation_change_deg);
  j.NumberArray("gyro_bias_rad_s", {c.gyro_bias_rad_s.x(), c.gyro_bias_rad_s.y(), c.gyro_bias_rad_s.z()});
  j.Bool("bias_from_rest", c.bias_from_rest);
  j.NumberArray("rate_bias_rad_s", {c.rate_bias_rad_s.x(), c.rate_bias_rad_s.y(), c.rate_bias_rad_s.z()});
  j.Integer("window_start_ns", c.window_start_ns).Integer("window_end_ns", c.window_end_ns);
  j.Integer("frames_in_window", c.frames_in_window).Integer("frames_used", c.frames_used);
  if (options.source == TdIcpSource::kTracks) {
    j.Integer("keyframes", c.keyframes).Integer("chains", c.chains);
    j.Integer("steps_essential", c.steps_essential).Integer("steps_rotation_only", c.steps_rotation_only);
  }
  j.BeginObject("corner_refinement");
  j.Bool("ran", c.refinement.ran).Bool("ok", c.refinement.ok).String("message", c.refinement.message);
  j.Number("td_s", c.refinement.td_s).Number("td_sigma_s", c.refinement.td_sigma_s);
  j.Number("rotation_change_deg", c.refinement.rotation_change_deg);
  j.Integer("frames", c.refinement.frames).Integer("corners", c.refinement.corners);
  j.Integer("outer_iterations", c.refinement.outer_iterations);
  j.Integer("solver_iterations", c.refinement.solver_iterations);
  j.Number("rms_px", c.refinement.rms_px).Number("wall_s", c.refinement.wall_s);
  j.EndObject();
  j.Integer("imu_samples", c.imu_samples);
  j.Number("source_rotation_deg", c.source_rotation_rad * kRadToDeg);
  j.Integer("iterations", c.result.iterations);
  j.Integer("pairs", c.result.pairs).Integer("inliers", c.result.inliers);
  j.Number("residual_rms_deg", c.result.residual_rms_rad * kRadToDeg);
  j.Number("curves_wall_s", c.curves_wall_s);
  j.Number("registration_wall_s", c.result.wall_s);
  j.Number("wall_s", c.wall_s);
  j.BeginArray("history");
  for (const TdIcpIteration& it : c.result.history) {
    j.BeginObject();
    j.Number("tau_s", it.tau_s).Number("td_s", -it.tau_s);
    WriteQuaternion(&j, "q_C_I_xyzw", it.q_S_D);
    j.Number("search_window_s", it.search_window_s);
    j.Integer("pairs", it.pairs).Integer("inliers", it.inliers);
    j.Number("residual_rms_deg", it.residual_rms_rad * kRadToDeg);
    j.EndObject();
  }
  j.EndArray();
  j.EndObject();
  os << "\n";
}

}  // namespace tdvio

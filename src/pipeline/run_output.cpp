#include "pipeline/run_output.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <ostream>

#include "tdvio/core/constants.h"
#include "tdvio/core/error.h"
#include "tdvio/core/time.h"
#include "tdvio/io/kalibr.h"
#include "tdvio/io/tum.h"
#include "io/csv.h"
#include "io/json_writer.h"

namespace tdvio {

namespace {


std::ofstream OpenOrThrow(const std::string& path) {
  std::ofstream f(path);
  if (!f) throw InputError(path + ": cannot open for writing");
  return f;
}

void CheckWritten(const std::ofstream& f, const std::string& path) {
  if (!f) throw InputError(path + ": write failed");
}

CameraImuCalibration FinalCalibration(const CameraImuCalibration& initial,
                                      const ReplayResult& result) {
  CameraImuCalibration c = initial;
  if (!result.records.empty()) {
    const EstimateSnapshot& s = result.records.back().estimate;
    c.q_C_I = s.q_C_I;
    c.p_C_I = s.p_C_I;
    c.td_s = s.td_s;
  }
  return c;
}

}  // namespace

void WriteTrajectoryTum(const std::string& path, const ReplayResult& result) {
  Trajectory trajectory;
  trajectory.reserve(result.records.size());
  for (const ReplayRecord& r : result.records) {
    // Results the estimator returns together (frames held while the MSCKF's coarse td
    // search waits for IMU data) carry the same estimate, the state after the last: one
    // pose per stamp.
    if (!trajectory.empty() && r.estimate.t_ns <= trajectory.back().t_ns) continue;
    trajectory.push_back(StampedPose{r.estimate.t_ns, r.estimate.p_G_I, r.estimate.q_G_I});
  }
  WriteTumTrajectory(path, trajectory);
}

void WriteTdCsv(const std::string& path, const ReplayResult& result) {
  std::ofstream f = OpenOrThrow(path);
  f << "#t_ns,td_s,td_sigma_s,identifiability\n";
  char buf[160];
  for (const ReplayRecord& r : result.records) {
    std::snprintf(buf, sizeof(buf), "%lld,%.9e,%.9e,%s\n", static_cast<long long>(r.estimate.t_ns),
                  r.estimate.td_s, r.estimate.sigma_td_s(), IdentifiabilityName(r.identifiability));
    f << buf;
  }
  CheckWritten(f, path);
}

void WriteExtrinsicsCsv(const std::string& path, const ReplayResult& result) {
  std::ofstream f = OpenOrThrow(path);
  f << "#t_ns,qx,qy,qz,qw,px_m,py_m,pz_m,sigma_rx_rad,sigma_ry_rad,sigma_rz_rad,"
       "sigma_px_m,sigma_py_m,sigma_pz_m\n";
  char buf[512];
  for (const ReplayRecord& r : result.records) {
    const EstimateSnapshot& s = r.estimate;
    std::snprintf(buf, sizeof(buf),
                  "%lld,%.12f,%.12f,%.12f,%.12f,%.9f,%.9f,%.9f,%.6e,%.6e,%.6e,%.6e,%.6e,%.6e\n",
                  static_cast<long long>(s.t_ns), s.q_C_I.x(), s.q_C_I.y(), s.q_C_I.z(),
                  s.q_C_I.w(), s.p_C_I.x(), s.p_C_I.y(), s.p_C_I.z(), s.sigma_phi_C_rad().x(),
                  s.sigma_phi_C_rad().y(), s.sigma_phi_C_rad().z(), s.sigma_p_C_I_m().x(),
                  s.sigma_p_C_I_m().y(), s.sigma_p_C_I_m().z());
    f << buf;
  }
  CheckWritten(f, path);
}

void WriteCalibrationYaml(const std::string& path, const CameraImuCalibration& initial,
                          const ReplayResult& result) {
  std::optional<CameraImuSigmas> sigmas;
  if (!result.records.empty()) {
    const EstimateSnapshot& s = result.records.back().estimate;
    sigmas = CameraImuSigmas{s.sigma_td_s(), s.sigma_phi_C_rad(), s.sigma_p_C_I_m()};
  }
  WriteKalibrCamchain(path, FinalCalibration(initial, result), sigmas);
}

void WriteSummaryJson(const std::string& path, const RunInfo& info, const Dataset& dataset,
                      const ReplayResult& result) {
  std::ofstream f = OpenOrThrow(path);
  JsonWriter w(&f);
  const bool have = !result.records.empty();
  const EstimateSnapshot s = have ? result.records.back().estimate : EstimateSnapshot{};
  w.BeginObject();
  const std::string diagnosis = DiagnoseRun(result);
  w.String("status", result.stopped ? "stopped"
                     : !have        ? "no_estimate"
                     : diagnosis.empty() ? "ok" : "lost_track");
  if (!diagnosis.empty()) w.String("diagnosis", diagnosis);
  const std::vector<std::string> warnings = RunWarnings(result);
  w.BeginArray("warnings");
  for (const std::string& m : warnings) w.String(m);
  w.EndArray();
  if (result.stopped) w.String("stop_reason", result.stop_reason);
  w.BeginObject("health");
  w.Bool("lost_at_end", result.health.lost);
  w.Integer("losses", result.health.losses);
  w.Integer("recoveries", result.health.recoveries);
  w.Number("first_loss_t_s", result.health.losses > 0
                                 ? DtSeconds(result.health.first_lost_t_ns, result.t0_ns)
                                 : std::nan(""));
  if (result.health.losses > 0) w.String("last_reason", result.health.reason);
  w.EndObject();
  // Whether the motion revealed td (times from the first IMU sample).
  w.BeginObject("identifiability");
  w.String("final", result.identifiability.empty()
                        ? "none"
                        : IdentifiabilityName(result.identifiability.back().status));
  w.Number("td_variance_reduction_last_window", result.identifiability_td_variance_reduction);
  w.BeginArray("segments");
  for (const IdentifiabilitySegment& g : result.identifiability) {
    w.BeginObject();
    w.Number("start_s", DtSeconds(g.start_t_ns, result.t0_ns));
    w.Number("end_s", DtSeconds(g.end_t_ns, result.t0_ns));
    w.String("status", IdentifiabilityName(g.status));
    w.String("reason", g.reason);
    w.EndObject();
  }
  w.EndArray();
  w.EndObject();
  w.Number("td_s", have ? s.td_s : std::nan(""));
  w.Number("td_sigma_s", have ? s.sigma_td_s() : std::nan(""));
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = s.q_C_I.toRotationMatrix();
  T.translation() = s.p_C_I;
  std::vector<double> rows;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) rows.push_back(have ? T.matrix()(r, c) : std::nan(""));
  w.NumberArray("T_cam_imu", rows);
  w.NumberArray("T_cam_imu_sigma_rot_rad",
                {s.sigma_phi_C_rad().x(), s.sigma_phi_C_rad().y(), s.sigma_phi_C_rad().z()});
  w.NumberArray("T_cam_imu_sigma_trans_m",
                {s.sigma_p_C_I_m().x(), s.sigma_p_C_I_m().y(), s.sigma_p_C_I_m().z()});
  const EstimatorCounters& c = result.counters;
  w.Integer("frames_total", static_cast<long long>(dataset.frames.size()));
  w.Integer("frames_used", c.frames_used);
  w.Integer("frames_no_update", c.frames_no_update);
  w.Integer("frames_held", c.frames_held);
  w.Integer("frames_dropped", c.frames_dropped);
  w.Integer("frames_not_initialized", c.frames_not_initialized);
  w.Integer("observations_used", c.observations.used);
  w.Integer("observations_rejected", c.observations.rejected());
  w.BeginObject("observations_rejected_by_reason");
  w.Integer("unknown_landmark", c.observations.unknown_landmark);
  w.Integer("non_finite", c.observations.non_finite);
  w.Integer("behind_camera", c.observations.behind_camera);
  w.Integer("pnp_outlier", c.observations.pnp_outlier);
  w.Integer("gated", c.observations.gated);
  w.Integer("unused_track", c.observations.unused_track);
  w.EndObject();
  w.Integer("msckf_tracks", c.msckf.tracks);
  w.Integer("msckf_tracks_used", c.msckf.tracks_used);
  w.Integer("msckf_tracks_gated", c.msckf.gated);
  w.Integer("msckf_tracks_triangulation_failed", c.msckf.triangulation_failed);
  w.Integer("imu_accepted", c.imu_accepted);
  w.Integer("imu_rejected", c.imu_rejected_out_of_order + c.imu_rejected_non_finite);
  w.Integer("imu_gaps", c.imu_gaps);
  w.Integer("input_lines_skipped", dataset.report.total_skipped());
  w.Number("wall_s", result.wall_s);
  w.Number("data_s", result.data_s);
  w.Number("realtime_factor", result.wall_s > 0 ? result.data_s / result.wall_s : 0.0);
  w.BeginObject("inputs");
  w.String("dataset", info.dataset).String("camchain", info.camchain).String("imu", info.imu);
  w.String("config", info.config).String("mode", info.mode);
  w.String("landmark_frame", info.landmark_frame).String("init", info.init);
  w.Number("injected_shift_s", info.injected_shift_s);
  w.EndObject();
  if (info.bootstrap) {
    const RunBootstrap& b = *info.bootstrap;
    w.BeginObject("bootstrap");
    w.String("method", b.method).String("source", b.source).Bool("ok", b.ok);
    w.String("message", b.message);
    w.Number("td_s", b.td_s).Number("td_sigma_s", b.td_sigma_s);
    w.Number("rotation_change_deg", b.rotation_change_deg);
    w.NumberArray("window_s", {b.window_start_s, b.window_end_s});
    w.Integer("iterations", b.iterations).Number("wall_s", b.wall_s);
    w.Number("prior_inflation", b.prior_inflation);
    w.Number("td_prior_sigma_s", b.td_prior_sigma_s);
    w.Number("rotation_prior_sigma_deg", b.rotation_prior_sigma_deg);
    w.EndObject();
  }
  w.EndObject();
  CheckWritten(f, path);
}

// timing.csv: the backend's wall time per processed camera frame (FrameResult::update_wall_ms:
// the mode's update work, excluding propagation and the front end), then the same work's
// thread CPU time (FrameResult::update_cpu_ms; robust to other processes' load), then what
// the MSCKF update did: tracks examined, rows after compression, linearisations.
void WriteTimingCsv(const std::string& path, const ReplayResult& result) {
  std::ofstream f = OpenOrThrow(path);
  f << "#t_ns,backend_ms,backend_cpu_ms,tracks,rows,linearisations\n";
  char buf[128];
  for (const FrameResult& r : result.frames) {
    if (!IsProcessed(r.status)) continue;
    std::snprintf(buf, sizeof(buf), "%lld,%.4f,%.4f,%lld,%lld,%d\n",
                  static_cast<long long>(r.t_imu_ns), r.update_wall_ms, r.update_cpu_ms,
                  static_cast<long long>(r.msckf.tracks),
                  static_cast<long long>(r.msckf.rows_after_compression), r.linearisations);
    f << buf;
  }
  CheckWritten(f, path);
}

void WriteRunOutputs(const std::string& dir, const RunInfo& info, const Dataset& dataset,
                     const CameraImuCalibration& initial, const ReplayResult& result) {
  csv::MakeDirectories(dir);
  WriteTrajectoryTum(dir + "/trajectory_tum.txt", result);
  WriteTdCsv(dir + "/td.csv", result);
  WriteExtrinsicsCsv(dir + "/extrinsics.csv", result);
  WriteCalibrationYaml(dir + "/calibration.yaml", initial, result);
  WriteSummaryJson(dir + "/summary.json", info, dataset, result);
  WriteTimingCsv(dir + "/timing.csv", result);
  if (info.mode == "slam") WriteLandmarksCsv(dir + "/landmarks_estimated.csv", result);
}

void WriteLandmarksCsv(const std::string& path, const ReplayResult& result) {
  std::ofstream f(path);
  if (!f) throw InputError(path + ": cannot open for writing");
  f << "feature_id,x_m,y_m,z_m,sigma_x_m,sigma_y_m,sigma_z_m\n";
  f << std::setprecision(9);
  for (const LandmarkEstimate& l : result.landmarks) {
    const Eigen::Vector3d s = l.sigma_m();
    f << l.feature_id << "," << l.p_G_f.x() << "," << l.p_G_f.y() << "," << l.p_G_f.z() << ","
      << s.x() << "," << s.y() << "," << s.z() << "\n";
  }
  if (!f) throw InputError(path + ": write failed");
}

namespace {

// "identifiability of td: identifiable; 2.0-5.1 s degenerate (no rotation), ..." (the
// segments that were not identifiable, times from the first IMU sample).
void PrintIdentifiability(std::ostream& os, const ReplayResult& result) {
  if (result.identifiability.empty()) {
    os << "identifiability of td: not judged (less than identifiability.window_s of IMU data)\n";
    return;
  }
  double judged_s = 0, good_s = 0;
  for (const IdentifiabilitySegment& g : result.identifiability) {
    const double d = NsToSeconds(g.end_t_ns - g.start_t_ns);
    judged_s += d;
    if (g.status == Identifiability::kIdentifiable) good_s += d;
  }
  os << std::fixed << "identifiability of td: "
     << IdentifiabilityName(result.identifiability.back().status)
     << " at the end; identifiable over " << std::setprecision(1) << good_s << " of " << judged_s
     << " s judged";
  int shown = 0;
  for (const IdentifiabilitySegment& g : result.identifiability) {
    if (g.status == Identifiability::kIdentifiable || NsToSeconds(g.end_t_ns - g.start_t_ns) < 0.5) {
      continue;
    }
    if (shown++ == 4) {
      os << "; ...";
      break;
    }
    os << (shown == 1 ? ": " : "; ") << DtSeconds(g.start_t_ns, result.t0_ns) << "-"
       << DtSeconds(g.end_t_ns, result.t0_ns) << " s " << IdentifiabilityName(g.status) << " ("
       << g.reason << ")";
  }
  const double gain = result.identifiability_td_variance_reduction;
  if (std::isfinite(gain)) {
    os << std::setprecision(0) << "; the filter removed " << 100.0 * gain
       << " % of td's variance over the last window";
  }
  os << std::setprecision(3) << "\n";
}

}  // namespace

void PrintRunSummary(std::ostream& os, const Dataset& dataset, const ReplayResult& result) {
  const EstimatorCounters& c = result.counters;
  os << "\n=== tdvio summary ===\n";
  if (result.stopped) os << "STOPPED: " << result.stop_reason << "\n";
  if (result.records.empty()) {
    os << "no estimate: the filter never initialised\n";
    PrintIdentifiability(os, result);
  } else {
    const EstimateSnapshot& s = result.records.back().estimate;
    os << std::fixed << std::setprecision(3);
    os << "td (t_imu = t_cam + td): " << 1e3 * s.td_s << " ± " << 1e3 * s.sigma_td_s() << " ms\n";
    const Eigen::Matrix3d R = s.q_C_I.toRotationMatrix();
    os << "T_cam_imu:\n" << std::setprecision(6);
    for (int r = 0; r < 3; ++r) {
      os << "  [" << R(r, 0) << ", " << R(r, 1) << ", " << R(r, 2) << ", " << s.p_C_I(r) << "]\n";
    }
    os << "  [0, 0, 0, 1]\n" << std::setprecision(3);
    os << "  rotation sigma [deg]: " << kRadToDeg * s.sigma_phi_C_rad().transpose() << "\n";
    os << "  translation sigma [mm]: " << 1e3 * s.sigma_p_C_I_m().transpose() << "\n";
    PrintIdentifiability(os, result);
  }
  os << "frames: " << dataset.frames.size() << " in dataset, " << c.frames_used << " used, "
     << c.frames_held << " held for the first update, " << c.frames_no_update
     << " without update, " << c.frames_dropped << " dropped, "
     << c.frames_not_initialized << " before initialisation\n";
  for (const auto& m : result.frame_messages) {
    os << "  " << m.second << "x " << m.first << "\n";
  }
  os << "observations: " << c.observations.used << " used, " << c.observations.rejected()
     << " rejected (" << c.observations.gated << " by the chi-square gate, "
     << c.observations.pnp_outlier << " inconsistent with the frame's RANSAC-PnP pose, "
     << c.observations.unknown_landmark << " unknown landmark, " << c.observations.non_finite
     << " non-finite, " << c.observations.behind_camera << " behind the camera)\n";
  if (c.msckf.tracks > 0) {
    os << "msckf: " << c.observations.unused_track << " observations in unused tracks; "
       << c.msckf.Summary() << "\n";
  }
  os << "imu: " << c.imu_accepted << " used, "
     << c.imu_rejected_out_of_order + c.imu_rejected_non_finite << " rejected, " << c.imu_gaps
     << " gaps\n";
  if (dataset.report.total_skipped() > 0) {
    os << "input: " << dataset.report.total_skipped() << " malformed lines skipped (see above)\n";
  }
  const std::string diagnosis = DiagnoseRun(result);
  if (!diagnosis.empty() && !result.stopped) os << "WARNING: " << diagnosis << "\n";
  for (const std::string& m : RunWarnings(result)) os << "warning: " << m << "\n";
  os << std::setprecision(2) << "wall " << result.wall_s << " s for " << result.data_s
     << " s of data: " << (result.wall_s > 0 ? result.data_s / result.wall_s : 0.0)
     << "x real time\n";
}

}  // namespace tdvio

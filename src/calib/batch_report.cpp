#include "tdvio/calib/batch_report.h"

#include <fstream>
#include <iomanip>

#include "tdvio/core/constants.h"
#include "tdvio/core/error.h"
#include "tdvio/io/kalibr.h"
#include "io/json_writer.h"

namespace tdvio {

namespace {

void PrintStats(std::ostream& os, const char* what, const BatchResidualStats& s, const char* unit) {
  os << "  " << what << ": " << s.count << " residuals, mean " << s.mean << " " << unit
     << ", rms " << s.rms << ", median " << s.median << ", p95 " << s.p95 << ", max " << s.max;
  if (s.std_uv.squaredNorm() > 0) {
    os << "; per axis mean (" << s.mean_uv.x() << ", " << s.mean_uv.y() << "), std ("
       << s.std_uv.x() << ", " << s.std_uv.y() << ") " << unit;
  }
  if (s.outliers > 0) os << "; " << s.outliers << " above the outlier threshold";
  os << "\n";
}

void WriteStats(JsonWriter* w, const std::string& key, const BatchResidualStats& s) {
  w->BeginObject(key);
  w->Integer("count", s.count);
  w->Number("mean", s.mean);
  w->Number("rms", s.rms);
  w->Number("median", s.median);
  w->Number("p95", s.p95);
  w->Number("max", s.max);
  w->NumberArray("mean_uv", {s.mean_uv.x(), s.mean_uv.y()});
  w->NumberArray("std_uv", {s.std_uv.x(), s.std_uv.y()});
  w->Integer("outliers", s.outliers);
  w->EndObject();
}

}  // namespace

void PrintBatchReport(std::ostream& os, const BatchCalibrationResult& r) {
  const auto old = os.precision(6);
  os << "batch calibration: " << r.frames_used << " frames (" << r.frames_skipped
     << " left out), " << r.corners_used << " corners, " << r.solves << " solves, "
     << r.iterations << " iterations, " << (r.converged ? "converged" : "NOT converged") << " ("
     << r.message << ")\n";
  os << "cost " << r.cost_seed << " -> " << r.cost_final << ", reduced chi2 " << r.reduced_chi2
     << "\nresiduals (Kalibr's report):\n";
  PrintStats(os, "cam0 reprojection at the seed", r.reprojection_seed, "px");
  PrintStats(os, "cam0 reprojection", r.reprojection, "px");
  const bool spline = r.motion == BatchMotionModel::kSpline;
  if (spline) {
    os << "  motion: spline of order " << r.spline_order << ", " << r.spline_pose_knots
       << " pose knots (" << r.spline_knots_per_s << "/s), " << r.spline_bias_knots
       << " bias knots (" << r.spline_bias_knots_per_s << "/s)\n";
  }
  PrintStats(os, spline ? "IMU samples (whitened gyro + accelerometer, 6 dof)"
                        : "IMU preintegration (whitened, 9 dof)",
             r.imu, "sigma");
  const Eigen::Isometry3d T = r.calib.T_C_I();
  os << std::setprecision(9) << "T_cam_imu:\n" << T.matrix() << "\n" << std::setprecision(6);
  os << "timeshift_cam_imu (t_imu = t_cam + td): " << r.calib.td_s * 1e3 << " ms";
  if (r.covariance_ok) os << " +- " << r.sigmas.td_sigma_s * 1e3 << " ms";
  os << "\n";
  if (r.covariance_ok) {
    os << "sigmas: rotation (" << (r.sigmas.rot_sigma_rad * kRadToDeg).transpose()
       << ") deg, translation (" << (r.sigmas.trans_sigma_m * 1e3).transpose() << ") mm\n";
  }
  const Eigen::Isometry3d dT = r.seed_calib.T_C_I().inverse() * T;
  os << "moved from the seed: td " << (r.calib.td_s - r.seed_calib.td_s) * 1e3
     << " ms, rotation " << Eigen::AngleAxisd(dT.linear()).angle() * kRadToDeg
     << " deg, p_C_I " << (r.calib.p_C_I - r.seed_calib.p_C_I).norm() * 1e3 << " mm\n";
  os << "gravity in the board frame: " << r.g_B.transpose() << " m/s^2\n";
  if (r.imu_model != BatchImuModel::kCalibrated) {
    const ImuIntrinsicsVector& x = r.imu_intrinsics;
    const ImuIntrinsicsVector& e = r.imu_intrinsics_sigma;
    os << "IMU model " << ChoiceName(kBatchImuModelChoices, r.imu_model)
       << " (value +- sigma):\n  S_g (w = (I + S_g) w_m - bg), 1e-3:";
    for (int i = 0; i < 9; ++i) os << " " << 1e3 * x[i] << "+-" << 1e3 * e[i];
    os << "\n  S_a (upper: 00 01 02 11 12 22), 1e-3:";
    for (int i = 9; i < 15; ++i) os << " " << 1e3 * x[i] << "+-" << 1e3 * e[i];
    if (r.imu_model == BatchImuModel::kScaleMisalignmentSizeEffect) {
      os << "\n  r_y, r_z (accelerometer positions from the x one) [mm]:";
      for (int i = 15; i < 21; ++i) os << " " << 1e3 * x[i] << "+-" << 1e3 * e[i];
    }
    os << "\n";
  }
  os << "wall " << r.wall_s << " s (solves " << r.solve_s << " s, covariance " << r.covariance_s
     << " s)\n";
  os.precision(old);
}

void WriteBatchCalibrationYaml(const std::string& path, const BatchCalibrationResult& r) {
  std::optional<CameraImuSigmas> sigmas;
  if (r.covariance_ok) sigmas = r.sigmas;
  WriteKalibrCamchain(path, r.calib, sigmas);
}

void WriteBatchSummaryJson(const std::string& path, const BatchCalibrationResult& r) {
  std::ofstream f(path);
  if (!f) throw InputError(path + ": cannot be written");
  JsonWriter w(&f);
  w.BeginObject();
  w.Number("td_s", r.calib.td_s);
  w.Number("td_sigma_s", r.sigmas.td_sigma_s);
  const Eigen::Matrix4d T = r.calib.T_C_I().matrix();
  std::vector<double> t;
  for (int i = 0; i < 4; ++i) for (int j = 0; j < 4; ++j) t.push_back(T(i, j));
  w.NumberArray("T_cam_imu", t);
  w.NumberArray("rot_sigma_rad", {r.sigmas.rot_sigma_rad.x(), r.sigmas.rot_sigma_rad.y(),
                                  r.sigmas.rot_sigma_rad.z()});
  w.NumberArray("trans_sigma_m", {r.sigmas.trans_sigma_m.x(), r.sigmas.trans_sigma_m.y(),
                                  r.sigmas.trans_sigma_m.z()});
  std::vector<double> c(r.covariance.data(), r.covariance.data() + 49);
  w.NumberArray("covariance_phi_p_td", c);
  w.Bool("covariance_ok", r.covariance_ok);
  w.NumberArray("g_B", {r.g_B.x(), r.g_B.y(), r.g_B.z()});
  w.String("imu_model", ChoiceName(kBatchImuModelChoices, r.imu_model));
  w.String("motion", ChoiceName(kBatchMotionModelChoices, r.motion));
  if (r.motion == BatchMotionModel::kSpline) {
    w.Integer("spline_order", r.spline_order);
    w.Number("spline_knots_per_s", r.spline_knots_per_s);
    w.Number("spline_bias_knots_per_s", r.spline_bias_knots_per_s);
    w.Integer("spline_pose_knots", r.spline_pose_knots);
    w.Integer("spline_bias_knots", r.spline_bias_knots);
  }
  w.NumberArray("imu_intrinsics",
                std::vector<double>(r.imu_intrinsics.data(), r.imu_intrinsics.data() + kImuIntrinsicsDim));
  w.NumberArray("imu_intrinsics_sigma",
                std::vector<double>(r.imu_intrinsics_sigma.data(),
                                    r.imu_intrinsics_sigma.data() + kImuIntrinsicsDim));
  WriteStats(&w, "reprojection_seed_px", r.reprojection_seed);
  WriteStats(&w, "reprojection_px", r.reprojection);
  WriteStats(&w, "imu_whitened", r.imu);
  w.Integer("frames_used", r.frames_used);
  w.Integer("frames_skipped", r.frames_skipped);
  w.Integer("corners_used", r.corners_used);
  w.Integer("solves", r.solves);
  w.Integer("iterations", r.iterations);
  w.Number("cost_seed", r.cost_seed);
  w.Number("cost_final", r.cost_final);
  w.Number("reduced_chi2", r.reduced_chi2);
  w.Bool("converged", r.converged);
  w.Number("wall_s", r.wall_s);
  w.Number("solve_s", r.solve_s);
  w.Number("covariance_s", r.covariance_s);
  w.EndObject();
  f << "\n";
  if (!f) throw InputError(path + ": write failed");
}

BatchSeed BatchSeedFromFilter(const CameraImuCalibration& intrinsics_of,
                              const std::vector<EstimateSnapshot>& states) {
  BatchSeed seed;
  seed.source = "filter";
  seed.calib = intrinsics_of;
  const EstimateSnapshot* last = nullptr;
  for (const EstimateSnapshot& s : states) {
    if (s.imu_estimated) last = &s;
  }
  if (last == nullptr) throw InputError("filter seed: the filter estimated no state");
  seed.calib.q_C_I = last->q_C_I;
  seed.calib.p_C_I = last->p_C_I;
  seed.calib.td_s = last->td_s;
  const Eigen::Matrix3d R_B_G = last->has_board ? Eigen::Matrix3d(last->R_G_B.transpose())
                                                : Eigen::Matrix3d::Identity();
  seed.g_B = R_B_G * Eigen::Vector3d(0, 0, -1);
  for (const EstimateSnapshot& s : states) {
    if (!s.imu_estimated) continue;
    if (!seed.trajectory.empty() && s.t_ns <= seed.trajectory.back().t_ns) continue;
    BatchSeedState x;
    x.t_ns = s.t_ns;
    x.q_B_I = Eigen::Quaterniond(R_B_G * s.q_G_I.toRotationMatrix()).normalized();
    x.p_B_I = R_B_G * s.p_G_I;
    x.v_B_I = R_B_G * s.v_G_I;
    x.bg_rad_s = s.bg_rad_s;
    x.ba_mps2 = s.ba_mps2;
    seed.trajectory.push_back(x);
  }
  return seed;
}

}  // namespace tdvio

// What a replay writes to its output folder (README, "Tools"):
//   trajectory_tum.txt  IMU poses T_G_I at the state times (TUM: t_s tx ty tz qx qy qz qw)
//   td.csv              t_ns,td_s,td_sigma_s (t_ns: IMU time of the state)
//   extrinsics.csv      t_ns, q_C_I (x y z w), p_C_I, rotation sigmas [rad], translation sigmas [m]
//   calibration.yaml    Kalibr camchain keys (T_cam_imu, timeshift_cam_imu, ...) + sigmas
//   landmarks_estimated.csv  (mode slam) feature_id, p_G_f [m], its sigmas [m]: the final
//                       SLAM landmarks
//   summary.json        td_s, td_sigma_s, T_cam_imu (4x4 row-major), frames_used,
//                       observations_rejected, wall_s, and the rest of the run's counts
// Every writer throws InputError naming the file when it cannot be written.
#pragma once

#include <optional>
#include <string>

#include "tdvio/core/calibration.h"
#include "tdvio/io/dataset.h"
#include "pipeline/replay.h"

namespace tdvio {

/// A bootstrap of the initial calibration before the replay (tdvio_replay --bootstrap), for
/// summary.json's `bootstrap` block.
struct RunBootstrap {
  std::string method;            ///< "tdicp"
  std::string source;            ///< "board" | "tracks"
  bool ok = false;               ///< false: the configured guess was used
  std::string message;           ///< which window, or why not
  double td_s = 0, td_sigma_s = 0;
  double rotation_change_deg = 0;
  double window_start_s = 0, window_end_s = 0;  ///< after the first frame
  int iterations = 0;
  double wall_s = 0;
  double td_prior_sigma_s = 0, rotation_prior_sigma_deg = 0;  ///< the filter's priors
  double prior_inflation = 0;
};

/// Describes the run for summary.json (what was replayed, with which inputs).
struct RunInfo {
  std::string dataset, camchain, imu, config, mode, landmark_frame, init;
  double injected_shift_s = 0.0;  ///< shift added to every camera stamp (0: none)
  std::optional<RunBootstrap> bootstrap;
};

void WriteTrajectoryTum(const std::string& path, const ReplayResult& result);
void WriteTdCsv(const std::string& path, const ReplayResult& result);
void WriteExtrinsicsCsv(const std::string& path, const ReplayResult& result);
/// The final calibration: intrinsics from `initial`, T_C_I and td from the last record.
void WriteCalibrationYaml(const std::string& path, const CameraImuCalibration& initial,
                          const ReplayResult& result);
/// feature_id,x_m,y_m,z_m,sigma_x_m,sigma_y_m,sigma_z_m per landmark of the state at the end.
void WriteLandmarksCsv(const std::string& path, const ReplayResult& result);
void WriteSummaryJson(const std::string& path, const RunInfo& info, const Dataset& dataset,
                      const ReplayResult& result);

/// All of the above into `dir` (created if needed); landmarks_estimated.csv when the run's
/// mode is slam.
void WriteRunOutputs(const std::string& dir, const RunInfo& info, const Dataset& dataset,
                     const CameraImuCalibration& initial, const ReplayResult& result);

/// The human summary printed at the end of a replay: td ± sigma, extrinsics ± sigma,
/// frames and observations used and rejected (and why), wall time, real-time factor.
void PrintRunSummary(std::ostream& os, const Dataset& dataset, const ReplayResult& result);

}  // namespace tdvio

// Trajectory errors against ground truth: association by timestamp, ATE (translation and
// rotation RMSE after alignment) and RPE over a fixed time delta.
//
// ATE: align estimate -> ground truth (tdvio/eval/alignment.h) over the matched positions,
//   e_p,i = |p_gt,i - A(p_est,i)|, e_R,i = |Log(R_gt,i^T R_A R_est,i)|.
// RPE: for matched poses i, j with t_j - t_i ~ delta (est times), relative motions
//   E = T_est,i^-1 T_est,j (after applying the alignment's scale), G = T_gt,i^-1 T_gt,j,
//   error G^-1 E: translation |t|, rotation |Log(R)|.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "tdvio/core/stamped_pose.h"
#include "tdvio/eval/alignment.h"

namespace tdvio {
namespace eval {

struct TrajectoryErrorOptions {
  /// An estimate matches the nearest ground-truth pose within this time [ns].
  int64_t max_time_diff_ns = 10'000'000;
  AlignmentType alignment = AlignmentType::kPosYaw;
  /// RPE time delta [ns]; a pair (i, j) is used when |t_j - t_i - delta| <= max_time_diff_ns.
  int64_t rpe_delta_ns = 1'000'000'000;

  /// "" when valid, else the reason.
  std::string validate() const;
};

struct PoseMatch {
  size_t est_index = 0;
  size_t gt_index = 0;
};

/// For each estimate, the nearest ground-truth pose in time if within max_time_diff_ns.
/// Both trajectories must be sorted by strictly increasing time (InputError otherwise,
/// naming the trajectory and index). A ground-truth pose may match several estimates.
std::vector<PoseMatch> AssociateByTime(const Trajectory& est, const Trajectory& gt,
                                       int64_t max_time_diff_ns);

struct AteResult {
  size_t num_matched = 0;
  Alignment alignment;
  double trans_rmse_m = 0.0;
  double rot_rmse_rad = 0.0;
  std::vector<double> trans_errors_m;   ///< per match, in the order of AssociateByTime
  std::vector<double> rot_errors_rad;
};

/// Throws InputError when the options are invalid, nothing is matched, or the alignment
/// is degenerate (see AlignPositions).
AteResult ComputeAte(const Trajectory& est, const Trajectory& gt,
                     const TrajectoryErrorOptions& options = {});

struct RpeResult {
  size_t num_pairs = 0;
  double trans_rmse_m = 0.0;
  double rot_rmse_rad = 0.0;
};

/// Throws InputError when the options are invalid or no pair spans rpe_delta_ns.
RpeResult ComputeRpe(const Trajectory& est, const Trajectory& gt,
                     const TrajectoryErrorOptions& options = {});

}  // namespace eval
}  // namespace tdvio

#include "tdvio/eval/trajectory_error.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "tdvio/core/error.h"
#include "tdvio/eval/metrics.h"
#include "math/so3.h"

namespace tdvio {
namespace eval {

std::string TrajectoryErrorOptions::validate() const {
  std::ostringstream why;
  if (max_time_diff_ns < 0) {
    why << "max_time_diff_ns must be >= 0 (got " << max_time_diff_ns << ")";
  } else if (rpe_delta_ns <= 0) {
    why << "rpe_delta_ns must be > 0 (got " << rpe_delta_ns << ")";
  }
  return why.str();
}

namespace {

void CheckSorted(const Trajectory& traj, const char* name) {
  for (size_t i = 1; i < traj.size(); ++i) {
    if (traj[i].t_ns <= traj[i - 1].t_ns) {
      throw InputError(std::string("trajectory '") + name + "': timestamps must increase strictly (pose " +
                       std::to_string(i) + " at " + std::to_string(traj[i].t_ns) +
                       " ns after " + std::to_string(traj[i - 1].t_ns) + " ns)");
    }
  }
}

void CheckOptions(const TrajectoryErrorOptions& options) {
  const std::string why = options.validate();
  if (!why.empty()) throw InputError("TrajectoryErrorOptions: " + why);
}

}  // namespace

std::vector<PoseMatch> AssociateByTime(const Trajectory& est, const Trajectory& gt,
                                       int64_t max_time_diff_ns) {
  CheckSorted(est, "estimate");
  CheckSorted(gt, "ground truth");
  std::vector<PoseMatch> out;
  if (gt.empty()) return out;
  for (size_t i = 0; i < est.size(); ++i) {
    const int64_t t = est[i].t_ns;
    auto it = std::lower_bound(gt.begin(), gt.end(), t,
                               [](const StampedPose& p, int64_t v) { return p.t_ns < v; });
    size_t best = gt.size();
    int64_t best_dt = 0;
    auto consider = [&](size_t k) {
      const int64_t dt = std::abs(gt[k].t_ns - t);
      if (best == gt.size() || dt < best_dt) {
        best = k;
        best_dt = dt;
      }
    };
    if (it != gt.end()) consider(static_cast<size_t>(it - gt.begin()));
    if (it != gt.begin()) consider(static_cast<size_t>(it - gt.begin()) - 1);
    if (best != gt.size() && best_dt <= max_time_diff_ns) out.push_back({i, best});
  }
  return out;
}

AteResult ComputeAte(const Trajectory& est, const Trajectory& gt,
                     const TrajectoryErrorOptions& options) {
  CheckOptions(options);
  const std::vector<PoseMatch> matches = AssociateByTime(est, gt, options.max_time_diff_ns);
  if (matches.empty()) {
    throw InputError("ComputeAte: no estimated pose is within " +
                     std::to_string(options.max_time_diff_ns) + " ns of a ground-truth pose");
  }
  std::vector<Eigen::Vector3d> pe, pg;
  for (const auto& m : matches) {
    pe.push_back(est[m.est_index].p_G_I);
    pg.push_back(gt[m.gt_index].p_G_I);
  }
  AteResult r;
  r.num_matched = matches.size();
  r.alignment = AlignPositions(pe, pg, options.alignment);
  for (const auto& m : matches) {
    const Eigen::Vector3d p = r.alignment.Apply(est[m.est_index].p_G_I);
    const Eigen::Quaterniond q = r.alignment.Apply(est[m.est_index].q_G_I);
    r.trans_errors_m.push_back((gt[m.gt_index].p_G_I - p).norm());
    r.rot_errors_rad.push_back(so3::LogQuat(gt[m.gt_index].q_G_I.conjugate() * q).norm());
  }
  r.trans_rmse_m = Rmse(r.trans_errors_m);
  r.rot_rmse_rad = Rmse(r.rot_errors_rad);
  return r;
}

RpeResult ComputeRpe(const Trajectory& est, const Trajectory& gt,
                     const TrajectoryErrorOptions& options) {
  CheckOptions(options);
  const std::vector<PoseMatch> matches = AssociateByTime(est, gt, options.max_time_diff_ns);
  double scale = 1.0;
  if (options.alignment == AlignmentType::kSim3 && matches.size() >= 3) {
    std::vector<Eigen::Vector3d> pe, pg;
    for (const auto& m : matches) {
      pe.push_back(est[m.est_index].p_G_I);
      pg.push_back(gt[m.gt_index].p_G_I);
    }
    scale = AlignUmeyama(pe, pg, true).scale;
  }
  std::vector<double> et, er;
  size_t j = 0;
  for (size_t i = 0; i < matches.size(); ++i) {
    const int64_t ti = est[matches[i].est_index].t_ns;
    const int64_t target = ti + options.rpe_delta_ns;
    if (j <= i) j = i + 1;
    while (j < matches.size() && est[matches[j].est_index].t_ns < target) ++j;
    // Nearest of j-1 and j to the target time.
    size_t k = matches.size();
    int64_t best = 0;
    for (size_t c : {j - 1, j}) {
      if (c <= i || c >= matches.size()) continue;
      const int64_t d = std::abs(est[matches[c].est_index].t_ns - target);
      if (k == matches.size() || d < best) {
        k = c;
        best = d;
      }
    }
    if (k == matches.size() || best > options.max_time_diff_ns) continue;
    const StampedPose& ei = est[matches[i].est_index];
    const StampedPose& ej = est[matches[k].est_index];
    const StampedPose& gi = gt[matches[i].gt_index];
    const StampedPose& gj = gt[matches[k].gt_index];
    // E = T_ei^-1 T_ej, G = T_gi^-1 T_gj, error G^-1 E.
    const Eigen::Quaterniond qE = ei.q_G_I.conjugate() * ej.q_G_I;
    const Eigen::Vector3d tE = ei.q_G_I.conjugate() * (scale * (ej.p_G_I - ei.p_G_I));
    const Eigen::Quaterniond qG = gi.q_G_I.conjugate() * gj.q_G_I;
    const Eigen::Vector3d tG = gi.q_G_I.conjugate() * (gj.p_G_I - gi.p_G_I);
    const Eigen::Quaterniond q_err = qG.conjugate() * qE;
    const Eigen::Vector3d t_err = qG.conjugate() * (tE - tG);
    et.push_back(t_err.norm());
    er.push_back(so3::LogQuat(q_err).norm());
  }
  if (et.empty()) {
    throw InputError("ComputeRpe: no matched pose pair spans " +
                     std::to_string(options.rpe_delta_ns) + " ns (+- " +
                     std::to_string(options.max_time_diff_ns) + " ns)");
  }
  RpeResult r;
  r.num_pairs = et.size();
  r.trans_rmse_m = Rmse(et);
  r.rot_rmse_rad = Rmse(er);
  return r;
}

}  // namespace eval
}  // namespace tdvio

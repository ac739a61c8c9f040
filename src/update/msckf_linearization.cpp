#include "update/msckf_linearization.h"

#include <map>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include "tdvio/core/error.h"
#include "math/so3.h"
#include "state/gauge.h"
#include "update/triangulation.h"

namespace tdvio {

void ApplyObservabilityConstraint(const std::vector<Eigen::Vector3d>& p_G_I_fej,
                                  bool with_extrinsics, const Eigen::Vector3d& p_G_f,
                                  Eigen::MatrixXd* H_x, Eigen::MatrixXd* H_f) {
  // docs/math/msckf.md, "Observability-constrained Jacobians" (Hesch et al. 2014; per
  // track): the minimal (Frobenius) change of the whole row block [H_x | H_f] with
  // [H_x | H_f] N = 0, i.e. H* = H (I - N (N^T N)^-1 N^T).
  const int m = static_cast<int>(p_G_I_fej.size());
  const int nx = 6 * m + (with_extrinsics ? 6 : 0);
  if (H_x->cols() != nx || H_f->cols() != 3 || H_x->rows() != H_f->rows()) {
    throw InputError("ApplyObservabilityConstraint: H_x must have " + std::to_string(nx) +
                     " columns and H_f 3, with equal rows (got " + std::to_string(H_x->cols()) +
                     ", " + std::to_string(H_f->cols()) + ", rows " +
                     std::to_string(H_x->rows()) + "/" + std::to_string(H_f->rows()) + ")");
  }
  Eigen::MatrixXd N_x = Eigen::MatrixXd::Zero(nx, 4);  // extrinsic rows stay 0
  for (int k = 0; k < m; ++k) N_x.middleRows<6>(6 * k) = PoseGaugeRows(p_G_I_fej[k]);
  const Eigen::Matrix<double, 3, 4> N_f = LandmarkGaugeRows(p_G_f);  // at the triangulation
  const Eigen::MatrixXd HN = (*H_x) * N_x + (*H_f) * N_f;  // rows x 4
  const Eigen::Matrix4d NtN = N_x.transpose() * N_x + N_f.transpose() * N_f;
  const Eigen::MatrixXd C = NtN.ldlt().solve(HN.transpose()).transpose();  // H N (N^T N)^-1
  H_x->noalias() -= C * N_x.transpose();
  H_f->noalias() -= C * N_f.transpose();
}

const char* MsckfTrackStatusName(MsckfTrackStatus status) {
  switch (status) {
    case MsckfTrackStatus::kUsed: return "used";
    case MsckfTrackStatus::kTooShort: return "too_short";
    case MsckfTrackStatus::kTriangulationFailed: return "triangulation_failed";
    case MsckfTrackStatus::kProjectionFailed: return "projection_failed";
    case MsckfTrackStatus::kGated: return "gated";
  }
  return "unknown";
}

bool CameraOfClone(const State& state, int64_t t_cam_ns, Eigen::Matrix3d* R_C_G,
                   Eigen::Vector3d* p_G_C) {
  const PoseVariable* c = state.clone(t_cam_ns);
  if (c == nullptr) return false;
  const Extrinsics& ex = state.extrinsics();
  const Eigen::Matrix3d R_G_C = c->R_G_I() * ex.R_C_I().transpose();
  *R_C_G = R_G_C.transpose();
  *p_G_C = c->p_G_I() - R_G_C * ex.p_C_I();
  return true;
}

bool PredictPixel(const CameraModel& camera, const Eigen::Matrix3d& R_G_I,
                  const Eigen::Vector3d& p_G_I, const Eigen::Matrix3d& R_C_I,
                  const Eigen::Vector3d& p_C_I, const Eigen::Vector3d& p_G_f,
                  Eigen::Vector2d* uv_px, Eigen::Matrix<double, 2, 6>* duv_dpose,
                  Eigen::Matrix<double, 2, 6>* duv_dextrinsics,
                  Eigen::Matrix<double, 2, 3>* duv_dpf, double min_depth_m) {
  // Li & Mourikis eq. 23 for an IMU-pose clone; Jacobians: docs/math/msckf.md.
  const Eigen::Vector3d d_G = p_G_f - p_G_I;
  const Eigen::Matrix3d R_I_G = R_G_I.transpose();
  const Eigen::Vector3d p_I = R_I_G * d_G;
  const Eigen::Vector3d p_C = R_C_I * p_I + p_C_I;
  const bool want_jac = duv_dpose || duv_dextrinsics || duv_dpf;
  Eigen::Matrix<double, 2, 3> duv_dpc;
  if (!camera.Project(p_C, uv_px, want_jac ? &duv_dpc : nullptr, min_depth_m)) return false;
  if (!want_jac) return true;
  const Eigen::Matrix<double, 2, 3> duv_dpG = duv_dpc * R_C_I * R_I_G;  // d uv / d p_G_f
  if (duv_dpose) {
    duv_dpose->leftCols<3>() = duv_dpG * so3::Skew(d_G);  // d p_C / d dθ_G
    duv_dpose->rightCols<3>() = -duv_dpG;                 // d p_C / d dp_G_I
  }
  if (duv_dextrinsics) {
    duv_dextrinsics->leftCols<3>() = -duv_dpc * so3::Skew(R_C_I * p_I);  // d p_C / d dφ_C
    duv_dextrinsics->rightCols<3>() = duv_dpc;                          // d p_C / d dp_C_I
  }
  if (duv_dpf) *duv_dpf = duv_dpG;
  return true;
}

MsckfTrackStatus LinearizeTrack(const State& state, const MsckfTrack& track,
                                const CameraModel& camera, const MsckfOptions& options,
                                MsckfJacobians jacobians, MsckfFeatureSystem* system,
                                TriangulationStatus* triangulation_status, MsckfCounters* counts) {
  if (triangulation_status) *triangulation_status = TriangulationStatus::kOk;
  // Usable observations, ordered by frame stamp (= clone key).
  std::map<int64_t, Eigen::Vector2d> obs;  // t_cam_ns -> uv_px
  std::map<int64_t, Eigen::Vector2d> xn;
  for (const MsckfObservation& o : track.observations) {
    if (state.clone(o.t_cam_ns) == nullptr) {
      if (counts) ++counts->observations_without_clone;
      continue;
    }
    if (obs.count(o.t_cam_ns) != 0) {
      if (counts) ++counts->observations_duplicate;
      continue;
    }
    Eigen::Vector2d x;
    if (!o.uv_px.allFinite() || !camera.Undistort(o.uv_px, &x)) {
      if (counts) ++counts->observations_undistort_failed;
      continue;
    }
    obs.emplace(o.t_cam_ns, o.uv_px);
    xn.emplace(o.t_cam_ns, x);
  }
  if (static_cast<int>(obs.size()) < options.min_track_length) return MsckfTrackStatus::kTooShort;

  // Camera poses from the current clones and extrinsics: T_G_C = T_G_I T_I_C.
  const Extrinsics& ex = state.extrinsics();
  const Eigen::Matrix3d R_C_I = ex.R_C_I();
  const Eigen::Vector3d p_C_I = ex.p_C_I();
  std::vector<Eigen::Isometry3d> T_G_C;
  std::vector<Eigen::Vector2d> xs;
  T_G_C.reserve(obs.size());
  xs.reserve(obs.size());
  for (const auto& [t, x] : xn) {
    const PoseVariable* c = state.clone(t);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = c->R_G_I() * R_C_I.transpose();
    T.translation() = c->p_G_I() - T.linear() * p_C_I;
    T_G_C.push_back(T);
    xs.push_back(x);
  }
  const TriangulationResult tri = TriangulatePoint(T_G_C, xs, options.triangulation);
  if (!tri.ok()) {
    if (triangulation_status) *triangulation_status = tri.status;
    return MsckfTrackStatus::kTriangulationFailed;
  }

  const int m = static_cast<int>(obs.size());
  const bool with_ex = ex.estimated();
  const int cols = 6 * m + (with_ex ? 6 : 0);
  system->feature_id = track.feature_id;
  system->clone_keys.clear();
  system->with_extrinsics = with_ex;
  system->p_G_f = tri.p_G_f;
  system->H_x = Eigen::MatrixXd::Zero(2 * m, cols);
  system->H_f.resize(2 * m, 3);
  system->r.resize(2 * m);
  int k = 0;
  for (const auto& [t, uv] : obs) {
    const PoseVariable* c = state.clone(t);
    Eigen::Vector2d uv_hat;
    if (!PredictPixel(camera, c->R_G_I(), c->p_G_I(), R_C_I, p_C_I, tri.p_G_f, &uv_hat,
                      nullptr, nullptr, nullptr, options.triangulation.min_depth_m)) {
      return MsckfTrackStatus::kProjectionFailed;
    }
    // Jacobians at the clone's first estimate (FEJ) or at its current value (current, oc).
    const bool use_fej = jacobians == MsckfJacobians::kFej;
    const Eigen::Matrix3d R_G_I_lin = use_fej ? c->q_G_I_fej().toRotationMatrix() : c->R_G_I();
    const Eigen::Vector3d p_G_I_lin = use_fej ? c->p_G_I_fej() : c->p_G_I();
    Eigen::Vector2d uv_lin;
    Eigen::Matrix<double, 2, 6> J_pose, J_ex;
    Eigen::Matrix<double, 2, 3> J_f;
    if (!PredictPixel(camera, R_G_I_lin, p_G_I_lin, R_C_I, p_C_I, tri.p_G_f, &uv_lin, &J_pose,
                      &J_ex, &J_f, options.triangulation.min_depth_m)) {
      return MsckfTrackStatus::kProjectionFailed;
    }
    system->clone_keys.push_back(t);
    system->r.segment<2>(2 * k) = uv - uv_hat;
    system->H_x.block<2, 6>(2 * k, 6 * k) = J_pose;
    if (with_ex) system->H_x.block<2, 6>(2 * k, 6 * m) = J_ex;
    system->H_f.block<2, 3>(2 * k, 0) = J_f;
    ++k;
  }
  system->H_f_gram = system->H_f.transpose() * system->H_f;
  if (jacobians == MsckfJacobians::kOc) {
    std::vector<Eigen::Vector3d> p_fej;
    p_fej.reserve(m);
    for (int64_t t : system->clone_keys) p_fej.push_back(state.clone(t)->p_G_I_fej());
    ApplyObservabilityConstraint(p_fej, with_ex, tri.p_G_f, &system->H_x, &system->H_f);
  }
  return MsckfTrackStatus::kUsed;
}

}  // namespace tdvio

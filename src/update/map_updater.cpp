#include "update/map_updater.h"

#include <algorithm>

#include <cmath>
#include <limits>
#include <sstream>

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include "tdvio/core/error.h"
#include "core/option_check.h"
#include "math/so3.h"
#include "update/chi2.h"
#include "update/measurement_compression.h"

namespace tdvio {

bool PredictMapObservation(const MapPredictionInput& in, const Eigen::Vector3d& p_m,
                           const CameraModel& camera, double min_depth_m, Eigen::Vector2d* z,
                           MapPointJacobians* J, Eigen::Vector3d* p_C_out) {
  using so3::Skew;
  const Eigen::Matrix3d R_G_I = in.q_G_I.toRotationMatrix();
  const Eigen::Matrix3d R_C_I = in.q_C_I.toRotationMatrix();
  const Eigen::Vector3d p_G = in.board ? Eigen::Vector3d(in.R_G_B * p_m) : p_m;
  const Eigen::Vector3d d_G = p_G - in.p_G_I;
  const Eigen::Vector3d p_I = R_G_I.transpose() * d_G;
  const Eigen::Vector3d p_C = R_C_I * p_I + in.p_C_I;  // eq. 23
  if (p_C_out != nullptr) *p_C_out = p_C;
  Eigen::Matrix<double, 2, 3> dz_dpc;
  if (!(p_C.z() > min_depth_m)) return false;
  if (!camera.Project(p_C, z, J ? &dz_dpc : nullptr, min_depth_m)) return false;
  if (J == nullptr) return true;
  const Eigen::Matrix3d R_C_G = R_C_I * R_G_I.transpose();
  // R_I_G = R_hat_I_G Exp(-dtheta): d p_C / d dtheta = R_C_G [d_G]x  (eq. 26, H_theta).
  J->dz_dtheta_G = dz_dpc * R_C_G * Skew(d_G);
  J->dz_dp_G_I = -dz_dpc * R_C_G;
  // R_C_I = Exp(dphi) R_hat_C_I: d p_C / d dphi = -[R_C_I p_I]x.
  J->dz_dphi_C = -dz_dpc * Skew(R_C_I * p_I);
  J->dz_dp_C_I = dz_dpc;
  // Pose at t + td: dtheta = R_G_I w dtd, dp = v dtd (eq. 26).
  J->dz_dtd = J->dz_dtheta_G * (R_G_I * in.w_I_rad_s) + J->dz_dp_G_I * in.v_G_I;
  if (in.board) {
    // p_G = Exp(db) R_hat_G_B p_B: d p_G / d db = -[p_G]x (columns x, y).
    J->dz_dboard = (dz_dpc * R_C_G * (-Skew(p_G))).leftCols<2>();
  } else {
    J->dz_dboard.setZero();
  }
  return true;
}

std::string MapUpdaterOptions::validate() const { return CheckOptions(*this); }

MapUpdater::MapUpdater(const MapUpdaterOptions& options, const CameraIntrinsics& intrinsics)
    : options_(options), camera_(intrinsics) {
  const std::string why = options_.validate();
  if (!why.empty()) throw InputError("MapUpdaterOptions: " + why);
  gate_threshold_ = options_.gating_probability >= 1.0
                        ? std::numeric_limits<double>::infinity()
                        : ChiSquareQuantile(options_.gating_probability, 2);
}

void MapUpdater::SetLandmarks(const std::vector<tdvio::Landmark>& landmarks,
                              LandmarkFrame frame) {
  std::unordered_map<int64_t, Eigen::Vector3d> map;
  for (const tdvio::Landmark& l : landmarks) {
    if (!l.p_m.allFinite()) {
      throw InputError("MapUpdater::SetLandmarks: landmark id " + std::to_string(l.id) +
                       " has a non-finite position");
    }
    if (!map.emplace(l.id, l.p_m).second) {
      throw InputError("MapUpdater::SetLandmarks: duplicate landmark id " + std::to_string(l.id));
    }
  }
  landmarks_ = std::move(map);
  frame_ = frame;
}

const Eigen::Vector3d* MapUpdater::Landmark(int64_t id) const {
  auto it = landmarks_.find(id);
  return it == landmarks_.end() ? nullptr : &it->second;
}

std::vector<Variable*> MapUpdater::Variables(State* state) const {
  std::vector<Variable*> vars = {&state->imu()};
  if (state->extrinsics().estimated()) vars.push_back(&state->extrinsics());
  if (state->td().estimated()) vars.push_back(&state->td());
  BoardGravity* b = state->board_gravity();
  if (frame_ == LandmarkFrame::kBoard && b != nullptr && b->estimated()) vars.push_back(b);
  return vars;
}

MapLinearizationPoint MapUpdater::PointAt(const State& state,
                                          const Eigen::Vector3d& w_I_rad_s) const {
  MapLinearizationPoint at;
  MapPredictionInput& in = at.in;
  const ImuStateValue& x = state.imu().value();
  in.q_G_I = x.q_G_I;
  in.p_G_I = x.p_G_I;
  in.v_G_I = x.v_G_I;
  in.w_I_rad_s = w_I_rad_s;
  in.q_C_I = state.extrinsics().q_C_I();
  in.p_C_I = state.extrinsics().p_C_I();
  in.board = frame_ == LandmarkFrame::kBoard;
  if (in.board) {
    if (state.board_gravity() == nullptr) {
      throw FilterError("MapUpdater: board landmarks but no board gravity in the state");
    }
    in.R_G_B = state.board_gravity()->R_G_B();
  }
  return at;
}

MapLinearization MapUpdater::Linearize(State* state, const CameraFrame& frame,
                                       const Eigen::Vector3d& w_I_rad_s) const {
  return Linearize(state, frame, PointAt(*state, w_I_rad_s));
}

MapLinearization MapUpdater::Linearize(State* state, const CameraFrame& frame,
                                       const MapLinearizationPoint& at, bool gate) const {
  MapLinearization lin;
  lin.vars = Variables(state);
  int col = 0, c_imu = -1, c_ext = -1, c_td = -1, c_board = -1;
  for (const Variable* v : lin.vars) {
    if (v == &state->imu()) c_imu = col;
    if (v == &state->extrinsics()) c_ext = col;
    if (v == &state->td()) c_td = col;
    if (v == state->board_gravity()) c_board = col;
    col += v->size();
  }
  const int m = col;
  const MapPredictionInput& in = at.in;

  std::vector<const Variable*> cvars(lin.vars.begin(), lin.vars.end());
  const Eigen::MatrixXd P = state->Covariance(cvars);
  const double var_px = options_.pixel_sigma_px * options_.pixel_sigma_px;
  const double var_t = options_.timestamp_jitter_sigma_s * options_.timestamp_jitter_sigma_s;

  std::vector<Eigen::Matrix<double, 2, Eigen::Dynamic>> rows_H;
  std::vector<Eigen::Matrix<double, 2, 6>> rows_G;  // shifted points only (lin.G)
  std::vector<Eigen::Vector2d> rows_r, rows_htd;
  for (const FeatureObservation& obs : frame.features) {
    if (!obs.uv_px.allFinite()) {
      ++lin.counts.non_finite;
      continue;
    }
    const Eigen::Vector3d* p_m = Landmark(obs.feature_id);
    if (p_m == nullptr) {
      ++lin.counts.unknown_landmark;
      continue;
    }
    Eigen::Vector2d z_hat;
    MapPointJacobians J;
    if (!PredictMapObservation(in, *p_m, camera_, options_.min_depth_m, &z_hat, &J)) {
      ++lin.counts.behind_camera;
      continue;
    }
    Eigen::Matrix<double, 2, Eigen::Dynamic> Hi = Eigen::MatrixXd::Zero(2, m);
    Eigen::Matrix<double, 2, 6> dz_dpose;
    dz_dpose << J.dz_dtheta_G, J.dz_dp_G_I;
    if (at.shifted) {
      // The pose at the observation time through the IMU from the state's time.
      Hi.block<2, ImuState::kSize>(0, c_imu) = dz_dpose * at.dpose_dimu;
    } else {
      Hi.block<2, 3>(0, c_imu + ImuState::kTheta) = J.dz_dtheta_G;
      Hi.block<2, 3>(0, c_imu + ImuState::kP) = J.dz_dp_G_I;
    }
    if (c_ext >= 0) {
      Hi.block<2, 3>(0, c_ext + Extrinsics::kPhi) = J.dz_dphi_C;
      Hi.block<2, 3>(0, c_ext + Extrinsics::kP) = J.dz_dp_C_I;
    }
    if (c_td >= 0) Hi.col(c_td) = J.dz_dtd;
    if (c_board >= 0) Hi.block<2, 2>(0, c_board) = J.dz_dboard;
    const Eigen::Vector2d ri = obs.uv_px - z_hat;  // eq. 24
    Eigen::Matrix2d Si = Hi * P * Hi.transpose();
    lin.max_state_sigma_px = std::max(lin.max_state_sigma_px, std::sqrt(0.5 * Si.trace()));
    Si.diagonal().array() += var_px;
    if (var_t > 0) Si += var_t * J.dz_dtd * J.dz_dtd.transpose();
    if (at.shifted) Si += dz_dpose * at.pose_noise_cov * dz_dpose.transpose();
    const double gamma = ri.dot(Si.ldlt().solve(ri));
    if (gate && !(gamma <= gate_threshold_)) {
      ++lin.counts.gated;
      continue;
    }
    lin.counts.nis_used += gamma;
    lin.counts.nis_dof += 2;
    rows_H.push_back(Hi);
    if (at.shifted) rows_G.push_back(dz_dpose);
    rows_r.push_back(ri);
    rows_htd.push_back(J.dz_dtd);
    lin.used_ids.push_back(obs.feature_id);
    ++lin.counts.used;
  }
  const int k = 2 * static_cast<int>(rows_r.size());
  lin.H.resize(k, m);
  lin.r.resize(k);
  Eigen::VectorXd htd(k);
  if (at.shifted) lin.G.resize(k, 6);
  for (size_t i = 0; i < rows_r.size(); ++i) {
    lin.H.block(2 * i, 0, 2, m) = rows_H[i];
    if (at.shifted) lin.G.block<2, 6>(2 * i, 0) = rows_G[i];
    lin.r.segment<2>(2 * i) = rows_r[i];
    htd.segment<2>(2 * i) = rows_htd[i];
  }
  lin.R = var_px * Eigen::MatrixXd::Identity(k, k);
  if (var_t > 0) lin.R += var_t * htd * htd.transpose();  // eq. 32, shared jitter
  return lin;
}

void AppendRows(MapLinearization* a, MapLinearization&& b, bool identity_noise) {
  if (a->H.rows() == 0) {
    std::vector<Variable*> vars = a->vars.empty() ? b.vars : a->vars;
    *a = std::move(b);
    a->vars = std::move(vars);
    if (identity_noise) a->R.resize(0, 0);
    return;
  }
  const Eigen::Index ra = a->r.size(), rb = b.r.size(), m = a->H.cols();
  Eigen::MatrixXd H(ra + rb, m);
  Eigen::VectorXd r(ra + rb);
  H << a->H, b.H;
  r << a->r, b.r;
  if (!identity_noise) {
    Eigen::MatrixXd R = Eigen::MatrixXd::Zero(ra + rb, ra + rb);
    R.topLeftCorner(ra, ra) = a->R;
    R.bottomRightCorner(rb, rb) = b.R;
    a->R = std::move(R);
  }
  a->H = std::move(H);
  a->r = std::move(r);
  a->counts.Add(b.counts);
  a->used_ids.insert(a->used_ids.end(), b.used_ids.begin(), b.used_ids.end());
  a->max_state_sigma_px = std::max(a->max_state_sigma_px, b.max_state_sigma_px);
}

void WhitenRows(MapLinearization* lin) {
  if (lin->r.size() > 0) {
    const Eigen::LLT<Eigen::MatrixXd> llt(lin->R);
    lin->H = llt.matrixL().solve(lin->H);
    lin->r = llt.matrixL().solve(lin->r);
    if (lin->G.size() > 0) lin->G = llt.matrixL().solve(lin->G);
  }
  lin->R.resize(0, 0);
}

bool MapUpdater::Compress(MapLinearization* lin) const {
  if (options_.timestamp_jitter_sigma_s > 0 || lin->H.rows() <= lin->H.cols()) return false;
  CompressMeasurementInPlace(&lin->H, &lin->r);
  const double var_px = options_.pixel_sigma_px * options_.pixel_sigma_px;
  lin->R = var_px * Eigen::MatrixXd::Identity(lin->r.size(), lin->r.size());
  return true;
}

}  // namespace tdvio

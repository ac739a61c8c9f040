#include "filter/map_mode.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>

#include "tdvio/core/error.h"
#include "tdvio/core/time.h"
#include "state/state_helper.h"
#include "update/map_iterated_update.h"
#include "update/window_pose_noise.h"
#include "update/pnp_consistency.h"

namespace tdvio {

MapMode::MapMode(const EstimatorOptions& options, const CameraIntrinsics& intrinsics)
    : init_(options.init),
      update_(options.update),
      map_(options.update, intrinsics),
      imu_history_ns_(SecondsToNs(0.1 + options.update.first_window_s +
                                  4.0 * options.prior.td_sigma_s)) {}

int64_t MapMode::imu_lookahead_ns(const State& state) const {
  if (update_.iterations <= 1 || !state.td().estimated()) return 0;
  return SecondsToNs(std::min(3.0 * state.td_sigma_s(), 0.5));
}

std::unique_ptr<EstimatorMode> MapMode::Fresh() const {
  auto fresh = std::make_unique<MapMode>(*this);
  fresh->updates_done_ = 0;
  fresh->init_poses_.clear();
  fresh->first_window_.clear();
  return fresh;
}

void MapMode::SetMapLandmarks(const std::vector<Landmark>& landmarks, LandmarkFrame frame) {
  map_.SetLandmarks(landmarks, frame);
  has_landmarks_ = !landmarks.empty();
}

// Velocity at IMU time t_ns: quadratic (>= 5 poses) or linear least-squares fit of the
// PnP positions within 0.3 s of t_ns.
Eigen::Vector3d MapMode::InitVelocityAt(int64_t t_ns) const {
  std::vector<const InitPose*> use;
  for (const InitPose& p : init_poses_) {
    if (std::abs(t_ns - p.t_imu_ns) <= SecondsToNs(0.3)) use.push_back(&p);
  }
  const int n = static_cast<int>(use.size());
  if (n < 2) return Eigen::Vector3d::Zero();
  const int cols = n >= 5 ? 3 : 2;
  Eigen::MatrixXd A(n, cols);
  Eigen::MatrixXd b(n, 3);
  for (int i = 0; i < n; ++i) {
    const double t = DtSeconds(use[i]->t_imu_ns, t_ns);
    A(i, 0) = 1.0;
    A(i, 1) = t;
    if (cols == 3) A(i, 2) = t * t;
    b.row(i) = use[i]->p_M_I.transpose();
  }
  const Eigen::MatrixXd c = A.colPivHouseholderQr().solve(b);
  return c.row(1).transpose();  // d/dt at t_ns
}

bool MapMode::PnP(const CameraFrame& frame, Eigen::Matrix3d* R_M_C, Eigen::Vector3d* p_M_C,
                  std::string* why) const {
  std::vector<cv::Point3d> obj;
  std::vector<cv::Point2d> img;
  for (const FeatureObservation& o : frame.features) {
    const Eigen::Vector3d* p = map_.Landmark(o.feature_id);
    Eigen::Vector2d xn;
    if (p == nullptr || !o.uv_px.allFinite() || !map_.camera().Undistort(o.uv_px, &xn)) continue;
    obj.emplace_back(p->x(), p->y(), p->z());
    img.emplace_back(xn.x(), xn.y());
  }
  if (obj.size() < 4) {
    *why = "PnP needs >= 4 observations of known landmarks, got " + std::to_string(obj.size());
    return false;
  }
  const cv::Mat K = cv::Mat::eye(3, 3, CV_64F);
  cv::Mat rvec, tvec;
  bool ok = false;
  try {
    // Planar targets (a board) by IPPE, which has no planar ambiguity issue; else EPnP.
    std::vector<Eigen::Vector3d> X;
    for (const cv::Point3d& p : obj) X.emplace_back(p.x, p.y, p.z);
    const bool planar = IsPlanar(X);
    ok = cv::solvePnP(obj, img, K, cv::noArray(), rvec, tvec, false,
                      planar ? cv::SOLVEPNP_IPPE : cv::SOLVEPNP_EPNP);
    if (ok) ok = cv::solvePnP(obj, img, K, cv::noArray(), rvec, tvec, true, cv::SOLVEPNP_ITERATIVE);
  } catch (const cv::Exception& e) {
    *why = std::string("PnP failed: ") + e.what();
    return false;
  }
  if (!ok) {
    *why = "PnP failed to converge";
    return false;
  }
  cv::Mat Rcv;
  cv::Rodrigues(rvec, Rcv);
  Eigen::Matrix3d R_C_M;
  Eigen::Vector3d t_C_M;
  cv::cv2eigen(Rcv, R_C_M);
  cv::cv2eigen(tvec, t_C_M);
  if (!R_C_M.allFinite() || !t_C_M.allFinite()) {
    *why = "PnP returned a non-finite pose";
    return false;
  }
  *R_M_C = R_C_M.transpose();
  *p_M_C = -R_C_M.transpose() * t_C_M;
  return true;
}

bool MapMode::StaticGuess(const CameraFrame& frame, int64_t t_target, const ImuBuffer& imu,
                         const CameraImuCalibration& calib, InitGuess* guess, std::string* why,
                         const Eigen::Matrix3d* known_R_G_B) {
  const InitOptions& io = init_;
  const bool board = map_.frame() == LandmarkFrame::kBoard;
  if (!has_landmarks_) {
    *why = "static init needs map landmarks (SetMapLandmarks)";
    return false;
  }
  Eigen::Matrix3d R_M_C;
  Eigen::Vector3d p_M_C;
  std::string pnp_why;
  if (!PnP(frame, &R_M_C, &p_M_C, &pnp_why)) {
    *why = "static init: " + pnp_why;
    return false;
  }
  const Eigen::Matrix3d R_C_I = calib.q_C_I.toRotationMatrix();
  InitPose pose;
  pose.t_imu_ns = t_target;
  pose.R_M_I = R_M_C * R_C_I;
  pose.p_M_I = R_M_C * calib.p_C_I + p_M_C;  // p_C_I: origin of I in C
  init_poses_.push_back(pose);
  // Window of PnP poses (with the initial extrinsics and td) ending at this frame.
  while (init_poses_.size() > 1 && init_poses_.back().t_imu_ns - init_poses_.front().t_imu_ns >
                                       SecondsToNs(io.static_window_s)) {
    init_poses_.erase(init_poses_.begin());
  }
  const double span_s = DtSeconds(init_poses_.back().t_imu_ns, init_poses_.front().t_imu_ns);
  if (init_poses_.size() < 3 || span_s < 0.5 * io.static_window_s) {
    *why = "static init: collecting PnP poses (" + std::to_string(init_poses_.size()) + " over " +
           std::to_string(span_s) + " s)";
    return false;
  }
  if (!imu.Covers(init_poses_.front().t_imu_ns)) {
    *why = "static init: the IMU does not cover the PnP window";
    init_poses_.erase(init_poses_.begin());
    return false;
  }
  InitGuess g;
  g.t_ns = t_target;
  g.from_camera_pose = true;
  g.board = board;
  const Eigen::Vector3d v_M = InitVelocityAt(t_target);
  g.x.v_G_I = v_M;
  if (!board) {
    g.x.q_G_I = Eigen::Quaterniond(pose.R_M_I).normalized();
    g.x.p_G_I = pose.p_M_I;
  } else if (known_R_G_B != nullptr) {
    // The board tilt learned before (a re-initialisation).
    g.R_G_B = *known_R_G_B;
    g.board_from_accelerometer = false;
    g.x.q_G_I = Eigen::Quaterniond(g.R_G_B * pose.R_M_I).normalized();
    g.x.p_G_I = g.R_G_B * pose.p_M_I;
    g.x.v_G_I = g.R_G_B * v_M;
  } else {
    // Gravity: integrate the specific force rotated into B by the PnP orientation
    // (interpolated between frames) over the window; with the PnP velocities at both
    // ends, int R_B_I a_m dt = dv_B - g_B T holds for any motion (docs/math/error_state.md).
    Eigen::Vector3d a_int = Eigen::Vector3d::Zero();
    int n = 0;
    size_t k = 0;
    bool have_prev = false;
    Eigen::Vector3d f_prev;
    int64_t t_prev = 0, t_first = 0;
    for (const ImuSample& smp : imu.samples()) {
      if (smp.t_ns < init_poses_.front().t_imu_ns || smp.t_ns > init_poses_.back().t_imu_ns) continue;
      while (k + 2 < init_poses_.size() && init_poses_[k + 1].t_imu_ns < smp.t_ns) ++k;
      const InitPose& p0 = init_poses_[k];
      const InitPose& p1 = init_poses_[k + 1];
      const double l = std::clamp(static_cast<double>(smp.t_ns - p0.t_imu_ns) /
                                      static_cast<double>(p1.t_imu_ns - p0.t_imu_ns), 0.0, 1.0);
      const Eigen::Quaterniond q =
          Eigen::Quaterniond(p0.R_M_I).slerp(l, Eigen::Quaterniond(p1.R_M_I));
      const Eigen::Vector3d f = q * smp.a_I_mps2;
      if (have_prev) {
        a_int += 0.5 * (f + f_prev) * DtSeconds(smp.t_ns, t_prev);
      } else {
        t_first = smp.t_ns;
      }
      have_prev = true;
      f_prev = f;
      t_prev = smp.t_ns;
      ++n;
    }
    const Eigen::Vector3d a_sum =
        n >= 2 ? Eigen::Vector3d(a_int - (InitVelocityAt(t_prev) - InitVelocityAt(t_first)))
               : Eigen::Vector3d::Zero();
    if (n < io.min_static_samples || a_sum.norm() < 1e-6) {
      *why = "static init: " + std::to_string(n) + " IMU samples in the window, need " +
             std::to_string(io.min_static_samples);
      return false;
    }
    const Eigen::Vector3d up_B = a_sum.normalized();  // specific force at rest = -g = up
    g.R_G_B = Eigen::Quaterniond::FromTwoVectors(up_B, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    g.x.q_G_I = Eigen::Quaterniond(g.R_G_B * pose.R_M_I).normalized();
    g.x.p_G_I = g.R_G_B * pose.p_M_I;
    g.x.v_G_I = g.R_G_B * v_M;
  }
  *guess = g;
  return true;
}

CameraFrame MapMode::WithoutPnpOutliers(const CameraFrame& frame, int64_t* outliers) const {
  *outliers = 0;
  std::vector<Eigen::Vector3d> p_M;
  std::vector<Eigen::Vector2d> xn;
  std::vector<size_t> index;  // into frame.features
  for (size_t i = 0; i < frame.features.size(); ++i) {
    const FeatureObservation& o = frame.features[i];
    const Eigen::Vector3d* p = map_.Landmark(o.feature_id);
    Eigen::Vector2d x;
    if (p == nullptr || !o.uv_px.allFinite() || !map_.camera().Undistort(o.uv_px, &x)) continue;
    p_M.push_back(*p);
    xn.push_back(x);
    index.push_back(i);
  }
  const CameraIntrinsics& k = map_.camera().intrinsics();
  const PnpConsistencyResult check =
      CheckPnpConsistency(p_M, xn, 0.5 * (k.fu_px + k.fv_px), update_.pixel_sigma_px, update_.pnp);
  if (!check.checked || check.outliers == 0) return frame;
  std::vector<bool> drop(frame.features.size(), false);
  for (size_t j = 0; j < index.size(); ++j) drop[index[j]] = !check.inlier[j];
  CameraFrame kept = frame;
  kept.features.clear();
  for (size_t i = 0; i < frame.features.size(); ++i) {
    if (!drop[i]) kept.features.push_back(frame.features[i]);
  }
  *outliers = check.outliers;
  return kept;
}

ModeUpdate MapMode::Update(State* state, const CameraFrame& frame, const FrameContext& ctx) {
  ModeUpdate out;
  // The first window (update.first_window_s): its frames wait, then update together.
  std::vector<MapUpdateFrame> batch;
  if (updates_done_ == 0 && update_.first_window_s > 0 && ctx.imu != nullptr) {
    first_window_.push_back(frame);
    const double span_s = DtSeconds(frame.t_ns, first_window_.front().t_ns);
    if (span_s < update_.first_window_s) {
      out.status = FrameStatus::kHeld;
      out.message = "first window: " + std::to_string(first_window_.size()) +
                    " frame(s) waiting for the first update";
      return out;
    }
    for (CameraFrame& f : first_window_) {
      const int64_t dt_ns = f.t_ns - frame.t_ns;
      batch.push_back({std::move(f), dt_ns});
    }
    first_window_.clear();
  } else {
    batch.push_back({frame, 0});
  }
  // The IMU noise between the window's frames and the state's time (update/window_pose_noise.h).
  Eigen::MatrixXd pose_noise;
  if (batch.size() > 1 && update_.first_window_process_noise && ctx.propagator != nullptr) {
    std::vector<int64_t> dts;
    for (const MapUpdateFrame& f : batch) dts.push_back(f.dt_ns);
    std::string why;
    if (WindowPoseNoise(state->imu().value(), state->t_ns(), dts, *ctx.imu, *ctx.propagator,
                        &pose_noise, &why)) {
      for (size_t i = 0; i < batch.size(); ++i) {
        batch[i].pose_noise_cov = pose_noise.block<6, 6>(6 * i, 6 * i);
      }
    } else {
      pose_noise.resize(0, 0);  // without it, as before session 10
      out.message = "no process noise in the first window: " + why;
    }
  }
  // At the prior: while the state's uncertainty spreads the predictions by more than the
  // pixel noise, the chi-square gate is wide and lets gross outliers through (the first
  // updates, with the priors): then each frame's own geometry removes them first
  // (update/pnp_consistency.h), and what is left is linearised again. Once the filter has
  // converged the gate suffices and the RANSAC is skipped.
  std::string why;
  std::vector<MapLinearization> lins;  // per frame, at the prior
  double spread_px = 0.0;
  int64_t pnp_outliers = 0;
  ObservationCounts counts;
  for (MapUpdateFrame& f : batch) {
    MapLinearization l = LinearizeFrames(state, {f}, map_, Eigen::VectorXd(), /*gate=*/true,
                                         /*whiten=*/false, ctx.w_I_rad_s, *ctx.imu,
                                         *ctx.propagator, &why);
    if (l.max_state_sigma_px > update_.pixel_sigma_px) {
      int64_t outliers = 0;
      CameraFrame kept = WithoutPnpOutliers(f.frame, &outliers);
      if (outliers > 0) {
        pnp_outliers += outliers;
        f.frame = std::move(kept);
        l = LinearizeFrames(state, {f}, map_, Eigen::VectorXd(), /*gate=*/true,
                            /*whiten=*/false, ctx.w_I_rad_s, *ctx.imu, *ctx.propagator, &why);
      }
    }
    spread_px = std::max(spread_px, l.max_state_sigma_px);
    counts.Add(l.counts);
    // The iterations keep what the gate admitted at the prior.
    std::vector<int64_t> ids = l.used_ids;
    std::sort(ids.begin(), ids.end());
    std::vector<FeatureObservation> used;
    for (const FeatureObservation& o : f.frame.features) {
      if (std::binary_search(ids.begin(), ids.end(), o.feature_id)) used.push_back(o);
    }
    f.frame.features = std::move(used);
    lins.push_back(std::move(l));
  }
  out.observations = counts;
  out.observations.pnp_outlier = pnp_outliers;
  if (batch.size() > 1) {
    const std::string before = out.message.empty() ? "" : "; " + out.message;
    out.message = "first update with the " + std::to_string(batch.size()) +
                  " frames of the first window" + before;
  }
  // The same wide spread makes one linearisation a poor one: iterate (update/
  // map_iterated_update.h); the frames of a window always.
  const bool iterate = update_.iterations > 1 && ctx.imu != nullptr && ctx.propagator != nullptr &&
                       (batch.size() > 1 ||
                        spread_px > update_.iterate_min_spread * update_.pixel_sigma_px);
  MapLinearization lin;
  out.linearisations = 1;
  if (iterate || batch.size() > 1) {
    // Whitened rows (R = I): a window holds thousands.
    for (MapLinearization& l : lins) WhitenRows(&l);
    lin = StackFrames(std::move(lins), /*identity_noise=*/true);
    MapIterationOptions io;
    io.max_iterations = iterate ? update_.iterations : 1;
    MapIterationResult it = IterateMapUpdate(state, batch, map_, lin, ctx.w_I_rad_s, *ctx.imu,
                                             *ctx.propagator, io, pose_noise);
    lin = std::move(it.lin);  // compressed, R = I
    out.linearisations = it.iterations;
  } else {
    lin = std::move(lins.front());
    map_.Compress(&lin);  // same update, fewer rows (e.g. 280 -> 22 with 140 corners)
  }
  if (lin.r.size() == 0) {
    out.status = FrameStatus::kNoUpdate;
    out.linearisations = 0;
    return out;
  }
  try {
    StateHelper::EkfUpdate(state, lin.vars, lin.H, lin.r, lin.R, update_.check_covariance_pd);
  } catch (const UpdateRejected& e) {
    out.status = FrameStatus::kNoUpdate;
    out.update_rejected = true;
    out.message = std::string("update rejected: ") + e.what();
    return out;
  }
  ++updates_done_;
  out.status = FrameStatus::kUpdated;
  return out;
}

}  // namespace tdvio

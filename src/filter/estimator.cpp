#include "tdvio/filter/estimator.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <sstream>

#include <Eigen/Geometry>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>

#include "tdvio/core/error.h"
#include "tdvio/core/time.h"
#include "tdvio/math/so3.h"
#include "tdvio/propagation/imu_buffer.h"
#include "tdvio/propagation/propagator.h"
#include "tdvio/state/state.h"
#include "tdvio/state/state_helper.h"
#include "tdvio/update/map_updater.h"

namespace tdvio {

std::string FrameStatusName(FrameStatus s) {
  switch (s) {
    case FrameStatus::kUpdated: return "updated";
    case FrameStatus::kInitialized: return "initialized";
    case FrameStatus::kNoUpdate: return "no_update";
    case FrameStatus::kNotInitialized: return "not_initialized";
    case FrameStatus::kDeferred: return "deferred";
    case FrameStatus::kDropped: return "dropped";
    case FrameStatus::kStopped: return "stopped";
  }
  return "unknown";
}

void ObservationCounts::Add(const ObservationCounts& o) {
  used += o.used;
  unknown_landmark += o.unknown_landmark;
  non_finite += o.non_finite;
  behind_camera += o.behind_camera;
  gated += o.gated;
}

namespace {

PropagatorOptions ToPropagatorOptions(const EstimatorOptions& o) {
  PropagatorOptions p;
  p.gravity_mps2 = o.gravity_mps2;
  p.max_imu_gap_s = o.max_imu_gap_s;
  p.td_model = o.td_model;
  p.td_random_walk_sigma = o.td_random_walk_sigma;
  return p;
}

MapUpdaterOptions ToMapOptions(const EstimatorOptions& o) {
  MapUpdaterOptions m;
  m.pixel_sigma_px = o.pixel_sigma_px;
  m.timestamp_jitter_sigma_s = o.timestamp_jitter_sigma_s;
  m.gating_probability = o.gating_probability;
  m.min_depth_m = o.min_depth_m;
  return m;
}

const EstimatorOptions& Validated(const EstimatorOptions& o, const CameraImuCalibration& c,
                                  const ImuNoise& n) {
  std::string why = o.validate();
  if (!why.empty()) throw InputError("Estimator: invalid options: " + why);
  why = c.intrinsics.validate();
  if (!why.empty()) throw InputError("Estimator: invalid camera intrinsics: " + why);
  why = n.validate();
  if (!why.empty()) throw InputError("Estimator: invalid IMU noise: " + why);
  if (!(c.q_C_I.coeffs().allFinite() && c.p_C_I.allFinite() && std::isfinite(c.td_s))) {
    throw InputError("Estimator: initial calibration (q_C_I, p_C_I, td_s) must be finite");
  }
  if (o.mode != FilterMode::kMap) {
    throw InputError("Estimator: mode '" + FilterModeName(o.mode) +
                     "' is not implemented yet (only 'map')");
  }
  return o;
}

}  // namespace

struct Estimator::Impl {
  Impl(const EstimatorOptions& o, const CameraImuCalibration& c, const ImuNoise& n)
      : options(Validated(o, c, n)),
        calib(c),
        noise(n),
        propagator(ToPropagatorOptions(o), n),
        map(ToMapOptions(o), c.intrinsics),
        state(std::make_unique<State>(ImuStateValue(), c.q_C_I, c.p_C_I, c.td_s, 0)) {}

  EstimatorOptions options;
  CameraImuCalibration calib;
  ImuNoise noise;
  Propagator propagator;
  MapUpdater map;
  std::unique_ptr<State> state;
  ImuBuffer imu;
  bool has_landmarks = false;
  bool initialized = false;
  bool stopped = false;
  std::string stop_reason;
  bool has_gt_init = false;
  GroundTruthSample gt_init;
  Eigen::Matrix3d gt_R_G_B = Eigen::Matrix3d::Identity();
  bool have_last_frame = false;
  int64_t last_frame_t_ns = 0;
  struct InitPose {
    int64_t t_imu_ns = 0;  // t_cam + td of the initial guess
    Eigen::Matrix3d R_M_I = Eigen::Matrix3d::Identity();
    Eigen::Vector3d p_M_I = Eigen::Vector3d::Zero();
  };
  std::vector<InitPose> init_poses;  // static init: PnP poses of the window
  // Velocity at IMU time t_ns: quadratic (>= 5 poses) or linear least-squares fit of the
  // PnP positions within 0.3 s of t_ns.
  Eigen::Vector3d InitVelocityAt(int64_t t_ns) const {
    std::vector<const InitPose*> use;
    for (const InitPose& p : init_poses) {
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
  std::deque<CameraFrame> pending;
  std::vector<FrameResult> deferred;
  EstimatorCounters counters;

  int64_t TargetTime(const CameraFrame& f) const {
    return f.t_ns + SecondsToNs(state->td().td_s());
  }
  bool Processable(const CameraFrame& f) const {
    return !imu.empty() && imu.newest_t_ns() >= TargetTime(f);
  }

  void Stop(const std::string& why) {
    stopped = true;
    stop_reason = why;
  }

  FrameResult Process(const CameraFrame& frame);
  FrameResult Initialize(const CameraFrame& frame, int64_t t_target);
  bool PnP(const CameraFrame& frame, Eigen::Matrix3d* R_M_C, Eigen::Vector3d* p_M_C,
           std::string* why) const;
  void Count(const FrameResult& r) {
    counters.observations.Add(r.observations);
    switch (r.status) {
      case FrameStatus::kUpdated: ++counters.frames_used; break;
      case FrameStatus::kNoUpdate: ++counters.frames_no_update; break;
      case FrameStatus::kDropped: ++counters.frames_dropped; break;
      case FrameStatus::kNotInitialized: ++counters.frames_not_initialized; break;
      case FrameStatus::kStopped: ++counters.frames_dropped; break;
      default: break;
    }
  }
  // Processes pending frames front to back while the IMU covers them.
  void ProcessPending(std::vector<FrameResult>* out) {
    while (!pending.empty() && (stopped || Processable(pending.front()))) {
      FrameResult r = Process(pending.front());
      pending.pop_front();
      Count(r);
      out->push_back(r);
    }
  }
};

bool Estimator::Impl::PnP(const CameraFrame& frame, Eigen::Matrix3d* R_M_C, Eigen::Vector3d* p_M_C,
                          std::string* why) const {
  std::vector<cv::Point3d> obj;
  std::vector<cv::Point2d> img;
  for (const FeatureObservation& o : frame.features) {
    const Eigen::Vector3d* p = map.Landmark(o.feature_id);
    Eigen::Vector2d xn;
    if (p == nullptr || !o.uv_px.allFinite() || !map.camera().Undistort(o.uv_px, &xn)) continue;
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
    Eigen::MatrixXd X(obj.size(), 3);
    for (size_t i = 0; i < obj.size(); ++i) X.row(i) << obj[i].x, obj[i].y, obj[i].z;
    const Eigen::MatrixXd Xc = X.rowwise() - X.colwise().mean();
    const Eigen::Vector3d sv = Eigen::JacobiSVD<Eigen::MatrixXd>(Xc).singularValues();
    const bool planar = sv(2) < 1e-6 * std::max(1e-12, sv(0));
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

FrameResult Estimator::Impl::Initialize(const CameraFrame& frame, int64_t t_target) {
  FrameResult res;
  res.t_cam_ns = frame.t_ns;
  res.t_imu_ns = t_target;
  res.status = FrameStatus::kNotInitialized;
  const InitOptions& io = options.init;
  const bool board = map.frame() == LandmarkFrame::kBoard;
  ImuStateValue x;
  int64_t t_state = t_target;
  Eigen::Matrix3d R_G_B = Eigen::Matrix3d::Identity();
  if (io.mode == InitMode::kGroundTruth) {
    if (!has_gt_init) {
      res.message = "init mode groundtruth: SetGroundTruthInit() has not been called";
      return res;
    }
    if (!imu.Covers(gt_init.t_ns)) {
      res.message = "ground-truth init time is not covered by the IMU data";
      return res;
    }
    x.q_G_I = gt_init.q_G_I.normalized();
    x.p_G_I = gt_init.p_G_I;
    if (gt_init.has_velocity) x.v_G_I = gt_init.v_G_I;
    if (gt_init.has_biases) {
      x.bg_rad_s = gt_init.bg_rad_s;
      x.ba_mps2 = gt_init.ba_mps2;
    }
    t_state = gt_init.t_ns;
    R_G_B = gt_R_G_B;
  } else {
    if (!has_landmarks) {
      res.message = "static init needs map landmarks (SetMapLandmarks)";
      return res;
    }
    Eigen::Matrix3d R_M_C;
    Eigen::Vector3d p_M_C;
    std::string why;
    if (!PnP(frame, &R_M_C, &p_M_C, &why)) {
      res.message = "static init: " + why;
      return res;
    }
    const Eigen::Matrix3d R_C_I = calib.q_C_I.toRotationMatrix();
    InitPose pose;
    pose.t_imu_ns = t_target;
    pose.R_M_I = R_M_C * R_C_I;
    pose.p_M_I = R_M_C * calib.p_C_I + p_M_C;  // p_C_I: origin of I in C
    init_poses.push_back(pose);
    // Window of PnP poses (with the initial extrinsics and td) ending at this frame.
    while (init_poses.size() > 1 &&
           init_poses.back().t_imu_ns - init_poses.front().t_imu_ns > SecondsToNs(io.static_window_s)) {
      init_poses.erase(init_poses.begin());
    }
    const double span_s = DtSeconds(init_poses.back().t_imu_ns, init_poses.front().t_imu_ns);
    if (init_poses.size() < 3 || span_s < 0.5 * io.static_window_s) {
      res.message = "static init: collecting PnP poses (" + std::to_string(init_poses.size()) +
                    " over " + std::to_string(span_s) + " s)";
      return res;
    }
    if (!imu.Covers(init_poses.front().t_imu_ns)) {
      res.message = "static init: the IMU does not cover the PnP window";
      init_poses.erase(init_poses.begin());
      return res;
    }
    const Eigen::Vector3d v_M = InitVelocityAt(t_target);
    x.v_G_I = v_M;
    if (!board) {
      x.q_G_I = Eigen::Quaterniond(pose.R_M_I).normalized();
      x.p_G_I = pose.p_M_I;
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
        if (smp.t_ns < init_poses.front().t_imu_ns || smp.t_ns > init_poses.back().t_imu_ns) continue;
        while (k + 2 < init_poses.size() && init_poses[k + 1].t_imu_ns < smp.t_ns) ++k;
        const InitPose& p0 = init_poses[k];
        const InitPose& p1 = init_poses[k + 1];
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
        res.message = "static init: " + std::to_string(n) + " IMU samples in the window, need " +
                      std::to_string(io.min_static_samples);
        return res;
      }
      const Eigen::Vector3d up_B = a_sum.normalized();  // specific force at rest = -g = up
      R_G_B = Eigen::Quaterniond::FromTwoVectors(up_B, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      x.q_G_I = Eigen::Quaterniond(R_G_B * pose.R_M_I).normalized();
      x.p_G_I = R_G_B * pose.p_M_I;
      x.v_G_I = R_G_B * v_M;
    }
  }
  // The state, then its covariance: IMU, extrinsics, td, board gravity.
  auto st = std::make_unique<State>(x, calib.q_C_I, calib.p_C_I, calib.td_s, t_state);
  Eigen::Matrix<double, 15, 1> sig;
  sig << io.sigma_roll_pitch_rad, io.sigma_roll_pitch_rad, io.sigma_yaw_rad,
      Eigen::Vector3d::Constant(io.sigma_position_m), Eigen::Vector3d::Constant(io.sigma_velocity_mps),
      Eigen::Vector3d::Constant(io.sigma_gyro_bias_rad_s),
      Eigen::Vector3d::Constant(io.sigma_accel_bias_mps2);
  std::vector<Variable*> vars = {&st->imu()};
  std::vector<Eigen::MatrixXd> priors = {Eigen::MatrixXd(sig.array().square().matrix().asDiagonal())};
  std::vector<Eigen::MatrixXd> jac;  // d imu error / d variable error (static init)
  const bool pnp = io.mode == InitMode::kStatic;
  // PnP gives the camera pose: R_G_I = R_G_C R_C_I, p_G_I = R_G_C p_C_I + p_G_C at the
  // frame's true IMU time t_cam + td. So the IMU error depends on the extrinsic error
  // (through R_G_C), on the td error (-[R_G_I w; v] dtd) and on the board gravity.
  const Eigen::Matrix3d R_G_C = x.q_G_I.toRotationMatrix() * calib.q_C_I.conjugate().toRotationMatrix();
  const Eigen::Vector3d w_I = imu.Covers(t_target) ? imu.Interpolate(t_target).w_I_rad_s
                                                   : Eigen::Vector3d::Zero();
  if (options.estimate_extrinsics) {
    vars.push_back(&st->extrinsics());
    Eigen::Matrix<double, 6, 1> se;
    se << Eigen::Vector3d::Constant(options.prior_extrinsic_rotation_sigma_rad),
        Eigen::Vector3d::Constant(options.prior_extrinsic_translation_sigma_m);
    priors.push_back(se.array().square().matrix().asDiagonal());
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(15, 6);
    if (pnp) {
      J.block<3, 3>(ImuState::kTheta, Extrinsics::kPhi) = R_G_C;
      J.block<3, 3>(ImuState::kP, Extrinsics::kP) = R_G_C;
      // v_G_I fitted to R_G_C p_C_I + p_G_C: dv = d/dt(R_G_C) dp_C_I = R_G_C [w_C]x dp_C_I.
      J.block<3, 3>(ImuState::kV, Extrinsics::kP) = R_G_C * so3::Skew(calib.q_C_I * w_I);
    }
    jac.push_back(J);
  }
  if (options.estimate_td) {
    vars.push_back(&st->td());
    priors.push_back(Eigen::MatrixXd::Constant(1, 1, options.prior_td_sigma_s * options.prior_td_sigma_s));
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(15, 1);
    if (pnp) {
      J.block<3, 1>(ImuState::kTheta, 0) = -(x.q_G_I * w_I);
      J.block<3, 1>(ImuState::kP, 0) = -x.v_G_I;
    }
    jac.push_back(J);
  }
  if (board) {
    vars.push_back(&st->CreateBoardGravity(R_G_B));
    priors.push_back(Eigen::Matrix2d::Identity() * io.sigma_board_gravity_rad * io.sigma_board_gravity_rad);
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(15, 2);
    if (pnp) {
      // R_G_I = R_G_B R_B_I, p = R_G_B p_B_I, v = R_G_B v_B: a board-gravity error db
      // rotates all three (error_state.md).
      J.block<3, 2>(ImuState::kTheta, 0) = Eigen::Matrix<double, 3, 2>::Identity();
      J.block<3, 2>(ImuState::kP, 0) = -so3::Skew(x.p_G_I).leftCols<2>();
      J.block<3, 2>(ImuState::kV, 0) = -so3::Skew(x.v_G_I).leftCols<2>();
    }
    jac.push_back(J);
  }
  // P = A diag(priors) A^T with A = [[I, J...], [0, I]].
  int dim = 0;
  for (const Variable* v : vars) dim += v->size();
  Eigen::MatrixXd Sigma = Eigen::MatrixXd::Zero(dim, dim);
  Eigen::MatrixXd A = Eigen::MatrixXd::Identity(dim, dim);
  int off = 0;
  for (size_t i = 0; i < vars.size(); ++i) {
    Sigma.block(off, off, vars[i]->size(), vars[i]->size()) = priors[i];
    if (i > 0) A.block(0, off, 15, vars[i]->size()) = jac[i - 1];
    StateHelper::AddToCovariance(st.get(), vars[i], priors[i]);
    off += vars[i]->size();
  }
  if (pnp && board && options.estimate_extrinsics) {
    // Board gravity from the accelerometer rotated by R_B_I = R_B_C R_C_I inherits the
    // extrinsic rotation error: db = -[R_G_C dphi]_xy (+ its own error); the IMU error
    // follows through its board Jacobian (so IMU tilt stays tied to the accelerometer).
    const int ob = dim - 2, oe = 15;
    A.block<2, 3>(ob, oe + Extrinsics::kPhi) = -R_G_C.topRows<2>();
    A.block(0, oe, 15, 6) += A.block(0, ob, 15, 2) * A.block(ob, oe, 2, 6);
  }

  Eigen::MatrixXd P0 = A * Sigma * A.transpose();
  StateHelper::SetInitialCovariance(st.get(), vars, 0.5 * (P0 + P0.transpose()));
  if (io.mode == InitMode::kGroundTruth && t_state < t_target) {
    const PropagationResult pr = propagator.Propagate(imu, t_target, st.get());
    if (!pr.ok) {
      res.message = "ground-truth init: " + pr.message;
      return res;
    }
  }
  for (Variable* v : st->estimated_variables()) v->SaveFirstEstimate();
  state = std::move(st);
  initialized = true;
  res.t_imu_ns = state->t_ns();
  res.status = FrameStatus::kInitialized;
  return res;
}

FrameResult Estimator::Impl::Process(const CameraFrame& frame) {
  FrameResult res;
  res.t_cam_ns = frame.t_ns;
  const int64_t t_target = TargetTime(frame);
  res.t_imu_ns = t_target;
  if (stopped) {
    res.status = FrameStatus::kStopped;
    res.message = stop_reason;
    return res;
  }
  try {
    if (!initialized) {
      if (imu.empty() || imu.oldest_t_ns() > t_target) {
        res.status = FrameStatus::kNotInitialized;
        res.message = "no IMU data at or before the frame's IMU time";
        return res;
      }
      res = Initialize(frame, t_target);
      if (initialized) imu.PruneBefore(state->t_ns() - SecondsToNs(1.0));
      return res;
    }
    if (t_target < state->t_ns()) {
      res.status = FrameStatus::kDropped;
      std::ostringstream os;
      os << "frame IMU time " << t_target << " ns is before the state time " << state->t_ns()
         << " ns";
      res.message = os.str();
      return res;
    }
    const PropagationResult pr = propagator.Propagate(imu, t_target, state.get());
    if (!pr.ok) {
      res.status = FrameStatus::kDropped;
      res.message = "propagation: " + pr.message;
      return res;
    }
    if (pr.gaps > 0) res.message = pr.message;
    imu.PruneBefore(state->t_ns());
    MapLinearization lin = map.Linearize(state.get(), frame, pr.w_I_rad_s);
    res.observations = lin.counts;
    if (lin.r.size() == 0) {
      res.status = FrameStatus::kNoUpdate;
      return res;
    }
    map.Compress(&lin);  // same update, fewer rows (e.g. 280 -> 22 with 140 corners)
    StateHelper::EkfUpdate(state.get(), lin.vars, lin.H, lin.r, lin.R,
                           options.check_covariance_pd);
    res.status = FrameStatus::kUpdated;
  } catch (const FilterError& e) {
    Stop(e.what());
    res.status = FrameStatus::kStopped;
    res.message = e.what();
  }
  return res;
}

Estimator::Estimator(const EstimatorOptions& options, const CameraImuCalibration& initial_calibration,
                     const ImuNoise& imu_noise)
    : impl_(std::make_unique<Impl>(options, initial_calibration, imu_noise)) {}
Estimator::~Estimator() = default;
Estimator::Estimator(Estimator&&) noexcept = default;
Estimator& Estimator::operator=(Estimator&&) noexcept = default;

void Estimator::SetMapLandmarks(const std::vector<Landmark>& landmarks, LandmarkFrame frame) {
  impl_->map.SetLandmarks(landmarks, frame);
  impl_->has_landmarks = !landmarks.empty();
}

void Estimator::SetGroundTruthInit(const GroundTruthSample& truth, const Eigen::Matrix3d& R_G_B) {
  if (!truth.p_G_I.allFinite() || !truth.q_G_I.coeffs().allFinite() || !R_G_B.allFinite()) {
    throw InputError("Estimator::SetGroundTruthInit: non-finite ground truth");
  }
  impl_->gt_init = truth;
  impl_->gt_R_G_B = R_G_B;
  impl_->has_gt_init = true;
}

bool Estimator::AddImu(const ImuSample& sample) {
  Impl& m = *impl_;
  const ImuAddResult r = m.imu.Add(sample);
  if (r == ImuAddResult::kNonFinite) {
    ++m.counters.imu_rejected_non_finite;
    return false;
  }
  if (r == ImuAddResult::kOutOfOrder) {
    ++m.counters.imu_rejected_out_of_order;
    return false;
  }
  ++m.counters.imu_accepted;
  if (m.imu.size() >= 2) {
    const auto& s = m.imu.samples();
    if (DtSeconds(s[s.size() - 1].t_ns, s[s.size() - 2].t_ns) > m.options.max_imu_gap_s) {
      ++m.counters.imu_gaps;
    }
  }
  if (!m.initialized && m.pending.empty()) {
    // Keep a bounded history for initialisation (static window, ground-truth time).
    m.imu.PruneBefore(sample.t_ns - SecondsToNs(std::max(10.0, 2 * m.options.init.static_window_s)));
  }
  m.ProcessPending(&m.deferred);
  return true;
}

FrameResult Estimator::AddFrame(const CameraFrame& frame) {
  Impl& m = *impl_;
  ++m.counters.frames_received;
  if (m.have_last_frame && frame.t_ns <= m.last_frame_t_ns) {
    FrameResult r;
    r.t_cam_ns = frame.t_ns;
    r.status = FrameStatus::kDropped;
    r.message = "frame stamp " + std::to_string(frame.t_ns) + " ns not after the previous " +
                std::to_string(m.last_frame_t_ns) + " ns";
    m.Count(r);
    return r;
  }
  m.have_last_frame = true;
  m.last_frame_t_ns = frame.t_ns;
  m.pending.push_back(frame);
  while (static_cast<int>(m.pending.size()) > m.options.max_pending_frames) {
    FrameResult r;
    r.t_cam_ns = m.pending.front().t_ns;
    r.status = FrameStatus::kDropped;
    r.message = "pending-frame queue full (max_pending_frames) while waiting for IMU";
    m.pending.pop_front();
    m.Count(r);
    m.deferred.push_back(r);
  }
  std::vector<FrameResult> done;
  m.ProcessPending(&done);
  FrameResult mine;
  bool found = false;
  for (const FrameResult& r : done) {
    if (r.t_cam_ns == frame.t_ns) {
      mine = r;
      found = true;
    } else {
      m.deferred.push_back(r);
    }
  }
  if (!found) {
    mine.t_cam_ns = frame.t_ns;
    mine.t_imu_ns = m.TargetTime(frame);
    mine.status = FrameStatus::kDeferred;
  }
  return mine;
}

std::vector<FrameResult> Estimator::TakeDeferredResults() {
  std::vector<FrameResult> out;
  out.swap(impl_->deferred);
  return out;
}

int Estimator::pending_frames() const { return static_cast<int>(impl_->pending.size()); }
bool Estimator::initialized() const { return impl_->initialized; }
bool Estimator::stopped() const { return impl_->stopped; }
std::string Estimator::stop_reason() const { return impl_->stop_reason; }
const EstimatorCounters& Estimator::counters() const { return impl_->counters; }
const EstimatorOptions& Estimator::options() const { return impl_->options; }
const State& Estimator::state() const { return *impl_->state; }

namespace {
Eigen::Vector3d SigmaOf(const State& s, const Variable& v, int offset) {
  if (!v.estimated()) return Eigen::Vector3d::Zero();
  return s.covariance().block<3, 3>(v.id() + offset, v.id() + offset).diagonal().cwiseSqrt();
}
}  // namespace

EstimateSnapshot Estimator::estimate() const {
  const State& s = *impl_->state;
  EstimateSnapshot e;
  const ImuStateValue& x = s.imu().value();
  e.t_ns = s.t_ns();
  e.q_G_I = x.q_G_I;
  e.p_G_I = x.p_G_I;
  e.v_G_I = x.v_G_I;
  e.bg_rad_s = x.bg_rad_s;
  e.ba_mps2 = x.ba_mps2;
  e.q_C_I = s.extrinsics().q_C_I();
  e.p_C_I = s.extrinsics().p_C_I();
  e.td_s = s.td().td_s();
  e.sigma_theta_G_rad = SigmaOf(s, s.imu(), ImuState::kTheta);
  e.sigma_p_G_I_m = SigmaOf(s, s.imu(), ImuState::kP);
  e.sigma_v_G_I_mps = SigmaOf(s, s.imu(), ImuState::kV);
  e.sigma_bg_rad_s = SigmaOf(s, s.imu(), ImuState::kBg);
  e.sigma_ba_mps2 = SigmaOf(s, s.imu(), ImuState::kBa);
  e.sigma_phi_C_rad = SigmaOf(s, s.extrinsics(), Extrinsics::kPhi);
  e.sigma_p_C_I_m = SigmaOf(s, s.extrinsics(), Extrinsics::kP);
  if (s.td().estimated()) e.sigma_td_s = std::sqrt(s.covariance()(s.td().id(), s.td().id()));
  if (const BoardGravity* b = s.board_gravity()) {
    e.has_board = true;
    e.R_G_B = b->R_G_B();
    if (b->estimated()) {
      e.sigma_board_rad = s.covariance().block<2, 2>(b->id(), b->id()).diagonal().cwiseSqrt();
    }
  }
  return e;
}

EstimationError Estimator::ErrorAgainst(const GroundTruthSample& truth,
                                        const CameraImuCalibration& true_calibration) const {
  const State& s = *impl_->state;
  EstimationError err;
  const ImuStateValue& x = s.imu().value();
  ImuStateValue t = x;  // missing truth components -> zero error
  t.q_G_I = truth.q_G_I.normalized();
  t.p_G_I = truth.p_G_I;
  err.has_velocity = truth.has_velocity;
  err.has_biases = truth.has_biases;
  if (truth.has_velocity) t.v_G_I = truth.v_G_I;
  if (truth.has_biases) {
    t.bg_rad_s = truth.bg_rad_s;
    t.ba_mps2 = truth.ba_mps2;
  }
  err.imu = ImuStateValue::BoxMinus(t, x);
  if (s.imu().estimated()) err.P_imu = s.Covariance(s.imu());
  err.extrinsics.head<3>() =
      so3::LogQuat(true_calibration.q_C_I.normalized() * s.extrinsics().q_C_I().conjugate());
  err.extrinsics.tail<3>() = true_calibration.p_C_I - s.extrinsics().p_C_I();
  err.extrinsics_estimated = s.extrinsics().estimated();
  if (err.extrinsics_estimated) err.P_extrinsics = s.Covariance(s.extrinsics());
  err.td_s = true_calibration.td_s - s.td().td_s();
  err.td_estimated = s.td().estimated();
  if (err.td_estimated) err.P_td = s.covariance()(s.td().id(), s.td().id());
  return err;
}

}  // namespace tdvio

#include "tdvio/filter/estimator.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <deque>
#include <iomanip>
#include <sstream>

#include <Eigen/Geometry>

#include "tdvio/core/error.h"
#include "tdvio/core/time.h"
#include "tdvio/math/so3.h"
#include "tdvio/propagation/imu_buffer.h"
#include "tdvio/propagation/propagator.h"
#include "tdvio/state/state.h"
#include "tdvio/state/state_helper.h"
#include "tdvio/filter/first_window.h"
#include "tdvio/filter/map_mode.h"
#include "tdvio/filter/msckf_mode.h"
#include "tdvio/filter/static_init.h"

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
  pnp_outlier += o.pnp_outlier;
  gated += o.gated;
  unused_track += o.unused_track;
}

namespace {

// CPU time of the calling thread in ms (0 if the clock is unavailable).
double ThreadCpuMs() {
  timespec ts{};
  if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts) != 0) return 0.0;
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}

PropagatorOptions ToPropagatorOptions(const EstimatorOptions& o) {
  PropagatorOptions p;
  p.gravity_mps2 = o.gravity_mps2;
  p.max_imu_gap_s = o.max_imu_gap_s;
  p.td_model = o.td_model;
  p.td_random_walk_sigma = o.td_random_walk_sigma;
  // First-estimate Jacobians in propagation keep yaw and global position unobservable in
  // the linearised VIO system (docs/math/propagation.md); with a known map they are observable.
  p.use_fej = o.mode == FilterMode::kMsckf && o.msckf.use_fej;
  // Full FEJ Phi for the FEJ updates; with the OC updates the observability-constrained
  // Phi (PropagatorOptions::oc_phi, docs/math/msckf.md).
  p.oc_phi = o.msckf.jacobians != MsckfJacobians::kFej;
  return p;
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
  if (o.mode != FilterMode::kMap && o.mode != FilterMode::kMsckf) {
    throw InputError("Estimator: mode '" + FilterModeName(o.mode) +
                     "' is not implemented (map or msckf)");
  }
  return o;
}

// The IMU yaml's white-noise densities times options.imu_noise_scale.
ImuNoise ScaledNoise(const EstimatorOptions& o, ImuNoise n) {
  n.gyro_noise_density *= o.imu_noise_scale;
  n.accel_noise_density *= o.imu_noise_scale;
  return n;
}

}  // namespace

// Shared part: options, IMU buffer, propagation, frame deferral, initialisation and the
// initial covariance. The per-mode update lives in MapMode / MsckfMode.
struct Estimator::Impl {
  Impl(const EstimatorOptions& o, const CameraImuCalibration& c, const ImuNoise& n)
      : options(Validated(o, c, n)),
        calib(c),
        noise(ScaledNoise(options, n)),
        propagator(ToPropagatorOptions(o), noise),
        state(std::make_unique<State>(ImuStateValue(), c.q_C_I, c.p_C_I, c.td_s, 0)),
        first_window(o.mode == FilterMode::kMsckf && o.msckf.relinearize_first_window &&
                         o.estimate_td,
                     4 * (o.msckf.max_clones + 1), o.msckf.relinearize_min_td_change_s) {
    if (options.mode == FilterMode::kMsckf) {
      msckf = std::make_unique<MsckfMode>(options, c.intrinsics);
    } else {
      map = std::make_unique<MapMode>(options, c.intrinsics);
    }
  }

  EstimatorOptions options;
  CameraImuCalibration calib;
  ImuNoise noise;
  Propagator propagator;
  std::unique_ptr<MapMode> map;      // mode kMap
  std::unique_ptr<MsckfMode> msckf;  // mode kMsckf
  std::unique_ptr<State> state;
  FirstWindowRecorder first_window;
  bool relinearize_due = false;    // once the IMU covers the recorded window at the new td
  std::string relinearize_message;  // for the next frame's result
  ImuBuffer imu;
  bool initialized = false;
  bool stopped = false;
  std::string stop_reason;
  bool has_gt_init = false;
  GroundTruthSample gt_init;
  Eigen::Matrix3d gt_R_G_B = Eigen::Matrix3d::Identity();
  bool have_last_frame = false;
  int64_t last_frame_t_ns = 0;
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
  // One frame of an initialised filter: propagate to its IMU time and update.
  void Step(const CameraFrame& frame, int64_t t_target, FrameResult* res);
  // The MSCKF's first window again from the initial guess, td at its current estimate
  // (filter/first_window.h); says what it did in *message.
  void RelinearizeFirstWindow(std::string* message);
  // Runs a due re-linearisation once the IMU covers the recorded window's last frame at
  // the new td (its IMU time moved with td).
  void MaybeRelinearize() {
    if (!relinearize_due || stopped) return;
    if (imu.empty() || imu.newest_t_ns() < first_window.last_frame_t_ns() +
                                               SecondsToNs(state->td().td_s())) {
      return;
    }
    relinearize_due = false;
    RelinearizeFirstWindow(&relinearize_message);  // keeps the filter if it fails
  }
  bool Guess(const CameraFrame& frame, int64_t t_target, InitGuess* g, std::string* why);
  void BuildState(const InitGuess& g, int64_t t_target, double td_s, std::string* why);
  // The mode's update with the frame at the propagated state (timed).
  void UpdateWith(const CameraFrame& frame, const Eigen::Vector3d& w_I, FrameResult* res);
  void Count(const FrameResult& r) {
    counters.observations.Add(r.observations);
    counters.msckf.Add(r.msckf);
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
    MaybeRelinearize();
    while (!pending.empty() && (stopped || Processable(pending.front()))) {
      FrameResult r = Process(pending.front());
      pending.pop_front();
      Count(r);
      out->push_back(r);
      MaybeRelinearize();
    }
  }
};

bool Estimator::Impl::Guess(const CameraFrame& frame, int64_t t_target, InitGuess* g,
                            std::string* why) {
  const InitOptions& io = options.init;
  if (io.mode == InitMode::kGroundTruth) {
    if (!has_gt_init) {
      *why = "init mode groundtruth: SetGroundTruthInit() has not been called";
      return false;
    }
    if (!imu.Covers(gt_init.t_ns)) {
      *why = "ground-truth init time is not covered by the IMU data";
      return false;
    }
    g->x.q_G_I = gt_init.q_G_I.normalized();
    g->x.p_G_I = gt_init.p_G_I;
    if (gt_init.has_velocity) g->x.v_G_I = gt_init.v_G_I;
    if (gt_init.has_biases) {
      g->x.bg_rad_s = gt_init.bg_rad_s;
      g->x.ba_mps2 = gt_init.ba_mps2;
    }
    g->t_ns = gt_init.t_ns;
    g->from_ground_truth = true;
    g->has_velocity = gt_init.has_velocity;
    g->has_biases = gt_init.has_biases;
    g->board = map && map->frame() == LandmarkFrame::kBoard;
    g->R_G_B = gt_R_G_B;
    return true;
  }
  if (map) return map->StaticInit(frame, t_target, imu, calib, g, why);
  return ImuStaticInit(imu, t_target, io, options.gravity_mps2, g, why);
}

FrameResult Estimator::Impl::Initialize(const CameraFrame& frame, int64_t t_target) {
  FrameResult res;
  res.t_cam_ns = frame.t_ns;
  res.t_imu_ns = t_target;
  res.status = FrameStatus::kNotInitialized;
  InitGuess g;
  if (!Guess(frame, t_target, &g, &res.message)) return res;
  BuildState(g, t_target, calib.td_s, &res.message);
  if (!initialized) return res;
  // The MSCKF's window starts with this frame (Process): recorded for a re-run.
  if (msckf && state->t_ns() == t_target) first_window.Start(g, state->td().td_s(), frame);
  res.t_imu_ns = state->t_ns();
  res.status = FrameStatus::kInitialized;
  return res;
}

// The state of the guess, then its covariance: IMU, extrinsics, td, board gravity. A guess
// from a camera pose inherits the extrinsic, td and board errors (with correlations).
void Estimator::Impl::BuildState(const InitGuess& g, int64_t t_target, double td_s,
                                  std::string* why) {
  const InitOptions& io = options.init;
  const ImuStateValue& x = g.x;
  const bool board = g.board;
  auto st = std::make_unique<State>(x, calib.q_C_I, calib.p_C_I, td_s, g.t_ns);
  if (options.mode == FilterMode::kMsckf) {
    CovarianceCheckOptions check = st->covariance_check();
    check.full_check_interval = options.msckf.full_check_interval;
    st->set_covariance_check(check);
  }
  const Eigen::Matrix<double, 15, 1> sig =
      io.PriorSigmas(g.from_ground_truth, g.has_velocity, g.has_biases);
  std::vector<Variable*> vars = {&st->imu()};
  std::vector<Eigen::MatrixXd> priors = {Eigen::MatrixXd(sig.array().square().matrix().asDiagonal())};
  std::vector<Eigen::MatrixXd> jac;  // d imu error / d variable error (camera-pose init)
  const bool pnp = g.from_camera_pose;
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
    vars.push_back(&st->CreateBoardGravity(g.R_G_B));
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
  if (g.t_ns < t_target) {
    const PropagationResult pr = propagator.Propagate(imu, t_target, st.get());
    if (!pr.ok) {
      *why = "init: propagation to the frame: " + pr.message;
      return;
    }
  }
  for (Variable* v : st->estimated_variables()) v->SaveFirstEstimate();
  state = std::move(st);
  initialized = true;
}

void Estimator::Impl::UpdateWith(const CameraFrame& frame, const Eigen::Vector3d& w_I,
                                 FrameResult* res) {
  const double cpu0_ms = ThreadCpuMs();
  const auto t0 = std::chrono::steady_clock::now();
  const ModeUpdate u = map ? map->Update(state.get(), frame, w_I)
                           : msckf->ProcessFrame(state.get(), frame, w_I);
  res->update_wall_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  res->update_cpu_ms = ThreadCpuMs() - cpu0_ms;
  res->observations = u.observations;
  res->msckf = u.msckf;
  res->linearisations = u.linearisations;
  if (res->status != FrameStatus::kInitialized) res->status = u.status;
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
      if (!initialized) return res;
      imu.PruneBefore(state->t_ns() - SecondsToNs(1.0));
      // The MSCKF starts its window with the initialising frame (the map mode does not
      // update with it: its pose came from this frame's PnP).
      if (msckf && state->t_ns() == t_target) {
        const Eigen::Vector3d w_I =
            imu.Interpolate(t_target).w_I_rad_s - state->imu().value().bg_rad_s;
        UpdateWith(frame, w_I, &res);
      }
      return res;
    }
    Step(frame, t_target, &res);
    if (!relinearize_message.empty()) {
      res.message += (res.message.empty() ? "" : "; ") + relinearize_message;
      relinearize_message.clear();
    }
    if (first_window.recording() && res.status != FrameStatus::kDropped) {
      first_window.Add(frame);
      if (msckf->updates_done() > 0 && first_window.ShouldRelinearize(state->td().td_s())) {
        relinearize_due = true;
      }
    }
  } catch (const FilterError& e) {
    Stop(e.what());
    res.status = FrameStatus::kStopped;
    res.message = e.what();
  }
  return res;
}

void Estimator::Impl::Step(const CameraFrame& frame, int64_t t_target, FrameResult* res) {
  // The MSCKF needs a new clone time; the map mode may update twice at one time.
  const bool behind = msckf ? t_target <= state->t_ns() : t_target < state->t_ns();
  if (behind) {
    res->status = FrameStatus::kDropped;
    std::ostringstream os;
    os << "frame IMU time " << t_target << " ns is " << (t_target == state->t_ns() ? "at" : "before")
       << " the state time " << state->t_ns() << " ns";
    res->message = os.str();
    return;
  }
  const PropagationResult pr = propagator.Propagate(imu, t_target, state.get());
  if (!pr.ok) {
    res->status = FrameStatus::kDropped;
    res->message = "propagation: " + pr.message;
    return;
  }
  if (pr.gaps > 0) res->message = pr.message;
  // While the first window is recorded, its IMU data stays (it may be run again).
  if (!first_window.recording()) imu.PruneBefore(state->t_ns());
  UpdateWith(frame, pr.w_I_rad_s, res);
}

void Estimator::Impl::RelinearizeFirstWindow(std::string* message) {
  const double td_s = state->td().td_s();
  const double moved_ms = 1e3 * (td_s - first_window.start_td_s());
  const InitGuess g = first_window.guess();
  const std::vector<CameraFrame> frames = first_window.TakeFrames();
  // The window starts at the first frame whose new IMU time is not before the guess (a
  // guess cannot be propagated backwards; with td moved back, a frame or two drop out).
  size_t first = 0;
  while (first + 1 < frames.size() && frames[first].t_ns + SecondsToNs(td_s) < g.t_ns) ++first;
  const int64_t t0 = frames[first].t_ns + SecondsToNs(td_s);
  std::string why;
  if (first + 1 >= frames.size() || t0 < g.t_ns) {
    why = "td moved back beyond the window";
  } else if (!imu.Covers(g.t_ns) || !imu.Covers(t0)) {
    why = "the IMU data no longer covers the initial guess";
  }
  // The current filter stays if the rebuild or the re-run fails.
  std::unique_ptr<State> old_state = std::move(state);
  std::unique_ptr<MsckfMode> old_mode = std::move(msckf);
  int dropped = 0;
  try {
    msckf = std::make_unique<MsckfMode>(options, calib.intrinsics);
    if (why.empty()) BuildState(g, t0, td_s, &why);
    if (why.empty() && state && state->t_ns() != t0) why = "the rebuilt state is not at the first frame";
    if (why.empty()) {
      FrameResult r;
      const Eigen::Vector3d w_I0 = imu.Interpolate(t0).w_I_rad_s - state->imu().value().bg_rad_s;
      UpdateWith(frames[first], w_I0, &r);
      for (size_t k = first + 1; k < frames.size(); ++k) {
        r = FrameResult();
        Step(frames[k], TargetTime(frames[k]), &r);
        if (r.status == FrameStatus::kDropped) ++dropped;
      }
    }
  } catch (const FilterError& e) {
    why = e.what();
  }
  if (!why.empty() || !state) {
    state = std::move(old_state);
    msckf = std::move(old_mode);
    *message = "first window not re-linearised: " + (why.empty() ? std::string("no state") : why);
    return;
  }
  std::ostringstream os;
  os << "first window re-linearised at td " << std::fixed << std::setprecision(3) << 1e3 * td_s
     << " ms (the first update had moved td by " << moved_ms << " ms";
  if (first > 0) os << "; " << first << " frame(s) before the initial guess left out";
  if (dropped > 0) os << "; " << dropped << " frame(s) dropped in the re-run";
  os << ")";
  *message = os.str();
}

Estimator::Estimator(const EstimatorOptions& options, const CameraImuCalibration& initial_calibration,
                     const ImuNoise& imu_noise)
    : impl_(std::make_unique<Impl>(options, initial_calibration, imu_noise)) {}
Estimator::~Estimator() = default;
Estimator::Estimator(Estimator&&) noexcept = default;
Estimator& Estimator::operator=(Estimator&&) noexcept = default;

void Estimator::SetMapLandmarks(const std::vector<Landmark>& landmarks, LandmarkFrame frame) {
  if (!impl_->map) {
    throw InputError("Estimator::SetMapLandmarks: only in map mode (mode is " +
                     FilterModeName(impl_->options.mode) + ")");
  }
  impl_->map->SetLandmarks(landmarks, frame);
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

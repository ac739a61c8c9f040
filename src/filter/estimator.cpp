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
#include "camera/camera_model.h"
#include "filter/estimator_mode.h"
#include "filter/first_window_driver.h"
#include "filter/health_monitor.h"
#include "filter/identifiability_monitor.h"
#include "filter/initial_state.h"
#include "filter/msckf_mode.h"
#include "filter/static_init.h"
#include "filter/window_velocity.h"
#include "propagation/imu_buffer.h"
#include "propagation/propagator.h"
#include "state/state.h"
#include "state/state_helper.h"

namespace tdvio {

namespace {

// CPU time of the calling thread in ms (0 if the clock is unavailable).
double ThreadCpuMs() {
  timespec ts{};
  if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts) != 0) return 0.0;
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}

// The propagation options, with the first-estimate Jacobians the mode needs: FEJ in
// propagation keeps yaw and global position unobservable in the linearised VIO system
// (docs/math/propagation.md); with a known map they are observable. Full FEJ Phi for the FEJ
// updates; with the OC updates the observability-constrained Phi (docs/math/msckf.md).
PropagatorOptions PropagationFor(const EstimatorOptions& o, const EstimatorMode& mode) {
  PropagatorOptions p = o.propagation;
  p.use_fej = mode.UsesFirstEstimates();
  p.oc_phi = o.msckf.updater.jacobians != MsckfJacobians::kFej;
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
  return o;
}

}  // namespace

// Shared part: options, IMU buffer, propagation, frame deferral, initialisation and the
// initial covariance. The per-mode update lives in MapMode / MsckfMode.
struct Estimator::Impl : FirstWindowHost {
  Impl(const EstimatorOptions& o, const CameraImuCalibration& c, const ImuNoise& n)
      : options(Validated(o, c, n)),
        calib(c),
        mode(MakeEstimatorMode(options, c.intrinsics)),
        propagator(PropagationFor(options, *mode), n),
        state(std::make_unique<State>(ImuStateValue(), c.q_C_I, c.p_C_I, c.td_s, 0)),
        first_window(options, mode->FirstWindowFrames()),
        monitor(options.health),
        identifiability(options.identifiability, n.gyro_noise_density, n.accel_noise_density) {
    calib_prior.q_C_I = c.q_C_I;
    calib_prior.p_C_I = c.p_C_I;
    calib_prior.td_s = c.td_s;
  }

  EstimatorOptions options;
  CameraImuCalibration calib;
  std::unique_ptr<EstimatorMode> mode;
  Propagator propagator;
  std::unique_ptr<State> state;
  FirstWindowDriver first_window;
  HealthMonitor monitor;
  FilterHealth health;
  IdentifiabilityMonitor identifiability;
  // The calibration the next (re-)initialisation starts from: the initial guess, or after a
  // loss the values and covariance learned so far (with the board tilt).
  CalibrationPrior calib_prior;
  bool recovering = false;
  bool has_known_board = false;
  Eigen::Matrix3d known_R_G_B = Eigen::Matrix3d::Identity();
  ImuStateValue recovery_x;  // the IMU state at the loss (MSCKF recovery)
  int64_t recovery_t_ns = 0;
  std::string pending_loss;  // declared by a kept re-run's monitor (AdoptMonitor)
  bool starved = false;      // the loss is a starvation: over at the next update
  ImuBuffer imu;
  bool initialized = false;
  bool flushing = false;  // Flush(): the input has ended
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
  // The IMU covers the frame's IMU time, and the mode's look-ahead beyond it (waived at the
  // end of the input, Flush).
  bool Processable(const CameraFrame& f) const {
    if (imu.empty()) return false;
    const int64_t lookahead = initialized && !flushing ? mode->imu_lookahead_ns(*state) : 0;
    return imu.newest_t_ns() >= TargetTime(f) + lookahead;
  }

  void Stop(const std::string& why) {
    stopped = true;
    stop_reason = why;
  }

  FrameResult Process(const CameraFrame& frame);
  FrameResult Initialize(const CameraFrame& frame, int64_t t_target);
  // One frame of an initialised filter: propagate to its IMU time and update.
  void Step(const CameraFrame& frame, int64_t t_target, FrameResult* res);
  // FirstWindowHost (filter/first_window_driver.h): the first window's re-runs.
  const State& filter_state() const override { return *state; }
  const EstimatorMode& filter_mode() const override { return *mode; }
  const ImuBuffer& imu_data() const override { return imu; }
  FilterParts TakeFilter() override { return FilterParts{std::move(state), std::move(mode)}; }
  void PutFilter(FilterParts parts) override {
    state = std::move(parts.state);
    mode = std::move(parts.mode);
  }
  std::string RunWindow(const InitGuess& guess, const std::vector<CameraFrame>& frames,
                        const EstimatorMode& fresh_from, double td_s,
                        FirstWindowRun* run) override;
  // The guess's velocity error from the current state's clones of `window` and their
  // bearings (filter/window_velocity.h), for a run at td_s from the guess at t_guess_ns.
  WindowVelocityResult WindowVelocityOfState(const std::vector<CameraFrame>& window,
                                             int64_t t_guess_ns, double td_s) const;
  bool Guess(const CameraFrame& frame, int64_t t_target, InitGuess* g, std::string* why);
  // The health monitor's verdict on a processed frame; a loss is declared and, with
  // health.recover, a re-initialisation begun.
  void CheckHealth(FrameResult* res);
  // The verdict of *m on a processed frame of the current state ("" while healthy).
  std::string HealthVerdict(HealthMonitor* m, const FrameResult& res) const;
  // A kept re-run of the first window: its monitor replaces the filter's, and a loss it
  // declared during the run is declared at the next processed frame.
  void AdoptMonitor(FirstWindowRun* run) override {
    monitor = std::move(run->monitor);
    pending_loss = run->loss;
  }
  void DeclareLoss(const std::string& why, int64_t t_ns, FrameResult* res);
  void BuildState(const InitGuess& g, int64_t t_target, const CalibrationPrior& prior,
                  std::string* why);
  // The mode's update with the frame at the propagated state (timed).
  void UpdateWith(const CameraFrame& frame, const Eigen::Vector3d& w_I, FrameResult* res);
  void Count(const FrameResult& r) {
    counters.observations.Add(r.observations);
    if (r.update_rejected) ++counters.updates_rejected;
    counters.msckf.Add(r.msckf);
    switch (r.status) {
      case FrameStatus::kUpdated: ++counters.frames_used; break;
      case FrameStatus::kNoUpdate: ++counters.frames_no_update; break;
      case FrameStatus::kHeld: ++counters.frames_held; break;
      case FrameStatus::kDropped: ++counters.frames_dropped; break;
      case FrameStatus::kNotInitialized: ++counters.frames_not_initialized; break;
      case FrameStatus::kStopped: ++counters.frames_dropped; break;
      default: break;
    }
  }
  // Processes pending frames front to back while the IMU covers them (held while a coarse
  // td search waits for the IMU to cover its grid: the search re-runs the recorded frames).
  void ProcessPending(std::vector<FrameResult>* out) {
    RunDueFirstWindow();
    while (!pending.empty() &&
           (stopped || (!first_window.search_due() && Processable(pending.front())))) {
      FrameResult r = Process(pending.front());
      pending.pop_front();
      Count(r);
      out->push_back(r);
      RunDueFirstWindow();
    }
  }
  void RunDueFirstWindow() {
    if (!stopped) first_window.RunDue(this, flushing);
  }
};

bool Estimator::Impl::Guess(const CameraFrame& frame, int64_t t_target, InitGuess* g,
                            std::string* why) {
  const InitOptions& io = options.init;
  if (recovering) {
    // A re-initialisation: the map mode from its landmarks (PnP, the board tilt kept); else
    // the IMU state at the loss, moved to the frame, with the initialiser's prior.
    if (mode->has_landmarks()) {
      CameraImuCalibration c = calib;
      c.q_C_I = calib_prior.q_C_I;
      c.p_C_I = calib_prior.p_C_I;
      c.td_s = calib_prior.td_s;
      return mode->StaticGuess(frame, t_target, imu, c, g, why,
                               has_known_board ? &known_R_G_B : nullptr);
    }
    ImuStateValue x;
    const PropagationResult pr = propagator.PredictValue(imu, recovery_x, recovery_t_ns, t_target, &x);
    if (!pr.ok) {
      *why = "re-initialisation from the IMU state: " + pr.message;
      return false;
    }
    g->x = x;
    g->t_ns = t_target;
    g->board = mode->board();
    return true;
  }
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
    g->board = mode->board();
    g->R_G_B = gt_R_G_B;
    return true;
  }
  return mode->StaticGuess(frame, t_target, imu, calib, g, why, nullptr);
}

FrameResult Estimator::Impl::Initialize(const CameraFrame& frame, int64_t t_target) {
  FrameResult res;
  res.t_cam_ns = frame.t_ns;
  res.t_imu_ns = t_target;
  res.status = FrameStatus::kNotInitialized;
  // Not across an IMU gap (the data before it belong to another stretch of motion).
  const int64_t window_ns = SecondsToNs(options.init.static_window_s);
  const double gap_s = imu.MaxGapS(std::max(imu.oldest_t_ns(), t_target - window_ns), t_target);
  if (gap_s > options.health.max_imu_gap_s) {
    res.message = "waiting for IMU data without a gap over the initialisation window (a " +
                  std::to_string(gap_s) + " s gap)";
    return res;
  }
  InitGuess g;
  if (!Guess(frame, t_target, &g, &res.message)) return res;
  BuildState(g, t_target, calib_prior, &res.message);
  if (!initialized) return res;
  monitor.Reset();
  if (recovering) {
    recovering = false;
    health.lost = false;
    ++health.recoveries;
    res.message = "recovered: pose and velocity re-initialised, the calibration kept";
  } else if (mode->UpdatesInitialFrame() && state->t_ns() == t_target) {
    // The first window starts with this frame (Process): recorded for a re-run.
    first_window.Start(g, state->td().td_s(), frame);
  }
  res.t_imu_ns = state->t_ns();
  res.status = FrameStatus::kInitialized;
  return res;
}

// The state of the guess with its covariance (filter/initial_state.h), propagated to the
// frame's IMU time; its first estimates are the values there.
void Estimator::Impl::BuildState(const InitGuess& g, int64_t t_target,
                                  const CalibrationPrior& prior, std::string* why) {
  const Eigen::Vector3d w_I = imu.Covers(t_target) ? imu.Interpolate(t_target).w_I_rad_s
                                                   : Eigen::Vector3d::Zero();
  std::unique_ptr<State> st =
      MakeInitialState(g, prior, options, w_I, mode->full_check_interval());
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
  // identifiability.hold_td_when_degenerate: a consider update while td is not revealed.
  state->set_hold_td(options.identifiability.hold_td_when_degenerate &&
                     identifiability.has_verdict() &&
                     identifiability.current().status == Identifiability::kDegenerate);
  const double cpu0_ms = ThreadCpuMs();
  const auto t0 = std::chrono::steady_clock::now();
  FrameContext ctx;
  ctx.w_I_rad_s = w_I;
  ctx.imu = &imu;
  ctx.propagator = &propagator;
  const ModeUpdate u = mode->Update(state.get(), frame, ctx);
  res->update_wall_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  res->update_cpu_ms = ThreadCpuMs() - cpu0_ms;
  res->observations = u.observations;
  res->msckf = u.msckf;
  res->linearisations = u.linearisations;
  res->update_rejected = u.update_rejected;
  if (!u.message.empty()) res->message += (res->message.empty() ? "" : "; ") + u.message;
  if (res->status != FrameStatus::kInitialized) res->status = u.status;
}

FrameResult Estimator::Impl::Process(const CameraFrame& frame) {
  FrameResult res;
  res.t_cam_ns = frame.t_ns;
  const int64_t t_target = TargetTime(frame);
  res.t_imu_ns = t_target;
  identifiability.Update();  // the window up to the newest IMU sample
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
      if (mode->UpdatesInitialFrame() && state->t_ns() == t_target) {
        const Eigen::Vector3d w_I =
            imu.Interpolate(t_target).w_I_rad_s - state->imu().value().bg_rad_s;
        UpdateWith(frame, w_I, &res);
      }
      return res;
    }
    Step(frame, t_target, &res);
    if (initialized && IsProcessed(res.status)) {
      CheckHealth(&res);
      if (initialized && state->td().estimated()) {
        identifiability.AddTdSigma(state->t_ns(), state->td_sigma_s());
      }
    }
    const std::string first_window_message = first_window.TakeMessage();
    if (!first_window_message.empty()) {
      res.message += (res.message.empty() ? "" : "; ") + first_window_message;
    }
    if (initialized && res.status != FrameStatus::kDropped) {
      first_window.OnFrame(frame, *mode, state->td().td_s());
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
  const bool behind =
      mode->NeedsDistinctTimes() ? t_target <= state->t_ns() : t_target < state->t_ns();
  if (behind) {
    res->status = FrameStatus::kDropped;
    std::ostringstream os;
    os << "frame IMU time " << t_target << " ns is " << (t_target == state->t_ns() ? "at" : "before")
       << " the state time " << state->t_ns() << " ns";
    res->message = os.str();
    return;
  }
  // An IMU gap too long to propagate through (health.max_imu_gap_s): the filter's pose and
  // velocity are lost; it re-initialises from the next frames (health.recover).
  const double gap_s = imu.MaxGapS(state->t_ns(), t_target);
  if (gap_s > options.health.max_imu_gap_s) {
    res->status = FrameStatus::kDropped;
    std::ostringstream os;
    os << "an IMU gap of " << gap_s << " s before the frame (over health.max_imu_gap_s "
       << options.health.max_imu_gap_s << " s)";
    DeclareLoss(os.str(), t_target, res);
    return;
  }
  const PropagationResult pr = propagator.Propagate(imu, t_target, state.get());
  if (!pr.ok) {
    res->status = FrameStatus::kDropped;
    res->message = "propagation: " + pr.message;
    return;
  }
  if (pr.gaps > 0) res->message = pr.message;
  // While the first window is recorded or kept for a pass, its IMU data stays; else what
  // the mode needs before the state's time.
  if (!first_window.holds_window()) imu.PruneBefore(state->t_ns() - mode->imu_history_ns());
  UpdateWith(frame, pr.w_I_rad_s, res);
}

std::string Estimator::Impl::RunWindow(const InitGuess& g, const std::vector<CameraFrame>& frames,
                                       const EstimatorMode& fresh_from, double td_s,
                                       FirstWindowRun* run) {
  // The window starts at the first frame whose new IMU time is not before the guess (a
  // guess cannot be propagated backwards; with td moved back, a frame or two drop out).
  size_t first = 0;
  while (first + 1 < frames.size() && frames[first].t_ns + SecondsToNs(td_s) < g.t_ns) ++first;
  run->left_out = first;
  const int64_t t0 = frames[first].t_ns + SecondsToNs(td_s);
  if (first + 1 >= frames.size() || t0 < g.t_ns) return "td moved back beyond the window";
  if (!imu.Covers(g.t_ns) || !imu.Covers(t0)) return "the IMU data no longer covers the initial guess";
  std::string why;
  try {
    mode = fresh_from.Fresh();
    CalibrationPrior prior = calib_prior;
    prior.td_s = td_s;
    BuildState(g, t0, prior, &why);
    if (why.empty() && !state) why = "no state";
    if (why.empty() && state->t_ns() != t0) why = "the rebuilt state is not at the first frame";
    if (!why.empty()) return why;
    FrameResult r;
    const Eigen::Vector3d w_I0 = imu.Interpolate(t0).w_I_rad_s - state->imu().value().bg_rad_s;
    UpdateWith(frames[first], w_I0, &r);
    run->tracks_used += r.msckf.tracks_used;
    for (size_t k = first + 1; k < frames.size(); ++k) {
      r = FrameResult();
      Step(frames[k], TargetTime(frames[k]), &r);
      if (r.status == FrameStatus::kDropped) ++run->dropped;
      if (IsProcessed(r.status) && run->loss.empty()) run->loss = HealthVerdict(&run->monitor, r);
      if (!run->attempted && mode->first_update_attempted()) {
        run->attempted = true;
        run->attempt_failed = mode->updates_done() == 0;
        if (run->attempt_failed && options.msckf.window_velocity_solve) {
          const std::vector<CameraFrame> window(frames.begin() + static_cast<long>(first),
                                                frames.begin() + static_cast<long>(k) + 1);
          run->velocity = WindowVelocityOfState(window, g.t_ns, td_s);
        }
      }
      run->tracks_used += r.msckf.tracks_used;
    }
  } catch (const FilterError& e) {
    why = e.what();
  }
  return why;
}

WindowVelocityResult Estimator::Impl::WindowVelocityOfState(const std::vector<CameraFrame>& window,
                                                            int64_t t_guess_ns,
                                                            double td_s) const {
  const CameraModel camera(calib.intrinsics);
  return WindowVelocityErrorOf(*state, window, t_guess_ns, td_s, camera,
                               MsckfPixelSigmaPx(options) / calib.intrinsics.fu_px,
                               options.init.sigma_velocity_mps);
}

void Estimator::Impl::CheckHealth(FrameResult* res) {
  if (starved) {
    // A starved filter was not re-initialised; an update ends the loss.
    if (res->status != FrameStatus::kUpdated) return;
    starved = false;
    health.lost = false;
    ++health.recoveries;
    monitor.Reset();
    res->message += std::string(res->message.empty() ? "" : "; ") +
                    "recovered: visual updates again after starving";
    return;
  }
  std::string why;
  std::swap(why, pending_loss);
  if (why.empty()) why = HealthVerdict(&monitor, *res);
  if (!why.empty()) DeclareLoss(why, state->t_ns(), res);
}

std::string Estimator::Impl::HealthVerdict(HealthMonitor* m, const FrameResult& res) const {
  const Eigen::MatrixXd& P = state->covariance();
  const bool finite = P.allFinite();
  double v_sigma = 0.0;
  if (state->imu().estimated()) {
    const int iv = state->imu().id() + ImuState::kV;
    v_sigma = std::sqrt(P.block<3, 3>(iv, iv).diagonal().maxCoeff());
  }
  return m->AddFrame(state->t_ns(), res, state->td().td_s(), v_sigma, finite);
}

void Estimator::Impl::DeclareLoss(const std::string& why, int64_t t_ns, FrameResult* res) {
  health.lost = true;
  health.reason = why;
  health.lost_t_ns = t_ns;
  if (health.losses == 0) health.first_lost_t_ns = t_ns;
  ++health.losses;
  res->message += (res->message.empty() ? "" : "; ") + std::string("lost track: ") + why;
  // Starved: a re-initialisation cannot bring measurements back (docs/math/health.md).
  if (IsStarvedReason(why)) {
    starved = true;
    return;
  }
  if (!options.health.recover) return;
  // Re-initialise from the next frames, keeping the calibration learned so far.
  calib_prior = CalibrationPriorOf(*state);
  has_known_board = state->board_gravity() != nullptr && state->board_gravity()->estimated();
  if (has_known_board) known_R_G_B = state->board_gravity()->R_G_B();
  recovery_x = state->imu().value();
  recovery_t_ns = state->t_ns();
  mode = mode->Fresh();
  first_window.Disable();
  pending_loss.clear();
  initialized = false;
  recovering = true;
  monitor.Reset();
  res->message += "; re-initialising (health.recover)";
}

Estimator::Estimator(const EstimatorOptions& options, const CameraImuCalibration& initial_calibration,
                     const ImuNoise& imu_noise)
    : impl_(std::make_unique<Impl>(options, initial_calibration, imu_noise)) {}
Estimator::~Estimator() = default;
Estimator::Estimator(Estimator&&) noexcept = default;
Estimator& Estimator::operator=(Estimator&&) noexcept = default;

void Estimator::SetMapLandmarks(const std::vector<Landmark>& landmarks, LandmarkFrame frame) {
  impl_->mode->SetMapLandmarks(landmarks, frame);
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
  m.identifiability.AddImu(sample.t_ns, sample.w_I_rad_s, sample.a_I_mps2);
  if (m.imu.size() >= 2) {
    const auto& s = m.imu.samples();
    if (DtSeconds(s[s.size() - 1].t_ns, s[s.size() - 2].t_ns) > m.options.propagation.max_imu_gap_s) {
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

void Estimator::Flush() {
  Impl& m = *impl_;
  m.flushing = true;
  m.ProcessPending(&m.deferred);
  // What the IMU does not reach is dropped, with the reason.
  while (!m.pending.empty()) {
    FrameResult r;
    r.t_cam_ns = m.pending.front().t_ns;
    r.t_imu_ns = m.TargetTime(m.pending.front());
    r.status = FrameStatus::kDropped;
    r.message = "end of input: the IMU data end before the frame's IMU time";
    m.pending.pop_front();
    m.Count(r);
    m.deferred.push_back(r);
  }
  m.flushing = false;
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
const FilterHealth& Estimator::health() const { return impl_->health; }
const IdentifiabilityVerdict& Estimator::identifiability() const {
  return impl_->identifiability.current();
}
const std::vector<IdentifiabilitySegment>& Estimator::identifiability_segments() const {
  return impl_->identifiability.segments();
}
const EstimatorOptions& Estimator::options() const { return impl_->options; }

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
  e.clones = static_cast<int>(s.clones().size());
  const BoardGravity* board = s.board_gravity();
  if (board) {
    e.has_board = true;
    e.R_G_B = board->R_G_B();
  }
  // The snapshot's blocks, in its order, and where they sit in the state's covariance.
  struct Block {
    const Variable* var;
    int offset;
    bool* estimated;
  };
  const Block blocks[] = {{&s.imu(), EstimateSnapshot::kTheta, &e.imu_estimated},
                          {&s.extrinsics(), EstimateSnapshot::kPhiC, &e.extrinsics_estimated},
                          {&s.td(), EstimateSnapshot::kTd, &e.td_estimated},
                          {board, EstimateSnapshot::kBoard, &e.board_estimated}};
  const Eigen::MatrixXd& P = s.covariance();
  e.covariance_finite = P.allFinite();
  for (const Block& a : blocks) {
    if (a.var == nullptr || !a.var->estimated()) continue;
    *a.estimated = true;
    for (const Block& b : blocks) {
      if (b.var == nullptr || !b.var->estimated()) continue;
      e.P.block(a.offset, b.offset, a.var->size(), b.var->size()) =
          P.block(a.var->id(), b.var->id(), a.var->size(), b.var->size());
    }
  }
  return e;
}

std::vector<LandmarkEstimate> Estimator::landmarks() const {
  std::vector<LandmarkEstimate> out;
  if (!impl_->state) return out;
  const State& s = *impl_->state;
  out.reserve(s.landmarks().size());
  for (const auto& [id, lm] : s.landmarks()) {
    if (!lm->estimated()) continue;
    LandmarkEstimate e;
    e.feature_id = id;
    e.p_G_f = lm->p_G_f();
    e.P = s.Covariance(*lm);
    out.push_back(e);
  }
  return out;
}

}  // namespace tdvio

// The MSCKF's first window: when to run it again, at which td, and which run to keep.
//
// The Estimator runs the filter; FirstWindowDriver records the first window (the initial
// guess and every frame up to the first update, filter/first_window.h) and decides:
// - re-linearisation: the first update moved td by more than
//   msckf.relinearize_min_td_change_s, so the window is run again from the guess with td at
//   the update's estimate, at most msckf.relinearize_passes times;
// - coarse td search: the first update found no usable track, so the window is run at a
//   grid of td values (msckf.td_search_sigmas) and the run whose updates used the most
//   tracks is kept;
// - the window velocity solve: a re-run whose first update has no usable track is run once
//   more with the guess's velocity corrected from its clones and bearings
//   (msckf.window_velocity_solve, filter/window_velocity.h).
// docs/math/msckf.md, "Re-linearising the first window" and "The velocity error of the
// first window". It reaches the filter only through FirstWindowHost, which the Estimator
// implements: the driver holds no state or mode of its own.
#pragma once

#include <cstdint>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "tdvio/core/types.h"
#include "tdvio/filter/estimator_options.h"
#include "filter/first_window.h"
#include "filter/health_monitor.h"
#include "filter/static_init.h"
#include "filter/window_velocity.h"

namespace tdvio {

class EstimatorMode;
class ImuBuffer;
class State;

/// What one run of the first window did.
struct FirstWindowRun {
  explicit FirstWindowRun(const HealthOptions& health) : monitor(health) {}
  size_t left_out = 0;      ///< frames before the initial guess at this td
  int dropped = 0;          ///< frames dropped in the run
  int64_t tracks_used = 0;  ///< by its updates
  /// The health monitor fed with the run's own frames (it replaces the filter's when the run
  /// is kept: the monitor judges the history of the filter that runs), and the loss it
  /// declared during the run ("" if none).
  HealthMonitor monitor;
  std::string loss;
  /// The mode's deferred first update: tried within the run, and without a usable track;
  /// then the guess's velocity error from the run's clones and bearings at that frame
  /// (msckf.window_velocity_solve).
  bool attempted = false;
  bool attempt_failed = false;
  WindowVelocityResult velocity;
};

/// The filter of an Estimator (its state and its mode), moved out while a re-run replaces it.
struct FilterParts {
  std::unique_ptr<State> state;
  std::unique_ptr<EstimatorMode> mode;
};

/// The Estimator, as the first-window driver uses it.
class FirstWindowHost {
 public:
  virtual ~FirstWindowHost() = default;
  virtual const State& filter_state() const = 0;
  virtual const EstimatorMode& filter_mode() const = 0;
  virtual const ImuBuffer& imu_data() const = 0;
  /// Moves the current filter out (the host has none until PutFilter or RunWindow).
  virtual FilterParts TakeFilter() = 0;
  virtual void PutFilter(FilterParts parts) = 0;
  /// Builds the state from `guess` with td at td_s and a mode fresh from fresh_from, and runs
  /// `frames` (the initialising frame first) through it: "" or the reason it could not (the
  /// host's filter is then the caller's to restore). *run records what the run did.
  virtual std::string RunWindow(const InitGuess& guess, const std::vector<CameraFrame>& frames,
                                const EstimatorMode& fresh_from, double td_s,
                                FirstWindowRun* run) = 0;
  /// A kept run: its monitor replaces the filter's, and a loss it declared during the run is
  /// declared at the next processed frame.
  virtual void AdoptMonitor(FirstWindowRun* run) = 0;
};

class FirstWindowDriver {
 public:
  /// window_frames: the mode's first window (EstimatorMode::FirstWindowFrames; 0: none).
  FirstWindowDriver(const EstimatorOptions& options, int window_frames);

  /// Initialisation: the first window starts with this frame, from this guess and td.
  void Start(const InitGuess& guess, double td_s, const CameraFrame& frame) {
    recorder_.Start(guess, td_s, frame);
  }
  /// After a loss: the recovered filter has no first window to re-run.
  void Disable();
  /// A frame of the first window that the filter processed (not dropped): recorded; a pass
  /// or the coarse search may become due. No-op once the recording has ended.
  void OnFrame(const CameraFrame& frame, const EstimatorMode& mode, double td_s);
  /// Runs a due coarse search or pass once the IMU covers what it needs (at once when
  /// `flushing`: the input has ended). The host's filter may be replaced.
  void RunDue(FirstWindowHost* host, bool flushing);
  /// While recorded or kept for a pass: its IMU data must stay.
  bool holds_window() const { return recorder_.holds_window(); }
  /// A coarse search waits for the IMU to cover its grid: frames are held until it has run.
  bool search_due() const { return search_due_; }
  /// What the passes and searches did since the last call ("" if nothing), for a frame's
  /// result message.
  std::string TakeMessage();

 private:
  void Relinearize(FirstWindowHost* host);
  void SearchTd(FirstWindowHost* host);
  bool RetryWithWindowVelocity(FirstWindowHost* host, const std::vector<CameraFrame>& frames,
                               const EstimatorMode& fresh_from, double td_s, FirstWindowRun* run,
                               std::ostringstream* os);
  void AfterPass(const FirstWindowHost& host);
  int TdSearchExtraFrames() const;
  bool TdSearchEnabled() const;
  void AppendMessage(const std::string& text);

  EstimatorOptions options_;
  FirstWindowRecorder recorder_;
  bool relinearize_due_ = false;  ///< once the IMU covers the recorded window at the new td
  bool search_due_ = false;       ///< coarse td search, once the IMU covers its grid
  std::string message_;
};

}  // namespace tdvio

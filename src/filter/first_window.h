// Re-linearising the MSCKF's first window at the first update's td
// (docs/math/msckf.md, "Re-linearising the first window").
//
// A clone is the IMU pose at t_cam + td_hat, tied to td only to first order (eq. 37:
// d clone / d td = [R_G_I w_I; v_G_I]). Started far from the true td (30 ms), the first
// update moves td by the whole offset, and the terms that are second order in that move
// (1/2 alpha dtd^2 of rotation, 1/2 a dtd^2 and dv dtd of position: ~1 mrad and ~1 cm on
// qs-vio) stay in the window's clones and are absorbed by the gyro bias, the extrinsics
// and the yaw (qs-vio, td 30 ms from 0: IMU NEES 45 over 2.5-5 s; started at the true
// td: 17). So the Estimator records the first window (the initial guess and every frame up
// to the first update), and if the first update moved td by more than
// msckf.relinearize_min_td_change_s, it rebuilds the initial state with td's value at the
// update's estimate (its prior sigma unchanged) and runs the window again: the clones are
// then taken at nearly the right times. If that re-run's first update moves td by more than
// the threshold again (the first update of a window taken 2 sigma off lands 3-5 sigma
// short: its td move carries an error quadratic in the move), the window is run once more,
// at most msckf.relinearize_passes times in all: a Gauss-Newton iteration on td through the
// clones' times (docs/math/msckf.md, "Re-linearising the first window"). Only in the first
// window of a run. If the first update finds no usable track at all, the window is re-run
// on a grid of td values instead (coarse td search, TdSearchGrid) and the best run kept.
#pragma once

#include <cstdint>
#include <vector>

#include "tdvio/core/types.h"
#include "filter/static_init.h"

namespace tdvio {

/// The coarse td search's grid: mean_s + k step_sigma sigma_s for every integer k with
/// |k step_sigma| <= sigmas, nearest to the mean first (ties: the positive side first);
/// empty if sigmas or step_sigma is not > 0.
std::vector<double> TdSearchGrid(double mean_s, double sigma_s, double sigmas, double step_sigma);

class FirstWindowRecorder {
 public:
  /// max_frames bounds the memory (the recording stops, without re-linearising, if the
  /// first update has not come by then); min_td_change_s: see ShouldRelinearize;
  /// max_passes: re-runs of the window at most (>= 1).
  FirstWindowRecorder(bool enabled, int max_frames, double min_td_change_s, int max_passes = 1);

  /// Starts recording at initialisation: the guess the state was built from and the td
  /// value it was built with.
  void Start(const InitGuess& guess, double td_s, const CameraFrame& first_frame);
  /// Adds a frame processed during the first window (stops recording beyond max_frames).
  void Add(const CameraFrame& frame);
  /// True while the first window is being recorded.
  bool recording() const { return recording_; }
  /// True while it is recorded or its frames are kept for a pass (its IMU data must stay).
  bool holds_window() const { return recording_ || !frames_.empty(); }
  /// Called once the first update is done (ends the recording): true if td moved by more
  /// than min_td_change_s from the value the state was built with and nothing has been
  /// re-linearised yet; the frames are then kept for BeginPass.
  bool ShouldRelinearize(double td_now_s);
  /// A re-run of the window at td_s begins: counts the pass and returns the recorded frames
  /// (in order, the initialising frame first), which stay for a further pass.
  const std::vector<CameraFrame>& BeginPass(double td_s);
  /// After a pass that ran: true if its first update moved td by more than min_td_change_s
  /// from the pass's td and passes remain (the frames are kept for the next BeginPass);
  /// else the frames are released.
  bool ShouldRepeat(double td_now_s);
  /// Releases the frames (a pass that failed: no further pass).
  void Release() { frames_.clear(); }
  /// Coarse td search (msckf.td_search_sigmas): call with each recorded frame while no
  /// update has been applied; `attempted`: the mode's deferred first update has been tried.
  /// True once, extra_frames frames after the first attempt (a re-run with td moved back
  /// leaves frames before the guess out and updates that much later).
  bool ShouldSearch(bool attempted, int extra_frames);
  /// The recorded frames (in order, the initialising frame first).
  const std::vector<CameraFrame>& frames() const { return frames_; }
  /// After a pass whose re-run has not reached the first update yet (frames left out before
  /// the guess): recording goes on, and ShouldRelinearize compares with the pass's td.
  void Resume() { recording_ = !frames_.empty(); }
  const InitGuess& guess() const { return guess_; }
  /// The guess's velocity corrected (msckf.window_velocity_solve): later passes start from it.
  void CorrectGuessVelocity(const Eigen::Vector3d& dv_G) { guess_.x.v_G_I += dv_G; }
  double start_td_s() const { return start_td_s_; }
  /// Stamp of the last recorded frame (0 when none).
  int64_t last_frame_t_ns() const { return frames_.empty() ? 0 : frames_.back().t_ns; }
  bool relinearized() const { return passes_ > 0; }
  int passes() const { return passes_; }  ///< re-runs begun

 private:
  bool enabled_;
  int max_frames_;
  double min_td_change_s_;
  int max_passes_;
  bool recording_ = false;
  int passes_ = 0;
  int attempt_frames_ = -1;  ///< frames recorded at the first update's attempt; -1: none yet
  bool searched_ = false;
  InitGuess guess_;
  double start_td_s_ = 0.0;
  std::vector<CameraFrame> frames_;
};

}  // namespace tdvio

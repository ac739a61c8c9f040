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
// then taken at nearly the right times. It happens once per run.
#pragma once

#include <cstdint>
#include <vector>

#include "tdvio/core/types.h"
#include "filter/static_init.h"

namespace tdvio {

class FirstWindowRecorder {
 public:
  /// max_frames bounds the memory (the recording stops, without re-linearising, if the
  /// first update has not come by then); min_td_change_s: see ShouldRelinearize.
  FirstWindowRecorder(bool enabled, int max_frames, double min_td_change_s);

  /// Starts recording at initialisation: the guess the state was built from and the td
  /// value it was built with.
  void Start(const InitGuess& guess, double td_s, const CameraFrame& first_frame);
  /// Adds a frame processed during the first window (stops recording beyond max_frames).
  void Add(const CameraFrame& frame);
  /// True while the first window is being recorded.
  bool recording() const { return recording_; }
  /// Called once the first update is done (ends the recording): true if td moved by more
  /// than min_td_change_s from the value the state was built with and nothing has been
  /// re-linearised yet; the frames are then kept for TakeFrames.
  bool ShouldRelinearize(double td_now_s);
  /// The recorded frames (in order, the initialising frame first) and the guess; the
  /// recording is cleared and marked as used.
  std::vector<CameraFrame> TakeFrames();
  const InitGuess& guess() const { return guess_; }
  double start_td_s() const { return start_td_s_; }
  /// Stamp of the last recorded frame (0 when none).
  int64_t last_frame_t_ns() const { return frames_.empty() ? 0 : frames_.back().t_ns; }
  bool relinearized() const { return relinearized_; }

 private:
  bool enabled_;
  int max_frames_;
  double min_td_change_s_;
  bool recording_ = false;
  bool relinearized_ = false;
  InitGuess guess_;
  double start_td_s_ = 0.0;
  std::vector<CameraFrame> frames_;
};

}  // namespace tdvio

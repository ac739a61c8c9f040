// Options of the MSCKF mode (Li & Mourikis 2014 sec. 5.2; docs/math/msckf.md): clone
// window, first window, iterated updates, and the MSCKF updater's own options
// (tdvio/update/update_options.h), all in the YAML section `msckf:`.
#pragma once

#include <string>

#include "tdvio/core/constants.h"
#include "tdvio/core/options_table.h"
#include "tdvio/update/update_options.h"

namespace tdvio {

struct MsckfModeOptions {
  /// Clone window N. 15 since session 5 (docs/RESULTS.md): with the gauge-keeping
  /// re-anchoring, the step control and an 11-clone first update, the longer window is as
  /// consistent as 11 and more accurate; 11 was OpenVINS' default and ours before.
  int max_clones = 15;
  double pixel_sigma_px = 0.0;       ///< > 0: own pixel sigma; 0: update.pixel_sigma_px
  /// The updater: gate, minimum track length, Jacobians, covariance check, triangulation.
  /// In the mode the full covariance test is on (at every full_check_interval-th update) and
  /// the triangulation's parallax threshold is 0.29 deg.
  MsckfOptions updater = [] {
    MsckfOptions u;
    u.check_covariance_pd = true;
    u.triangulation.min_parallax_rad = 0.29 * kPi / 180.0;
    return u;
  }();
  /// A track ends (and is used) at this many observations; 0: max_clones. At most
  /// max_clones + 1: the update sees that many clones (the new one and the window), so such
  /// a track ends when its oldest observation would be marginalised (docs/math/msckf.md,
  /// "Integration": better on the corridor and the EuRoC early start, not yet the default).
  int max_track_length = 0;
  /// First-estimate Jacobians in propagation (Phi at the IMU's first estimates), and the
  /// clones' first estimates kept; needed by jacobians fej and oc.
  bool use_fej = true;
  /// The first update waits until the clone window is full (max_clones clones): tracks
  /// that end before are kept and used then, all in one update. Early updates on the 2-3
  /// short, low-parallax tracks that end first, with P still dominated by the priors (td,
  /// velocity, extrinsics), are far outside the linear regime (docs/math/msckf.md,
  /// "First window"); no clone is marginalised before, so nothing is lost.
  bool defer_first_update = true;
  /// Clones the deferred first update waits for: min(first_update_clones, max_clones); 0 means
  /// max_clones. The first update corrects prior-sized errors by Gauss-Newton; the longer
  /// the window it spans, the larger and less linear those errors (0.5 m/s velocity prior:
  /// 0.55 m over 11 clones at 10 Hz, 0.75 m over 15) and the less reliably it converges
  /// (docs/math/msckf.md, "First window"). Later windows are longer (max_clones).
  int first_update_clones = 11;
  /// Iterated EKF updates (re-triangulate and re-linearise at the updated clones, up to
  /// `update_iterations` linearisations; docs/math/msckf.md, "Iterated update"): the first
  /// update corrects prior-sized errors (velocity 0.5 m/s over a 1 s window = decimetres)
  /// far outside the linear regime. The first update always iterates; the next ones, up to
  /// the `iterated_updates`-th, only if their plain correction exceeds
  /// `iterate_min_correction_sigma` prior sigmas in some state component.
  /// iterated_updates = 0 or update_iterations = 1: plain EKF updates.
  int iterated_updates = 1000000;
  int update_iterations = 12;  // qs-vio seed 1 trial 40 at td 30 ms diverges with 8 (oc)
  double iterate_min_correction_sigma = 1.0;
  /// An update iterates only if re-linearising once moves its correction by at least this
  /// many prior sigmas (else the plain FEJ update; the corridor's first update is linear).
  double iterate_linear_tolerance_sigma = 0.2;
  /// Step control of the iterated update (MsckfIterationOptions::max_step_halvings): an
  /// iterate that leaves fewer than half the tracks usable is pulled half way back, up to
  /// this many times in a row; 0: off.
  int max_step_halvings = 4;
  /// When first estimates are re-anchored at the current values (msckf_mode.cpp: after the
  /// warm-up's update and after iterated updates), move the covariance with the gauge
  /// (StateHelper::ReanchorFirstEstimates, docs/math/msckf.md "Re-anchoring the first
  /// estimates"): 0 never, 1 except after the warm-up (default), 2 always.
  int reanchor_keep_gauge = 1;
  /// Re-run the first window after the first update if that update moved td by more than
  /// relinearize_min_td_change_s: the initial state is rebuilt with td at the update's value
  /// and the clones are taken again, at nearly the right times (filter/first_window.h,
  /// docs/math/msckf.md "Re-linearising the first window"). Only the run's first window;
  /// repeated while a re-run's first update moves td by more than
  /// relinearize_min_td_change_s again, up to relinearize_passes re-runs (a Gauss-Newton
  /// iteration on td through the clones' times: from 100 ms off, 2 sigma of qs-vio's prior,
  /// one re-run can land 3-5 sigma short, the next ones converge; docs/RESULTS.md §3).
  bool relinearize_first_window = true;
  double relinearize_min_td_change_s = 0.001;
  int relinearize_passes = 5;
  /// The linear range of the first update, in prior sigmas of td (qs-vio: 0.5 sigma = 25 ms
  /// off, the update lands within 0.8 of its own sigma; docs/math/msckf.md). A re-run whose
  /// first update finds no usable track (the initial velocity error can put the window's
  /// points behind the cameras at one td and not at another) is discarded, and the run
  /// before it kept, if that run moved td by at most this much and left td's sigma within
  /// it. A coarse-search run counts only if it leaves td's sigma within it. 0: never
  /// discarded, and no search run counts.
  double relinearize_linear_range_sigma = 0.5;
  /// Coarse td search (filter/first_window.h, docs/math/msckf.md "Coarse td search"): if
  /// the deferred first update finds no usable track (2 sigma of td off plus the velocity
  /// prior's error put most points behind a camera or off their rays), the recorded window
  /// is re-run with td on a grid over the prior mean ± td_search_sigmas prior sigmas, in
  /// steps of td_search_step_sigma sigmas, and the run whose first update used the most
  /// tracks is kept (and re-linearised as above). Needs relinearize_first_window; 0: off.
  double td_search_sigmas = 3.0;
  double td_search_step_sigma = 0.5;
  /// A re-run of the first window whose first update finds no usable track (the initial
  /// velocity error puts most points behind a camera, at the true td too) solves the guess's
  /// velocity error across the motion from the run's clones and bearings
  /// (filter/window_velocity.h, docs/math/msckf.md "The velocity error of the first window")
  /// and runs the window again with it corrected; kept if that run updates. A correction
  /// beyond window_velocity_max_sigmas prior velocity sigmas (init.sigma_velocity_mps) is
  /// refused.
  bool window_velocity_solve = true;
  double window_velocity_max_sigmas = 4.0;
  /// The full positive-semi-definiteness test of P (updater.check_covariance_pd) runs at
  /// every full_check_interval-th update (the cheap O(n^2) test runs at every one;
  /// CovarianceCheckOptions). The full test costs ~10% of a 15-clone update.
  int full_check_interval = 10;

  template <class Self, class Table>
  static void Fields(Self& s, Table& t) {
    t.Field("max_clones", s.max_clones, OptionRange::AtLeast(2), "clone window");
    t.Field("pixel_sigma_px", s.pixel_sigma_px, OptionRange::NonNegative(),
            "pixel noise [px]; 0: update.pixel_sigma_px");
    MsckfOptions::Fields(s.updater, t);
    t.Require(s.updater.min_track_length <= s.max_clones, "min_track_length",
              "be <= max_clones");
    t.Field("max_track_length", s.max_track_length, OptionRange::NonNegative(),
            "a track ends at this many observations; 0: max_clones");
    t.Require(s.max_track_length == 0 || (s.max_track_length >= s.updater.min_track_length &&
                                          s.max_track_length <= s.max_clones + 1),
              "max_track_length", "be 0 or in [min_track_length, max_clones + 1]");
    t.Field("use_fej", s.use_fej, OptionRange::Any(), "first-estimate Jacobians in propagation");
    t.Require(s.updater.jacobians == MsckfJacobians::kCurrent || s.use_fej, "jacobians",
              "be current without the first estimates in propagation (use_fej: false)");
    t.Field("defer_first_update", s.defer_first_update, OptionRange::Any(),
            "the first update waits for first_update_clones clones");
    t.Field("first_update_clones", s.first_update_clones, OptionRange::NonNegative(),
            "clones of the first update; 0: max_clones");
    t.Require(s.first_update_clones == 0 || s.first_update_clones >= 2, "first_update_clones",
              "be 0 (max_clones) or >= 2");
    t.Field("iterated_updates", s.iterated_updates, OptionRange::NonNegative(),
            "updates that may iterate (0: plain EKF updates)");
    t.Field("update_iterations", s.update_iterations, OptionRange::Closed(1, 20),
            "linearisations per iterated update at most");
    t.Field("iterate_min_correction_sigma", s.iterate_min_correction_sigma,
            OptionRange::NonNegative(),
            "later updates iterate when their plain correction exceeds this (prior sigmas)");
    t.Field("iterate_linear_tolerance_sigma", s.iterate_linear_tolerance_sigma,
            OptionRange::NonNegative(),
            "an update iterates only if re-linearising moves it by this much (prior sigmas)");
    t.Field("max_step_halvings", s.max_step_halvings, OptionRange::NonNegative(),
            "step control of the iterated update; 0: off");
    t.Field("reanchor_keep_gauge", s.reanchor_keep_gauge, OptionRange::Closed(0, 2),
            "re-anchored first estimates move P with the gauge: 0 never, 1 after the "
            "warm-up, 2 always");
    t.Field("relinearize_first_window", s.relinearize_first_window, OptionRange::Any(),
            "re-run the first window at the first update's td");
    t.Field("relinearize_min_td_change_s", s.relinearize_min_td_change_s,
            OptionRange::NonNegative(), "... when that update moved td by more than this [s]");
    t.Field("relinearize_passes", s.relinearize_passes, OptionRange::Closed(1, 20),
            "re-runs at most, while a re-run's first update moves td by more than that");
    t.Field("relinearize_linear_range_sigma", s.relinearize_linear_range_sigma,
            OptionRange::Closed(0.0, 10.0),
            "linear range of the first update [prior sigmas]: a re-run without a usable first "
            "update is discarded if the run before moved td and left its sigma within it; a "
            "search run counts if its td sigma is within it");
    t.Field("td_search_sigmas", s.td_search_sigmas, OptionRange::Closed(0.0, 10.0),
            "no usable track at the first update: re-run the window over td within this "
            "many prior sigmas; 0: off");
    t.Field("td_search_step_sigma", s.td_search_step_sigma, OptionRange::Closed(0.05, 5.0),
            "... in steps of this many prior sigmas");
    t.Field("window_velocity_solve", s.window_velocity_solve, OptionRange::Any(),
            "a re-run of the first window without a usable first update: solve the guess's "
            "velocity error from its bearings and run it again");
    t.Field("window_velocity_max_sigmas", s.window_velocity_max_sigmas,
            OptionRange::Closed(0.0, 100.0),
            "... refused beyond this many prior velocity sigmas");
    t.Field("full_check_interval", s.full_check_interval, OptionRange::AtLeast(1),
            "the full covariance test runs at every N-th update");
  }
  std::string validate() const;  ///< "" or the reason, naming msckf.<key>
};

}  // namespace tdvio

// Options of the EKF-SLAM mode (Li & Mourikis 2014 sec. 5.1; docs/math/slam.md), the YAML
// section `slam:` (used with mode: slam). The landmarks are initialised delayed, from the
// MSCKF clone window's triangulation; the MSCKF's options (msckf:) still set the window, the
// pixel noise, the gate, the Jacobians (fej / oc) and the triangulation.
#pragma once

#include <string>

#include "tdvio/core/options_table.h"

namespace tdvio {

struct SlamOptions {
  /// true: the SLAM + MSCKF hybrid (tracks that outlive the clone window become landmarks,
  /// the rest are MSCKF constraints); false: pure EKF-SLAM (after the first window, every
  /// well-conditioned track becomes a landmark once it spans init_observations frames; the
  /// rest are not used). Both keep the MSCKF mode's first window (docs/math/slam.md).
  bool hybrid = true;
  /// Landmarks in the state at most. At the cap a new landmark replaces the persistent one
  /// unseen the longest, or (none out of view) is not initialised: in the hybrid its track
  /// is then an MSCKF constraint.
  int max_landmarks = 50;
  /// Pure EKF-SLAM: a live track may become a landmark once it spans this many frames (and
  /// is well conditioned, below), until it reaches the MSCKF track length; 0: the MSCKF track
  /// length (msckf.max_track_length), which the hybrid always uses. A Cartesian landmark
  /// triangulated from a short baseline carries a large error into every later linearisation
  /// of its observations, and the extrinsics pay for it: on lm-room 5 frames give a T_C_I
  /// NEES of 10.1, the 15-frame track length 7.6, 20 frames with a 20-clone window 6.5
  /// (docs/RESULTS.md §12, session 12; docs/math/slam.md, "How long a baseline"). But only
  /// tracks that live that long are used: with 0 and tracks shorter than the window pure
  /// EKF-SLAM has no visual update at all (lm-loop's 15-frame tracks with 20 clones: the
  /// health monitor then declares it "starved", docs/math/health.md), so the default stays 5.
  int init_observations = 5;
  /// A landmark seen in at least this many frames is persistent: kept in the state when it
  /// leaves the view (re-observed later: loop correction) until the cap needs its room.
  /// Others are temporary: marginalised at the first frame that does not see them.
  int persistent_min_observations = 30;
  /// A track becomes a landmark only if the triangulation is well conditioned: the largest
  /// 1-sigma axis of its position from the pixel noise alone, sigma_px |R1^-1|, at most this
  /// fraction of its distance to the newest camera. A Cartesian landmark is linear enough for
  /// the EKF only then (Civera et al. 2008's linearity index of xyz: 4 sigma_d / d < ~0.1-0.2);
  /// low-parallax tracks stay MSCKF constraints (hybrid) or keep being tracked (pure).
  double max_init_relative_sigma = 0.05;
  /// No landmark is initialised while td's sigma is above this [s] (its tracks are MSCKF
  /// constraints, or wait, as in the first window): a landmark placed with td still off keeps
  /// that error. 0 = no such wait. On lm-room (docs/RESULTS.md §12) 1 ms gives 48 of 50 ok
  /// trials on both seeds instead of 48 and 42, extrinsics NEES 6.6 / 8.0 instead of 7.1 / 8.5.
  double init_max_td_sigma_s = 0.0;

  template <class Self, class Table>
  static void Fields(Self& s, Table& t) {
    t.Field("hybrid", s.hybrid, OptionRange::Any(),
            "true: SLAM + MSCKF hybrid; false: pure EKF-SLAM");
    t.Field("max_landmarks", s.max_landmarks, OptionRange::AtLeast(1),
            "landmarks in the state at most");
    t.Field("init_observations", s.init_observations, OptionRange::AtLeast(0),
            "pure EKF-SLAM: frames a track spans before it may become a landmark; 0: the "
            "MSCKF track length");
    t.Require(s.init_observations == 0 || s.init_observations >= 3, "init_observations",
              "be 0 (the MSCKF track length) or >= 3");
    t.Field("persistent_min_observations", s.persistent_min_observations,
            OptionRange::AtLeast(1),
            "a landmark seen in this many frames is kept when out of view (persistent)");
    t.Field("max_init_relative_sigma", s.max_init_relative_sigma, OptionRange::Closed(0.0, 1.0),
            "a new landmark's pixel-noise sigma at most this fraction of its distance");
    t.Field("init_max_td_sigma_s", s.init_max_td_sigma_s, OptionRange::NonNegative(),
            "no new landmark while td's sigma is above this [s]; 0: no wait");
  }
  std::string validate() const;  ///< "" or the reason, naming slam.<key>
};

}  // namespace tdvio

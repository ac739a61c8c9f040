# Pure EKF-SLAM for Li & Mourikis' Table 2 (lm-room; docs/RESULTS.md section 12): landmarks
# initialised only once td's sigma is below 1 ms (slam.init_max_td_sigma_s), and only from
# tracks that span a 20-clone window (slam.init_observations 0 = the MSCKF track length;
# 1 s at lm-room's 20 Hz, the life of its temporary points): the longer baseline is what
# makes the extrinsics consistent (docs/math/slam.md, "How long a baseline"). Tracks shorter
# than the window are not used at all, so this is for data whose features live that long.
mode: slam
slam:
  hybrid: false
  init_max_td_sigma_s: 0.001
  init_observations: 0
msckf:
  max_clones: 20

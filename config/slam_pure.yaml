# Pure EKF-SLAM (Li & Mourikis 2014 sec. 5.1; docs/math/slam.md): every track that spans the
# delayed initialisation's window (slam.init_observations frames) becomes a landmark of the
# state, up to slam.max_landmarks; no MSCKF constraints. The paper's Table 2 runs
# (docs/RESULTS.md, section 12) use it on lm-room.
mode: slam
slam:
  hybrid: false

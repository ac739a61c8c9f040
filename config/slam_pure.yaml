# Pure EKF-SLAM (Li & Mourikis 2014 sec. 5.1; docs/math/slam.md): every track that spans the
# delayed initialisation's window (slam.init_observations frames, 5 by default) becomes a
# landmark of the state, up to slam.max_landmarks; no MSCKF constraints after the first
# window. The Table 2 runs use config/slam_pure_td_wait.yaml, which initialises from longer
# tracks (docs/math/slam.md, "How long a baseline").
mode: slam
slam:
  hybrid: false

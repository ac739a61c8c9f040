# Pure EKF-SLAM (Li & Mourikis 2014 sec. 5.1; docs/math/slam.md): every track that spans the
# delayed initialisation's window (slam.init_observations frames; by default the MSCKF track
# length, msckf.max_track_length, i.e. msckf.max_clones) becomes a landmark of the state, up
# to slam.max_landmarks; no MSCKF constraints after the first window. The window is 20 clones
# (1 s at 20 Hz) rather than the default 15: the longer the baseline a Cartesian landmark is
# triangulated from, the smaller the linearisation error its later observations carry into
# the extrinsics (lm-room, Table 2 conditions: T_C_I NEES 7.6 with 15 clones, 6.5 with 20;
# docs/math/slam.md, "How long a baseline"). The paper's Table 2 runs (docs/RESULTS.md,
# section 12) use it on lm-room.
mode: slam
slam:
  hybrid: false
msckf:
  max_clones: 20

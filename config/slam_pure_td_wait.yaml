# Pure EKF-SLAM (config/slam_pure.yaml: 20-clone window, landmarks from whole-window tracks)
# with landmarks initialised only once td's sigma is below 1 ms (slam.init_max_td_sigma_s):
# docs/RESULTS.md section 12, Table 2 conditions.
mode: slam
slam:
  hybrid: false
  init_max_td_sigma_s: 0.001
msckf:
  max_clones: 20

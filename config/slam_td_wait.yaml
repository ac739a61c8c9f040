# The SLAM mode with landmarks initialised only once td has settled (sigma below 1 ms):
# docs/RESULTS.md section 12.
slam:
  init_max_td_sigma_s: 0.001

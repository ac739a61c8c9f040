# Effective config of scenario 'ks-board2' (tdvio_sim --scenario ks-board2 --print-only ...).
# Use as: tdvio_sim --config config/sim/ks-board2.yaml --seed S --out DIR; or copy and keep only
# the keys to override (every key is optional; unknown keys are errors).
scenario: ks-board2
duration_s: 6
t0_ns: 1600000000000000000
trajectory:
  position_m:
    x:
      offset: 0
      rate: 0
      terms:
        - [0.08, 0.35, 0.4]
    y:
      offset: 0
      rate: 0
      terms:
        - [0.12, 0.45, 0]
    z:
      offset: 1.2
      rate: 0
      terms:
        - [0.1, 0.3, 0.6]
        - [0.02, 1.4, 0]
  yaw_rad:
    offset: 0
    rate: 0
    terms:
      - [0.15, 0.7, 0.5]
  pitch_rad:
    offset: 0
    rate: 0
    terms:
      - [0.2, 0.45, 0]
      - [0.04, 1.6, 0.7]
  roll_rad:
    offset: 0
    rate: 0
    terms:
      - [0.3, 0.55, 1.2]
  yaw_follows_velocity: false
  R_Y_I:
    - [0, 0, 1]
    - [0, -1, 0]
    - [1, 0, 0]
imu:
  rate_hz: 100
  internal_rate_hz: 1000
  output: average
  gyroscope_noise_density: 0.00087
  gyroscope_random_walk: 2e-05
  accelerometer_noise_density: 0.002
  accelerometer_random_walk: 0.003
  bg0_rad_s: [0.002, -0.001, 0.0015]
  ba0_mps2: [0.05, 0.02, -0.04]
  bg0_sigma_rad_s: 0
  ba0_sigma_mps2: 0
  gravity_mps2: 9.81
camera:
  rate_hz: 15
  intrinsics: [458.654, 457.296, 367.215, 248.375]
  distortion_model: radtan
  distortion_coeffs: [-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05]
  resolution: [752, 480]
  T_cam_imu:
    - [0.014865542981799207, 0.9995572490081818, -0.025774436697085117, 0.065222909536]
    - [-0.999880929698289, 0.0149672133247023, 0.003756188357658466, -0.020706385493]
    - [0.004140296793906968, 0.025715529947652655, 0.999660727177961, -0.00805460246]
    - [0, 0, 0, 1]
  pixel_noise_px: 0.5
  timestamp_jitter_s: 0
  margin_s: 0.1
  border_px: 0
  min_depth_m: 0.1
time_offset:
  model: constant
  td0_s: 0.025
  rate_s_per_s: 0
  random_walk_s_per_sqrt_s: 0
landmarks:
  layout: board
  room_min_m: [-3.5, -6, 0]
  room_max_m: [3.5, 6, 5]
  wall_landmarks: 50
  tag_rows: 6
  tag_cols: 6
  tag_size_m: 0.088
  tag_spacing: 0.3
  board_center_G_m: [0.9, 0, 1.2]
  board_tilt_ypr_deg: [8, -12, 5]
  features_per_frame: 0
  spawn_min_depth_m: 5
  spawn_max_depth_m: 20
  max_track_length: 0

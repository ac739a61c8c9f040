# Effective config of scenario 'qs-vio' (tdvio_sim --scenario qs-vio --print-only ...).
# Use as: tdvio_sim --config config/sim/qs-vio.yaml --seed S --out DIR; or copy and keep only
# the keys to override (every key is optional; unknown keys are errors).
scenario: qs-vio
duration_s: 30
t0_ns: 1600000000000000000
trajectory:
  position_m:
    x:
      offset: 0
      rate: 0
      terms:
        - [3, 0.05, 0]
        - [0.3, 0.4, 0.5]
    y:
      offset: 0
      rate: 0
      terms:
        - [2, 0.1, 0]
        - [0.2, 0.5, 1]
    z:
      offset: 1.5
      rate: 0
      terms:
        - [0.5, 0.08, 0.3]
        - [0.1, 0.6, 0]
  yaw_rad:
    offset: 0
    rate: 0
    terms:
      - [0.6, 0.05, 0]
      - [0.15, 0.3, 0.2]
  pitch_rad:
    offset: 0
    rate: 0
    terms:
      - [0.15, 0.2, 0.5]
      - [0.08, 0.7, 0]
  roll_rad:
    offset: 0
    rate: 0
    terms:
      - [0.2, 0.15, 1]
      - [0.08, 0.8, 0.3]
  yaw_follows_velocity: false
  R_Y_I:
    - [0, 0, 1]
    - [0, -1, 0]
    - [1, 0, 0]
imu:
  rate_hz: 100
  internal_rate_hz: 1000
  output: average
  gyroscope_noise_density: 1e-04
  gyroscope_random_walk: 1.9393e-05
  accelerometer_noise_density: 0.001
  accelerometer_random_walk: 0.003
  bg0_rad_s: [0.001, 0.002, -0.001]
  ba0_mps2: [-0.03, 0.04, 0.02]
  bg0_sigma_rad_s: 0
  ba0_sigma_mps2: 0
  gravity_mps2: 9.81
camera:
  rate_hz: 10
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
  margin_s: 0.5
  border_px: 0
  min_depth_m: 0.1
time_offset:
  model: constant
  td0_s: 0.015
  rate_s_per_s: 0
  random_walk_s_per_sqrt_s: 0
landmarks:
  layout: none
  room_min_m: [-3.5, -6, 0]
  room_max_m: [3.5, 6, 5]
  wall_landmarks: 50
  tag_rows: 6
  tag_cols: 6
  tag_size_m: 0.088
  tag_spacing: 0.3
  board_center_G_m: [1, 0, 1.2]
  board_tilt_ypr_deg: [0, 0, 0]
  features_per_frame: 80
  spawn_min_depth_m: 2
  spawn_max_depth_m: 15
  max_track_length: 20

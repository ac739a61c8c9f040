# tdvio estimator options for calibrating against an AprilGrid board held in front of the
# camera (map mode, landmarks in the board frame B whose tilt to gravity is unknown).
# Keys not given keep their defaults; tdvio_replay prints the effective configuration.
mode: map
estimate_td: true
estimate_extrinsics: true
prior:
  td_sigma_s: 0.03                    # a hand-set offset: tens of milliseconds
  extrinsic_rotation_sigma_deg: 5     # a hand-measured rotation: several degrees per axis
  extrinsic_translation_sigma_m: 0.05 # a hand-measured lever arm: several centimetres per axis
update:
  # Corner noise of real AprilGrid detections plus what the model leaves out (board
  # flatness, motion blur at 3 rad/s). With 1.0 px the filter becomes overconfident while
  # the board is nearly still at the start and, for true offsets of +35 ms and more, gates
  # everything once the motion begins (docs/RESULTS.md, "Real data"); 2.0 px recovers every
  # injected shift from -50 to +50 ms with the same final accuracy.
  pixel_sigma_px: 2.0
  gating_probability: 0.99
propagation:
  td_model: constant
  # The IMU yaml's white-noise densities x3. A board calibration waves the rig at up to
  # 3 rad/s, where the IMU's unmodelled scale-factor and misalignment errors and vibration
  # exceed the at-rest (datasheet / Allan) densities. Measured on euroc_imu_april: with x1,
  # 20.6% of the corners fail the 0.99 gate and 202 frames end fully gated (a consistent
  # filter gates ~1%); with x3, 0.02% and 23. The replay warns when the gate rate says the
  # model is too optimistic; set 1 for an IMU model identified under motion.
  imu_noise_scale: 3.0


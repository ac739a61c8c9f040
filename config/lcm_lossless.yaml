# tdvio_lcm_node --config for playing a log to the node (lcm-logplayer) without losing a frame:
# the streaming estimator blocks instead of dropping (the handler thread waits for the filter;
# IMU-rate messages wait with it), and LCM queues enough messages meanwhile (beyond its queue
# LCM drops the oldest without counting them). Live on a robot keep the defaults
# (drop_oldest: frames dropped and counted when the filter falls behind). Estimator keys may
# be added at the top level (tdvio_config lists them).
lcm_node:
  imu_lcm_queue: 100000
  frame_lcm_queue: 2000
  streaming:
    frame_policy: block
    max_imu_lead_s: 0
    imu_queue_capacity: 100000

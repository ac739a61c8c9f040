# The noise densities that Kalibr's kalibr_calibrate_imu_camera prints as its example
# imu.yaml for the ADIS16448 (the VI-Sensor's IMU), beside an example aprilgrid.yaml that is
# EuRoC's board (6x6, tagSize 0.088, tagSpacing 0.3). Used in docs/RESULTS.md sec. 13 to
# test whether EuRoC's published calibration was weighted this way; the dataset's own
# imu.yaml (../shared/data/euroc_imu_april/imu.yaml) is the default everywhere else.
rostopic: /imu0
update_rate: 200.0
accelerometer_noise_density: 0.006    # [m/s^2/sqrt(Hz)] (dataset's: 2.0e-3)
accelerometer_random_walk: 0.0002     # [m/s^3/sqrt(Hz)] (3.0e-3)
gyroscope_noise_density: 0.0004       # [rad/s/sqrt(Hz)] (1.6968e-4)
gyroscope_random_walk: 4.0e-06        # [rad/s^2/sqrt(Hz)] (1.9393e-5)

// IMU-only test of "at rest" and of the start of motion, used by the MSCKF's static
// initialisation (filter/static_init.h, docs/math/static_init.md). A platform on the ground
// with spinning rotors vibrates (EuRoC V1_01: specific-force std up to 1 m/s^2 per sample
// before take-off) while its short-time means stay put; so the tests compare means over
// short sub-windows, not single samples.
#pragma once

#include <cstdint>

#include <Eigen/Core>

#include "propagation/imu_buffer.h"

namespace tdvio {

/// Statistics of the IMU samples with t0_ns <= t_ns <= t1_ns.
struct ImuWindowStats {
  int n = 0;                                          ///< samples in the window
  Eigen::Vector3d mean_w_rad_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d mean_f_mps2 = Eigen::Vector3d::Zero();  ///< mean specific force
  double f_norm_std_mps2 = 0.0;                       ///< std of the per-sample |f|
  /// Largest distance of a sub-window mean (sub-windows of sub_window_s from t0_ns; the
  /// last, partial one included when it has >= 2 samples) from the window mean.
  double max_sub_dev_w_rad_s = 0.0;
  double max_sub_dev_f_mps2 = 0.0;
};

/// False (stats->n = number found) when the window holds fewer than 2 samples.
/// sub_window_s <= 0: no sub-windows (max_sub_dev_* stay 0).
bool ComputeImuWindowStats(const ImuBuffer& imu, int64_t t0_ns, int64_t t1_ns,
                           double sub_window_s, ImuWindowStats* stats);

}  // namespace tdvio

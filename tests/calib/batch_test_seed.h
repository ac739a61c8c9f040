// The seed of the batch calibration's simulation tests (both motion models): the truth moved
// by 2 deg (about (1, -1, 1)), 3 cm, and td = 0 (the ks-board scenarios' true td is 25 ms).
#pragma once

#include <Eigen/Core>

#include "tdvio/calib/batch_calibration.h"
#include "tdvio/core/constants.h"
#include "math/so3.h"
#include "sim/simulator.h"

namespace tdvio {
namespace testing {

inline BatchSeed OffSeed(const sim::SimTruth& truth) {
  CameraImuCalibration c = truth.calib;
  c.q_C_I = (so3::ExpQuat(Eigen::Vector3d(1, -1, 1).normalized() * 2.0 * kDegToRad) * c.q_C_I)
                .normalized();
  c.p_C_I += Eigen::Vector3d(0.03, -0.02, 0.01);
  c.td_s = 0.0;
  return BatchSeedFromCamchain(c);
}

}  // namespace testing
}  // namespace tdvio

#include "tdvio/eval/calibration_error.h"

#include "math/so3.h"

namespace tdvio {
namespace eval {

CalibrationError CompareCalibration(const CameraImuCalibration& estimate,
                                    const CameraImuCalibration& truth) {
  CalibrationError e;
  e.td_error_s = estimate.td_s - truth.td_s;
  e.rotation_error_vec_rad = so3::LogQuat(estimate.q_C_I * truth.q_C_I.conjugate());
  e.rotation_error_rad = e.rotation_error_vec_rad.norm();
  e.translation_error_m = estimate.p_C_I - truth.p_C_I;
  return e;
}

}  // namespace eval
}  // namespace tdvio

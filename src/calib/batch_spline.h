// The batch calibration with the continuous-time motion model (`motion: spline`, Kalibr's):
// a uniform cumulative B-spline pose on SO(3) x R^3 (spline_motion.h), the IMU samples as
// its body rate and specific force against the raw readings, the biases as splines with
// their random walk as the integrated squared derivative; board corners at the spline's
// pose at t_cam + td with td a parameter; T_C_I, gravity in B. Same frames, seed, loss,
// solver, covariance and report as the discrete model (batch_common.h).
// docs/math/batch_calibration.md, "Continuous-time motion (spline)".
#pragma once

#include "tdvio/calib/batch_calibration.h"

namespace tdvio {
namespace calib {

/// CalibrateBatch for options.motion == kSpline; `noise` already scaled by the options.
/// Throws InputError as CalibrateBatch does.
BatchCalibrationResult CalibrateBatchSpline(const Dataset& data, const ImuNoise& noise,
                                            const BatchSeed& seed,
                                            const BatchCalibrationOptions& options,
                                            const BatchProgress& progress);

}  // namespace calib
}  // namespace tdvio

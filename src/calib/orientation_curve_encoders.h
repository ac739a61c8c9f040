// Target curves of TD-ICP from angle encoders (Kelly & Sukhatme 2010, sec. 4.2.3): wheel
// odometry (yaw only) and a pan-tilt unit (two angles). The orientation is given directly:
// yaw: R = Rz(yaw), whose MRP is (0, 0, tan(yaw / 4)) - the components of the non-actuated
// axes are zero, as in the paper; pan-tilt: R = Rz(pan) Ry(tilt). Covariance of the right
// perturbation from the encoder noise on the actuated axes only (the others are known not to
// move: a small floor). No gyro bias (d_delta_d_bg = 0). Derivation: docs/math/tdicp.md.
#pragma once

#include <vector>

#include "tdvio/calib/orientation_curve.h"
#include "tdvio/calib/tdicp_encoder.h"
#include "io/encoder_csv.h"

namespace tdvio {

/// Throws InputError when sigma_rad is not > 0 or the stamps are not increasing.
OrientationCurve YawCurve(const std::vector<EncoderSample>& yaw, double sigma_rad);
OrientationCurve PanTiltCurve(const std::vector<EncoderSample>& pan_tilt, double sigma_rad);
/// YawCurve (wheel) or PanTiltCurve (pan-tilt); InputError for the IMU.
OrientationCurve EncoderCurve(TdIcpSensor sensor, const std::vector<EncoderSample>& samples,
                              double sigma_rad);

}  // namespace tdvio

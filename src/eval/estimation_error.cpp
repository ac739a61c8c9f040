#include "tdvio/eval/estimation_error.h"

#include "math/so3.h"
#include "state/imu_state.h"

namespace tdvio {

EstimationError ErrorAgainst(const EstimateSnapshot& e, const GroundTruthSample& truth,
                             const CameraImuCalibration& true_calibration) {
  EstimationError err;
  ImuStateValue x;
  x.q_G_I = e.q_G_I;
  x.p_G_I = e.p_G_I;
  x.v_G_I = e.v_G_I;
  x.bg_rad_s = e.bg_rad_s;
  x.ba_mps2 = e.ba_mps2;
  ImuStateValue t = x;  // missing truth components -> zero error
  t.q_G_I = truth.q_G_I.normalized();
  t.p_G_I = truth.p_G_I;
  err.has_velocity = truth.has_velocity;
  err.has_biases = truth.has_biases;
  if (truth.has_velocity) t.v_G_I = truth.v_G_I;
  if (truth.has_biases) {
    t.bg_rad_s = truth.bg_rad_s;
    t.ba_mps2 = truth.ba_mps2;
  }
  err.imu = ImuStateValue::BoxMinus(t, x);
  if (e.imu_estimated) err.P_imu = e.Cov<15>(EstimateSnapshot::kTheta);
  err.extrinsics.head<3>() =
      so3::LogQuat(true_calibration.q_C_I.normalized() * e.q_C_I.conjugate());
  err.extrinsics.tail<3>() = true_calibration.p_C_I - e.p_C_I;
  err.extrinsics_estimated = e.extrinsics_estimated;
  if (err.extrinsics_estimated) err.P_extrinsics = e.Cov<6>(EstimateSnapshot::kPhiC);
  err.td_s = true_calibration.td_s - e.td_s;
  err.td_estimated = e.td_estimated;
  if (err.td_estimated) err.P_td = e.P(EstimateSnapshot::kTd, EstimateSnapshot::kTd);
  return err;
}

}  // namespace tdvio

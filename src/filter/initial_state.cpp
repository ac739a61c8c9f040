#include "filter/initial_state.h"

#include <vector>

#include <Eigen/Geometry>

#include "tdvio/core/error.h"
#include "math/so3.h"
#include "state/state_helper.h"

namespace tdvio {

CalibrationPrior CalibrationPriorOf(const State& state) {
  CalibrationPrior c;
  c.q_C_I = state.extrinsics().q_C_I();
  c.p_C_I = state.extrinsics().p_C_I();
  c.td_s = state.td().td_s();
  std::vector<const Variable*> vars;
  for (const Variable* v : {static_cast<const Variable*>(&state.extrinsics()),
                            static_cast<const Variable*>(&state.td()),
                            static_cast<const Variable*>(state.board_gravity())}) {
    if (v != nullptr && v->estimated()) vars.push_back(v);
  }
  if (!vars.empty()) {
    c.has_covariance = true;
    c.covariance = state.Covariance(vars);
  }
  return c;
}

std::unique_ptr<State> MakeInitialState(const InitGuess& g, const CalibrationPrior& calib,
                                        const EstimatorOptions& options,
                                        const Eigen::Vector3d& w_I, int full_check_interval) {
  const double td_s = calib.td_s;
  const InitOptions& io = options.init;
  const ImuStateValue& x = g.x;
  const bool board = g.board;
  auto st = std::make_unique<State>(x, calib.q_C_I, calib.p_C_I, td_s, g.t_ns);
  CovarianceCheckOptions check = st->covariance_check();
  check.full_check_interval = full_check_interval;
  st->set_covariance_check(check);
  const Eigen::Matrix<double, 15, 1> sig =
      io.PriorSigmas(g.from_ground_truth, g.has_velocity, g.has_biases);
  std::vector<Variable*> vars = {&st->imu()};
  std::vector<Eigen::MatrixXd> priors = {Eigen::MatrixXd(sig.array().square().matrix().asDiagonal())};
  std::vector<Eigen::MatrixXd> jac;  // d imu error / d variable error (camera-pose init)
  const bool pnp = g.from_camera_pose;
  // PnP gives the camera pose: R_G_I = R_G_C R_C_I, p_G_I = R_G_C p_C_I + p_G_C at the
  // frame's true IMU time t_cam + td. So the IMU error depends on the extrinsic error
  // (through R_G_C), on the td error (-[R_G_I w; v] dtd) and on the board gravity.
  const Eigen::Matrix3d R_G_C = x.q_G_I.toRotationMatrix() * calib.q_C_I.conjugate().toRotationMatrix();
  if (options.estimate_extrinsics) {
    vars.push_back(&st->extrinsics());
    Eigen::Matrix<double, 6, 1> se;
    se << Eigen::Vector3d::Constant(options.prior.extrinsic_rotation_sigma_rad),
        Eigen::Vector3d::Constant(options.prior.extrinsic_translation_sigma_m);
    priors.push_back(se.array().square().matrix().asDiagonal());
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(15, 6);
    if (pnp) {
      J.block<3, 3>(ImuState::kTheta, Extrinsics::kPhi) = R_G_C;
      J.block<3, 3>(ImuState::kP, Extrinsics::kP) = R_G_C;
      // v_G_I fitted to R_G_C p_C_I + p_G_C: dv = d/dt(R_G_C) dp_C_I = R_G_C [w_C]x dp_C_I.
      J.block<3, 3>(ImuState::kV, Extrinsics::kP) = R_G_C * so3::Skew(calib.q_C_I * w_I);
    }
    jac.push_back(J);
  }
  if (options.estimate_td) {
    vars.push_back(&st->td());
    priors.push_back(Eigen::MatrixXd::Constant(1, 1, options.prior.td_sigma_s * options.prior.td_sigma_s));
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(15, 1);
    if (pnp) {
      J.block<3, 1>(ImuState::kTheta, 0) = -(x.q_G_I * w_I);
      J.block<3, 1>(ImuState::kP, 0) = -x.v_G_I;
    }
    jac.push_back(J);
  }
  if (board) {
    vars.push_back(&st->CreateBoardGravity(g.R_G_B));
    priors.push_back(Eigen::Matrix2d::Identity() * io.sigma_board_gravity_rad * io.sigma_board_gravity_rad);
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(15, 2);
    if (pnp) {
      // R_G_I = R_G_B R_B_I, p = R_G_B p_B_I, v = R_G_B v_B: a board-gravity error db
      // rotates all three (error_state.md).
      J.block<3, 2>(ImuState::kTheta, 0) = Eigen::Matrix<double, 3, 2>::Identity();
      J.block<3, 2>(ImuState::kP, 0) = -so3::Skew(x.p_G_I).leftCols<2>();
      J.block<3, 2>(ImuState::kV, 0) = -so3::Skew(x.v_G_I).leftCols<2>();
    }
    jac.push_back(J);
  }
  // P = A Sigma A^T with A = [[I, J...], [0, I]], Sigma the priors (block diagonal), or the
  // IMU prior beside the calibration's learned covariance (a re-initialisation).
  int dim = 0;
  for (const Variable* v : vars) dim += v->size();
  Eigen::MatrixXd Sigma = Eigen::MatrixXd::Zero(dim, dim);
  Eigen::MatrixXd A = Eigen::MatrixXd::Identity(dim, dim);
  int off = 0;
  for (size_t i = 0; i < vars.size(); ++i) {
    Sigma.block(off, off, vars[i]->size(), vars[i]->size()) = priors[i];
    if (i > 0) A.block(0, off, 15, vars[i]->size()) = jac[i - 1];
    off += vars[i]->size();
  }
  if (calib.has_covariance) {
    if (calib.covariance.rows() != dim - 15 || calib.covariance.cols() != dim - 15) {
      throw FilterError("MakeInitialState: the calibration covariance is " +
                        std::to_string(calib.covariance.rows()) + "x" +
                        std::to_string(calib.covariance.cols()) + ", the state has " +
                        std::to_string(dim - 15) + " calibration error components");
    }
    Sigma.bottomRightCorner(dim - 15, dim - 15) = calib.covariance;
  }
  off = 0;
  for (Variable* v : vars) {
    StateHelper::AddToCovariance(st.get(), v, Sigma.block(off, off, v->size(), v->size()));
    off += v->size();
  }
  if (pnp && board && g.board_from_accelerometer && options.estimate_extrinsics) {
    // Board gravity from the accelerometer rotated by R_B_I = R_B_C R_C_I inherits the
    // extrinsic rotation error: db = -[R_G_C dphi]_xy (+ its own error); the IMU error
    // follows through its board Jacobian (so IMU tilt stays tied to the accelerometer).
    const int ob = dim - 2, oe = 15;
    A.block<2, 3>(ob, oe + Extrinsics::kPhi) = -R_G_C.topRows<2>();
    A.block(0, oe, 15, 6) += A.block(0, ob, 15, 2) * A.block(ob, oe, 2, 6);
  }

  Eigen::MatrixXd P0 = A * Sigma * A.transpose();
  StateHelper::SetInitialCovariance(st.get(), vars, 0.5 * (P0 + P0.transpose()));
  return st;
}

}  // namespace tdvio

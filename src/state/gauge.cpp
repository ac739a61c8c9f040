#include "state/gauge.h"

#include <string>

#include <Eigen/Cholesky>

#include "tdvio/core/error.h"
#include "state/imu_state.h"
#include "state/landmark_variable.h"

namespace tdvio {

Eigen::Matrix<double, 6, 4> PoseGaugeRows(const Eigen::Vector3d& p_G_I) {
  const Eigen::Vector3d ez = Eigen::Vector3d::UnitZ();
  Eigen::Matrix<double, 6, 4> N = Eigen::Matrix<double, 6, 4>::Zero();
  N.block<3, 3>(3, 0).setIdentity();  // translation: dp = t
  N.block<3, 1>(0, 3) = ez;            // yaw: dθ = e_z
  N.block<3, 1>(3, 3) = ez.cross(p_G_I);  //    dp = e_z x p
  return N;
}

Eigen::Matrix<double, 15, 4> ImuGaugeRows(const Eigen::Vector3d& p_G_I,
                                          const Eigen::Vector3d& v_G_I) {
  static_assert(ImuState::kTheta == 0 && ImuState::kP == 3, "pose rows first");
  Eigen::Matrix<double, 15, 4> N = Eigen::Matrix<double, 15, 4>::Zero();
  N.topRows<6>() = PoseGaugeRows(p_G_I);
  N.block<3, 1>(ImuState::kV, 3) = Eigen::Vector3d::UnitZ().cross(v_G_I);  // dv = e_z x v
  return N;
}

Eigen::Matrix<double, 3, 4> LandmarkGaugeRows(const Eigen::Vector3d& p_G_f) {
  Eigen::Matrix<double, 3, 4> N;
  N.leftCols<3>().setIdentity();                      // translation: dp_f = t
  N.col(3) = Eigen::Vector3d::UnitZ().cross(p_G_f);   // yaw: dp_f = e_z x p_f
  return N;
}

Eigen::MatrixXd GaugeAtFirstEstimates(const std::vector<Variable*>& vars, const ImuState* imu) {
  int n = 0;
  for (const Variable* v : vars) n += v->size();
  Eigen::MatrixXd N = Eigen::MatrixXd::Zero(n, 4);
  int row = 0;
  for (const Variable* v : vars) {
    if (imu != nullptr && v == imu) {
      N.middleRows<15>(row) = ImuGaugeRows(imu->fej().p_G_I, imu->fej().v_G_I);
    } else if (const auto* c = dynamic_cast<const PoseVariable*>(v)) {
      N.middleRows<6>(row) = PoseGaugeRows(c->p_G_I_fej());
    } else if (const auto* f = dynamic_cast<const LandmarkVariable*>(v)) {
      N.middleRows<3>(row) = LandmarkGaugeRows(f->p_G_f_fej());
    }
    row += v->size();
  }
  return N;
}

Eigen::MatrixXd GaugeTransport(const Eigen::MatrixXd& N0, const Eigen::MatrixXd& N1) {
  if (N0.rows() != N1.rows() || N0.cols() != N1.cols()) {
    throw InputError("GaugeTransport: N0 is " + std::to_string(N0.rows()) + "x" +
                     std::to_string(N0.cols()) + ", N1 " + std::to_string(N1.rows()) + "x" +
                     std::to_string(N1.cols()));
  }
  const Eigen::MatrixXd NtN = N0.transpose() * N0;
  const Eigen::LLT<Eigen::MatrixXd> llt(NtN);
  if (llt.info() != Eigen::Success) {
    throw InputError("GaugeTransport: N0 does not have full column rank");
  }
  // (N0^T N0)^-1 N0^T, then T = I + (N1 - N0) * that.
  const Eigen::MatrixXd pinv = llt.solve(N0.transpose());
  Eigen::MatrixXd T = Eigen::MatrixXd::Identity(N0.rows(), N0.rows());
  T.noalias() += (N1 - N0) * pinv;
  return T;
}

}  // namespace tdvio

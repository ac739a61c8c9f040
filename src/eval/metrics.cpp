#include "tdvio/eval/metrics.h"

#include <cmath>
#include <sstream>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "tdvio/core/error.h"

namespace tdvio {
namespace eval {

double Rmse(const std::vector<double>& errors) {
  if (errors.empty()) throw InputError("Rmse: empty error series");
  double sum = 0.0;
  for (size_t i = 0; i < errors.size(); ++i) {
    if (!std::isfinite(errors[i])) {
      throw InputError("Rmse: error " + std::to_string(i) + " is not finite");
    }
    sum += errors[i] * errors[i];
  }
  return std::sqrt(sum / static_cast<double>(errors.size()));
}

double Rmse(const std::vector<Eigen::VectorXd>& errors) {
  if (errors.empty()) throw InputError("Rmse: empty error series");
  double sum = 0.0;
  const Eigen::Index n = errors.front().size();
  for (size_t i = 0; i < errors.size(); ++i) {
    if (errors[i].size() != n) {
      throw InputError("Rmse: error " + std::to_string(i) + " has size " +
                       std::to_string(errors[i].size()) + ", expected " + std::to_string(n));
    }
    if (!errors[i].allFinite()) {
      throw InputError("Rmse: error " + std::to_string(i) + " is not finite");
    }
    sum += errors[i].squaredNorm();
  }
  return std::sqrt(sum / static_cast<double>(errors.size()));
}

double Rmse(const std::vector<Eigen::Vector3d>& errors) {
  std::vector<Eigen::VectorXd> v(errors.begin(), errors.end());
  return Rmse(v);
}

Eigen::VectorXd RmsePerComponent(const std::vector<Eigen::VectorXd>& errors) {
  Rmse(errors);  // validates
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(errors.front().size());
  for (const auto& e : errors) sum += e.cwiseAbs2();
  return (sum / static_cast<double>(errors.size())).cwiseSqrt();
}

bool TryNees(const Eigen::VectorXd& e, const Eigen::MatrixXd& P, double* nees, std::string* why) {
  std::ostringstream msg;
  auto fail = [&]() {
    if (why) *why = msg.str();
    return false;
  };
  if (e.size() == 0) {
    msg << "Nees: empty error vector";
    return fail();
  }
  if (P.rows() != P.cols() || P.rows() != e.size()) {
    msg << "Nees: covariance is " << P.rows() << "x" << P.cols() << ", expected " << e.size()
        << "x" << e.size();
    return fail();
  }
  if (!e.allFinite() || !P.allFinite()) {
    msg << "Nees: error or covariance is not finite";
    return fail();
  }
  const double scale = std::max(P.cwiseAbs().maxCoeff(), 1e-300);
  if ((P - P.transpose()).cwiseAbs().maxCoeff() > 1e-9 * scale) {
    msg << "Nees: covariance is not symmetric (max |P - P^T| = "
        << (P - P.transpose()).cwiseAbs().maxCoeff() << ")";
    return fail();
  }
  const Eigen::MatrixXd Ps = 0.5 * (P + P.transpose());
  Eigen::LLT<Eigen::MatrixXd> llt(Ps);
  if (llt.info() != Eigen::Success || !(llt.matrixL().toDenseMatrix().diagonal().minCoeff() > 0.0)) {
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Ps, Eigen::EigenvaluesOnly);
    msg << "Nees: covariance is not positive definite (LLT failed; smallest eigenvalue "
        << es.eigenvalues().minCoeff() << ")";
    return fail();
  }
  const Eigen::VectorXd w = llt.matrixL().solve(e);  // e^T P^-1 e = |L^-1 e|^2
  *nees = w.squaredNorm();
  return true;
}

double Nees(const Eigen::VectorXd& e, const Eigen::MatrixXd& P) {
  double out = 0.0;
  std::string why;
  if (!TryNees(e, P, &out, &why)) throw InputError(why);
  return out;
}

}  // namespace eval
}  // namespace tdvio

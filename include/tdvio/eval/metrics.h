// Scalar evaluation metrics: RMSE of an error series, NEES of an error with its covariance.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

namespace tdvio {
namespace eval {

/// sqrt(mean(e_i^2)). Throws InputError for an empty series or a non-finite value.
double Rmse(const std::vector<double>& errors);

/// sqrt(mean(|e_i|^2)) over vectors (e.g. position errors -> RMSE of the error norm).
/// Throws InputError for an empty series, mixed sizes or non-finite values.
double Rmse(const std::vector<Eigen::VectorXd>& errors);
double Rmse(const std::vector<Eigen::Vector3d>& errors);

/// Per-component RMSE, sqrt(mean(e_i(k)^2)) for each k.
Eigen::VectorXd RmsePerComponent(const std::vector<Eigen::VectorXd>& errors);

/// Normalised estimation error squared, e^T P^-1 e (expected value dim(e) for a consistent
/// estimator). P must be square, of e's size, finite, symmetric (to 1e-9 relative) and
/// positive definite; otherwise InputError says which (e.g. "covariance is not positive
/// definite (LLT failed; smallest eigenvalue -1e-3)").
double Nees(const Eigen::VectorXd& error, const Eigen::MatrixXd& covariance);

/// Non-throwing form: returns false and the reason in *why (if given).
bool TryNees(const Eigen::VectorXd& error, const Eigen::MatrixXd& covariance, double* nees,
             std::string* why = nullptr);

}  // namespace eval
}  // namespace tdvio

// TD-ICP, Kelly & Sukhatme 2010 (sec. 5, Algorithm 1): the time delay tau and the rotation
// between a source orientation curve (camera) and a target curve (IMU, wheel odometry,
// pan-tilt), by registering the two curves. Derivation and choices: docs/math/tdicp.md.
//
// Sign: Kelly's tau (eq. 8, rho_D^w(t) = rho_S^w(t + tau) . rho_D^S) is the source stamp
// minus the target stamp of the same instant, so with tdvio's td (t_imu = t_cam + td,
// docs/DESIGN.md) td = -tau. The result carries both; tests/calib/tdicp_test.cpp pins it.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "tdvio/calib/orientation_curve.h"
#include "tdvio/core/options_table.h"

namespace tdvio {

/// Which target point a source point is matched with: the paper's closest target *sample*
/// (the answer is then limited by the target's sample period), or the closest point of
/// the target curve interpolated along the geodesic between samples.
enum class TdIcpVariant { kPaper, kInterpolated };
inline constexpr OptionChoice<TdIcpVariant> kTdIcpVariantChoices[] = {
    {TdIcpVariant::kPaper, "paper"}, {TdIcpVariant::kInterpolated, "interpolated"}};
inline std::string TdIcpVariantName(TdIcpVariant v) { return ChoiceName(kTdIcpVariantChoices, v); }
inline bool ParseTdIcpVariant(const std::string& s, TdIcpVariant* v) {
  return ParseChoice(kTdIcpVariantChoices, s, v);
}

struct TdIcpOptions {
  TdIcpVariant variant = TdIcpVariant::kInterpolated;
  /// delta t of Algorithm 1: the closest point is searched in [t_s - tau - dt, t_s - tau + dt]
  /// (the maximum anticipated |tau| at the start).
  double max_delay_s = 0.2;
  /// When max_delay_s exceeds this, the initial tau is the cross-correlation's (else 0).
  double coarse_delay_threshold_s = 0.05;
  /// The search window shrinks by this factor per iteration, down to min_search_window_s
  /// ("as the curves converge, the time range ... is adjusted", sec. 5).
  double window_shrink = 0.5;
  double min_search_window_s = 0.03;
  int max_iterations = 100;
  /// Converged when tau changes by less than this and the source points mapped by the
  /// rotations move by less than rotation_tolerance_rad in one iteration, with the window
  /// at its minimum.
  double tau_tolerance_s = 1e-6;
  /// ... or by less than this fraction of the result's td_sigma_s (a change that small is
  /// noise: the matches of points where a one-axis target curve turns back can alternate).
  double tau_tolerance_sigmas = 0.25;
  double rotation_tolerance_rad = 1e-7;
  /// ... or when R_S_D moves by less than this many of its standard errors (the Mahalanobis
  /// norm of its change under the fit's covariance; unobserved directions do not count).
  double rotation_tolerance_sigmas = 0.1;
  /// Pairs with a geodesic distance (eq. 14) above outlier_sigmas * RMS of all distances
  /// are rejected (sec. 7, after Rusinkiewicz & Levoy).
  double outlier_sigmas = 3.0;
  int min_pairs = 10;
  /// Estimate a gyro bias correction with the rotations (target curves that carry
  /// d_delta_d_bg; off when the bias came from a rest period).
  bool estimate_bias = true;
  /// Gauss-Newton iterations of the total least squares fit (eq. 19) per TD-ICP iteration.
  int fit_max_iterations = 10;
  /// Interpolated variant: once the search window is at its smallest, tau is estimated
  /// jointly with the rotations (each source point paired with the target at t_s - tau),
  /// where eq. 21's alternation with the fit crawls when the rotations absorb part of a
  /// time shift (slow motion, a drifting source curve). docs/math/tdicp.md.
  bool joint_refinement = true;
  int refinement_iterations = 20;

  template <class Self, class Table>
  static void Fields(Self& s, Table& t) {
    t.Choice("variant", s.variant, kTdIcpVariantChoices,
             "closest point: paper (target samples) | interpolated (between samples)");
    t.Field("max_delay_s", s.max_delay_s, OptionRange::Positive(),
            "largest |tau| expected: half-width of the first search window [s]");
    t.Field("coarse_delay_threshold_s", s.coarse_delay_threshold_s, OptionRange::NonNegative(),
            "above this max_delay_s the cross-correlation gives the initial tau [s]");
    t.Field("window_shrink", s.window_shrink, OptionRange::Closed(0.05, 1.0),
            "search window factor per iteration");
    t.Field("min_search_window_s", s.min_search_window_s, OptionRange::Positive(),
            "smallest search half-window [s]");
    t.Field("max_iterations", s.max_iterations, OptionRange::AtLeast(1), "TD-ICP iterations");
    t.Field("tau_tolerance_s", s.tau_tolerance_s, OptionRange::Positive(),
            "convergence: change of tau per iteration [s]");
    t.Field("tau_tolerance_sigmas", s.tau_tolerance_sigmas, OptionRange::NonNegative(),
            "convergence: or change of tau below this fraction of its sigma");
    t.Field("rotation_tolerance_rad", s.rotation_tolerance_rad, OptionRange::Positive(),
            "convergence: motion of the mapped source points per iteration [rad]");
    t.Field("rotation_tolerance_sigmas", s.rotation_tolerance_sigmas, OptionRange::NonNegative(),
            "convergence: or change of R_S_D below this many of its standard errors");
    t.Field("outlier_sigmas", s.outlier_sigmas, OptionRange::AtLeast(1.0),
            "reject pairs farther than this times the RMS distance");
    t.Field("min_pairs", s.min_pairs, OptionRange::AtLeast(3), "fewest inlier pairs");
    t.Field("estimate_bias", s.estimate_bias, OptionRange::Any(),
            "estimate a gyro bias correction in the fit");
    t.Field("fit_max_iterations", s.fit_max_iterations, OptionRange::AtLeast(1),
            "Gauss-Newton iterations of the fit per TD-ICP iteration");
    t.Field("joint_refinement", s.joint_refinement, OptionRange::Any(),
            "interpolated variant: refine tau jointly with the rotations at the end");
    t.Field("refinement_iterations", s.refinement_iterations, OptionRange::AtLeast(1),
            "iterations of the joint refinement");
    t.Require(s.min_search_window_s <= s.max_delay_s, "min_search_window_s",
              "be <= max_delay_s");
  }
  std::string validate() const;  ///< "" when valid, else the reason
};

/// One iteration of Algorithm 1 (after its fit and tau update).
struct TdIcpIteration {
  double tau_s = 0;
  Eigen::Quaterniond q_S_D = Eigen::Quaterniond::Identity();
  double search_window_s = 0;    ///< half-width used for the correspondences
  int pairs = 0, inliers = 0;
  double residual_rms_rad = 0;   ///< RMS geodesic distance of the inliers after the fit
};

struct TdIcpResult {
  bool converged = false;
  std::string message;           ///< why not, when !converged (or a note)
  double tau_s = 0;              ///< Kelly's tau (eq. 21)
  double td_s = 0;               ///< tdvio's td = -tau (t_imu = t_cam + td)
  double td_sigma_s = 0;         ///< standard error of the mean of eq. 21 over the inliers
  double initial_tau_s = 0;      ///< where the iterations started
  double cross_correlation_tau_s = 0;  ///< the baseline (always computed)
  Eigen::Quaterniond q_S_D = Eigen::Quaterniond::Identity();   ///< rho_D^S: R_S_D (= R_C_I)
  Eigen::Quaterniond q_D0_W = Eigen::Quaterniond::Identity();  ///< rho_w^D0
  /// Covariance of R_S_D's right perturbation, R_S_D Exp(delta) [rad^2], from the fit.
  Eigen::Matrix3d rot_cov_S_D_rad2 = Eigen::Matrix3d::Zero();
  Eigen::Vector3d bg_correction_rad_s = Eigen::Vector3d::Zero();  ///< added to the curve's bias
  int iterations = 0;
  int inliers = 0, pairs = 0;
  double residual_rms_rad = 0;
  double wall_s = 0;             ///< of the registration (curves given)
  std::vector<TdIcpIteration> history;
};

/// Algorithm 1 over the two curves, starting from the rotation q_S_D_initial (R_S_D) and,
/// unless the cross-correlation is used (max_delay_s > coarse_delay_threshold_s),
/// tau = initial_tau_s. Throws InputError when the options are invalid or a curve has
/// fewer than 3 points, non-increasing stamps or a non-finite value. When it cannot answer
/// (too few pairs, no convergence) the result has converged = false and says why.
TdIcpResult RunTdIcp(const OrientationCurve& source, const OrientationCurve& target,
                     const Eigen::Quaterniond& q_S_D_initial, const TdIcpOptions& options,
                     double initial_tau_s = 0.0);

}  // namespace tdvio

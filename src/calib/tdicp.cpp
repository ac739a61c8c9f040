// Algorithm 1 of Kelly & Sukhatme 2010 (TD-ICP). Derivation: docs/math/tdicp.md.
#include "tdvio/calib/tdicp.h"

#include <chrono>
#include <cmath>
#include <limits>

#include <Eigen/Eigenvalues>

#include "tdvio/core/error.h"
#include "calib/cross_correlation.h"
#include "calib/tdicp_closest_point.h"
#include "calib/tdicp_fit.h"
#include "core/option_check.h"
#include "math/mrp.h"
#include "math/so3.h"

namespace tdvio {

std::string TdIcpOptions::validate() const { return CheckOptions(*this, "tdicp"); }

namespace {

void CheckCurve(const OrientationCurve& c, const char* name) {
  if (c.size() < 3) {
    throw InputError(std::string("TD-ICP: the ") + name + " curve has " +
                     std::to_string(c.size()) + " points (need at least 3)");
  }
  for (size_t i = 0; i < c.size(); ++i) {
    if (!c[i].rho.allFinite() || !c[i].cov_rad2.allFinite() || !c[i].d_delta_d_bg.allFinite()) {
      throw InputError(std::string("TD-ICP: the ") + name + " curve has a non-finite value at point " +
                       std::to_string(i) + " (t_ns " + std::to_string(c[i].t_ns) + ")");
    }
    if (i > 0 && c[i].t_ns <= c[i - 1].t_ns) {
      throw InputError(std::string("TD-ICP: the ") + name +
                       " curve's stamps are not strictly increasing at point " +
                       std::to_string(i) + " (t_ns " + std::to_string(c[i].t_ns) + ")");
    }
  }
}

// The target curve with a gyro bias correction applied: R Exp(d_delta_d_bg dbg).
OrientationCurve CorrectedTarget(const OrientationCurve& target, const Eigen::Vector3d& dbg) {
  if (dbg.isZero(0.0)) return target;
  OrientationCurve out = target;
  for (OrientationSample& s : out) {
    s.rho = mrp::FromQuaternion(mrp::ToQuaternion(s.rho) * so3::ExpQuat(s.d_delta_d_bg * dbg));
  }
  return out;
}

bool TargetAt(const CurveView& D, double t, Eigen::Quaterniond* q) {
  TargetPoint p;
  if (!TargetPointAt(D, t, &p)) return false;
  *q = p.q;
  return true;
}

// Line 3 of Algorithm 1 for rho_w^D0: with tau and R_S_D given, each source point gives
// R_D0_W = R_D0_D(t_s - tau) R_D_S R_S_W; their chordal (sign-aligned quaternion) mean.
bool InitialWorldRotation(const CurveView& S, const CurveView& D, double tau,
                          const Eigen::Quaterniond& q_S_D, Eigen::Quaterniond* q_D0_W) {
  Eigen::Vector4d sum = Eigen::Vector4d::Zero();
  Eigen::Quaterniond first;
  int n = 0;
  for (size_t i = 0; i < S.q.size(); ++i) {
    Eigen::Quaterniond q_D0_D;
    if (!TargetAt(D, S.t_s[i] - tau, &q_D0_D)) continue;
    Eigen::Quaterniond qi = q_D0_D * q_S_D.conjugate() * S.q[i].conjugate();
    if (n == 0) first = qi;
    if (qi.coeffs().dot(first.coeffs()) < 0) qi.coeffs() = -qi.coeffs();
    sum += qi.coeffs();
    ++n;
  }
  if (n == 0 || sum.norm() < 1e-12) return false;
  *q_D0_W = Eigen::Quaterniond(sum.normalized());
  return true;
}

constexpr double kResidualSettled = 1e-6;  ///< relative change of the residual RMS

// sqrt(d^T C^+ d), C^+ the pseudo-inverse (eigenvalues below 1e-12 of the largest dropped);
// infinite without a covariance (the fit's failed).
double MahalanobisNorm(const Eigen::Vector3d& d, const Eigen::Matrix3d& C) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
  const double top = es.eigenvalues().maxCoeff();
  if (!(top > 0) || !std::isfinite(top)) return std::numeric_limits<double>::infinity();
  double m2 = 0;
  for (int k = 0; k < 3; ++k) {
    const double lambda = es.eigenvalues()(k);
    if (lambda > 1e-12 * top) m2 += std::pow(es.eigenvectors().col(k).dot(d), 2) / lambda;
  }
  return std::sqrt(m2);
}

double AngleBetween(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return so3::LogQuat(a.conjugate() * b).norm();
}

// 3-sigma rejection (sec. 7): pairs farther than sigmas x the RMS of all distances go.
double OutlierThreshold(const std::vector<double>& dist, double sigmas) {
  double ms = 0;
  for (double d : dist) ms += d * d;
  return dist.empty() ? 0.0 : sigmas * std::sqrt(ms / dist.size());
}

// RMS of the inliers' residuals at the fit's answer (dtau: its shift of tau, or nullptr).
double FitResidualRms(const std::vector<TdIcpPair>& pairs, const TdIcpFit& fit, const double* dtau) {
  double rr = 0;
  const Eigen::Vector3d rho_w = mrp::FromQuaternion(fit.q_D0_W), rho_sd = mrp::FromQuaternion(fit.q_S_D);
  for (const TdIcpPair& p : pairs) {
    rr += TdIcpPairResidual(p, rho_w.data(), rho_sd.data(), fit.dbg_rad_s.data(), dtau).squaredNorm();
  }
  return std::sqrt(rr / static_cast<double>(pairs.size()));
}

// The correspondence of source point q_W_S (its sample: the covariance) with target point p.
TdIcpPair MakePair(const Eigen::Quaterniond& q_W_S, const OrientationSample& source,
                   const TargetPoint& p) {
  TdIcpPair pair;
  pair.q_W_S = q_W_S;
  pair.cov_S_rad2 = source.cov_rad2;
  pair.q_D0_D = p.q;
  pair.cov_D_rad2 = p.cov_rad2;
  pair.d_delta_d_bg = p.d_delta_d_bg;
  pair.rate_D_rad_s = p.rate_rad_s;
  return pair;
}

// The state Algorithm 1 iterates on.
struct TdIcpState {
  double tau = 0;
  Eigen::Quaterniond q_S_D, q_D0_W;
  Eigen::Vector3d dbg = Eigen::Vector3d::Zero();
};

// The joint refinement (TdIcpOptions::joint_refinement; docs/math/tdicp.md, "Joint
// refinement"): each source point paired with the target curve at t_s - tau itself, and tau
// estimated in the fit with the rotations and the bias through the target's rate
// (Gauss-Newton on the registration cost, re-paired at the new tau), where eq. 21's
// alternation with the fit converges slowly when the rotations absorb a time shift (slow
// motion, a drifting source). True when the shift of tau falls below tolerance.
bool RefineJointly(const CurveView& S, const OrientationCurve& source, const OrientationCurve& target,
                   int64_t epoch_ns, const TdIcpOptions& options, TdIcpState* x, TdIcpResult* result) {
  double lo = -std::numeric_limits<double>::infinity(), hi = std::numeric_limits<double>::infinity();
  for (int k = 0; k < options.refinement_iterations; ++k) {
    const OrientationCurve corrected = CorrectedTarget(target, x->dbg);
    const CurveView D(corrected, epoch_ns);
    std::vector<TdIcpPair> all;
    std::vector<double> dist;
    for (size_t i = 0; i < S.q.size(); ++i) {
      TargetPoint p;
      if (!TargetPointAt(D, S.t_s[i] - x->tau, &p)) continue;
      all.push_back(MakePair(S.q[i], source[i], p));
      dist.push_back(AngleBetween(x->q_D0_W * S.q[i] * x->q_S_D, p.q));
    }
    const double threshold = OutlierThreshold(dist, options.outlier_sigmas);
    std::vector<TdIcpPair> pairs;
    for (size_t j = 0; j < all.size(); ++j) {
      if (dist[j] <= threshold) pairs.push_back(all[j]);
    }
    if (static_cast<int>(pairs.size()) < options.min_pairs) {
      result->message = "joint refinement: too few pairs (" + std::to_string(pairs.size()) + ")";
      return false;
    }
    const TdIcpFit fit = FitTdIcpRotations(pairs, x->q_D0_W, x->q_S_D, Eigen::Vector3d::Zero(),
                                           options.estimate_bias, options.fit_max_iterations, true);
    if (!fit.ok || !std::isfinite(fit.dtau_s)) {
      result->message = "joint refinement: the fit failed";
      return false;
    }
    // The shift is first order in the rate: a step beyond the search window is cut to it.
    // The pairs move along a piecewise-geodesic curve with tau, so the Gauss-Newton model
    // can overshoot and cycle: the taus where the step changes sign bracket the answer, and
    // a step leaving the bracket is replaced by its midpoint (bisection).
    const double proposed =
        x->tau + std::clamp(fit.dtau_s, -options.min_search_window_s, options.min_search_window_s);
    (proposed > x->tau ? lo : hi) = x->tau;
    const double next = (proposed > lo && proposed < hi) ? proposed
                        : (std::isfinite(lo) && std::isfinite(hi)) ? 0.5 * (lo + hi)
                                                                   : proposed;
    const double step = next - x->tau;
    x->tau = next;
    x->q_S_D = fit.q_S_D;
    x->q_D0_W = fit.q_D0_W;
    x->dbg += fit.dbg_rad_s;
    result->rot_cov_S_D_rad2 = fit.rot_cov_S_D_rad2;
    result->td_sigma_s = std::sqrt(std::max(0.0, fit.dtau_var_s2));
    result->pairs = static_cast<int>(all.size());
    result->inliers = static_cast<int>(pairs.size());
    TdIcpIteration rec;
    rec.tau_s = x->tau;
    rec.q_S_D = x->q_S_D;
    rec.search_window_s = 0.0;  // no search: paired at t_s - tau
    rec.pairs = result->pairs;
    rec.inliers = result->inliers;
    rec.residual_rms_rad = FitResidualRms(pairs, fit, &fit.dtau_s);
    result->history.push_back(rec);
    result->residual_rms_rad = rec.residual_rms_rad;
    ++result->iterations;
    const double tol = std::max(options.tau_tolerance_s, options.tau_tolerance_sigmas * result->td_sigma_s);
    if (std::abs(step) < tol || hi - lo < tol) return true;
  }
  result->message = "joint refinement: not converged in " +
                    std::to_string(options.refinement_iterations) + " iterations";
  return false;
}

}  // namespace

TdIcpResult RunTdIcp(const OrientationCurve& source, const OrientationCurve& target,
                     const Eigen::Quaterniond& q_S_D_initial, const TdIcpOptions& options,
                     double initial_tau_s) {
  const std::string why = options.validate();
  if (!why.empty()) throw InputError("TD-ICP options: " + why);
  CheckCurve(source, "source");
  CheckCurve(target, "target");
  if (!std::isfinite(initial_tau_s)) throw InputError("TD-ICP: the initial tau is not finite");
  const auto t_start = std::chrono::steady_clock::now();
  TdIcpResult result;
  const int64_t epoch_ns = source.front().t_ns;
  const CurveView S(source, epoch_ns);

  const CrossCorrelationResult cc = CrossCorrelateRateNorms(source, target, options.max_delay_s);
  result.cross_correlation_tau_s = cc.ok ? cc.tau_s : std::nan("");
  double tau = initial_tau_s;
  if (options.max_delay_s > options.coarse_delay_threshold_s && cc.ok) tau = cc.tau_s;
  result.initial_tau_s = tau;

  Eigen::Quaterniond q_S_D = q_S_D_initial.normalized();
  Eigen::Vector3d dbg = Eigen::Vector3d::Zero();
  OrientationCurve corrected = target;
  Eigen::Quaterniond q_D0_W;
  {
    const CurveView D(corrected, epoch_ns);
    if (!InitialWorldRotation(S, D, tau, q_S_D, &q_D0_W)) {
      result.message = "the curves do not overlap at the initial tau";
      return result;
    }
  }
  const bool refine = options.joint_refinement && options.variant == TdIcpVariant::kInterpolated;
  double window = options.max_delay_s;
  double previous_rms = -1.0;
  std::vector<double> prev_match;
  for (int it = 0; it < options.max_iterations; ++it) {
    const CurveView D(corrected, epoch_ns);
    // Line 6: correspondences.
    std::vector<TdIcpPair> all;
    std::vector<double> dist, t_diff, t_match, info;
    for (size_t i = 0; i < S.q.size(); ++i) {
      const Eigen::Quaterniond q_query = q_D0_W * S.q[i] * q_S_D;
      TargetPoint p;
      if (!ClosestTargetPoint(D, q_query, S.t_s[i] - tau, window, options.variant, &p)) continue;
      const TdIcpPair pair = MakePair(S.q[i], source[i], p);
      all.push_back(pair);
      dist.push_back(p.distance_rad);
      t_diff.push_back(S.t_s[i] - p.t_s);
      t_match.push_back(p.t_s);
      // Information on the time shift of this pair: the residual moves by the target's rate
      // per second of shift, so I = w^T M^-1 w (docs/math/tdicp.md, "tau update").
      const Eigen::Matrix3d M = EffectiveCovariance(pair, q_S_D);
      info.push_back(p.rate_rad_s.dot(M.ldlt().solve(p.rate_rad_s)));
    }
    // 3-sigma rejection on the distances (sec. 7).
    const double threshold = OutlierThreshold(dist, options.outlier_sigmas);
    std::vector<TdIcpPair> pairs;
    // Eq. 21 (paper): the plain mean; interpolated: the information-weighted mean.
    const bool weighted = options.variant == TdIcpVariant::kInterpolated;
    double sum_w = 0, sum_dt = 0, sum_dt2 = 0;
    for (size_t k = 0; k < all.size(); ++k) {
      if (dist[k] > threshold) continue;
      pairs.push_back(all[k]);
      const double w = weighted ? info[k] : 1.0;
      sum_w += w;
      sum_dt += w * t_diff[k];
      sum_dt2 += w * t_diff[k] * t_diff[k];
    }
    result.pairs = static_cast<int>(all.size());
    result.inliers = static_cast<int>(pairs.size());
    if (result.inliers < options.min_pairs) {
      result.message = "too few correspondences (" + std::to_string(result.inliers) +
                       " inliers of " + std::to_string(all.size()) + ", need " +
                       std::to_string(options.min_pairs) + ")";
      result.iterations = it;
      break;
    }
    // Line 7: the rotations (and the bias correction).
    const TdIcpFit fit = FitTdIcpRotations(pairs, q_D0_W, q_S_D, Eigen::Vector3d::Zero(),
                                           options.estimate_bias, options.fit_max_iterations);
    if (!fit.ok) {
      result.message = "the rotation fit failed at iteration " + std::to_string(it + 1);
      result.iterations = it;
      break;
    }
    // Line 8: eq. 21.
    const int n = result.inliers;
    if (!(sum_w > 0)) {
      result.message = "the matched target points do not rotate (no information on tau)";
      result.iterations = it;
      break;
    }
    const double tau_new = sum_dt / sum_w;
    const double var_dt = std::max(0.0, sum_dt2 / sum_w - tau_new * tau_new);
    // The change of the mapped source points (not of the parameters: with a target that
    // turns about one axis only, e.g. wheel yaw, the rotation about it is shared between
    // rho_w^D0 and rho_D^S and the parameters may drift along that direction).
    double d_rot = 0;
    for (const TdIcpPair& p : pairs) {
      d_rot = std::max(d_rot, AngleBetween(q_D0_W * p.q_W_S * q_S_D,
                                           fit.q_D0_W * p.q_W_S * fit.q_S_D));
    }
    // The change of R_S_D in its standard errors (pseudo-inverse: an unobserved direction
    // has no information and counts for nothing).
    const double rot_sigmas = MahalanobisNorm(so3::LogQuat(q_S_D.conjugate() * fit.q_S_D),
                                              fit.rot_cov_S_D_rad2);
    const double d_tau = std::abs(tau_new - tau);
    q_S_D = fit.q_S_D;
    q_D0_W = fit.q_D0_W;
    tau = tau_new;
    result.rot_cov_S_D_rad2 = fit.rot_cov_S_D_rad2;
    result.td_sigma_s = std::sqrt(var_dt / n);
    TdIcpIteration rec;
    rec.tau_s = tau;
    rec.q_S_D = q_S_D;
    rec.search_window_s = window;
    rec.pairs = result.pairs;
    rec.inliers = n;
    rec.residual_rms_rad = FitResidualRms(pairs, fit, nullptr);
    result.history.push_back(rec);
    result.residual_rms_rad = rec.residual_rms_rad;
    result.iterations = it + 1;
    if (!fit.dbg_rad_s.isZero(0.0)) {
      dbg += fit.dbg_rad_s;
      corrected = CorrectedTarget(target, dbg);
    }
    // Line 9: converged when nothing moves with the window at its smallest (for the
    // paper's variant also when the matched samples repeat: the next fit would repeat).
    const double tau_tol =
        std::max(options.tau_tolerance_s, options.tau_tolerance_sigmas * result.td_sigma_s);
    const bool at_min = window <= options.min_search_window_s;
    const bool same_matches = options.variant == TdIcpVariant::kPaper && t_match == prev_match;
    prev_match = t_match;
    // The rotations have settled when the mapped points stop moving, or when they move only
    // along a direction the residual does not see (one-axis targets: see above), or when
    // R_S_D moves by a small fraction of its standard error (ICP converges linearly: the
    // absolute tolerance is not reached within max_iterations on a one-axis target).
    const bool rotation_settled =
        d_rot < options.rotation_tolerance_rad ||
        std::abs(rec.residual_rms_rad - previous_rms) <= kResidualSettled * rec.residual_rms_rad ||
        rot_sigmas < options.rotation_tolerance_sigmas;
    previous_rms = rec.residual_rms_rad;
    if (at_min && ((d_tau < tau_tol && rotation_settled) ||
                   same_matches)) {
      result.converged = true;
      break;
    }
    // Within a search window of the answer: the joint refinement takes over.
    if (refine && at_min && d_tau < options.min_search_window_s) break;
    window = std::max(options.min_search_window_s, window * options.window_shrink);
  }
  if (refine && result.message.empty()) {
    TdIcpState x{tau, q_S_D, q_D0_W, dbg};
    result.converged = RefineJointly(S, source, target, epoch_ns, options, &x, &result);
    tau = x.tau;
    q_S_D = x.q_S_D;
    q_D0_W = x.q_D0_W;
    dbg = x.dbg;
  }
  if (!result.converged && result.message.empty()) {
    result.message = "not converged in " + std::to_string(options.max_iterations) + " iterations";
  }
  result.tau_s = tau;
  result.td_s = -tau;
  result.q_S_D = q_S_D;
  result.q_D0_W = q_D0_W;
  result.bg_correction_rad_s = dbg;
  result.wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return result;
}

}  // namespace tdvio

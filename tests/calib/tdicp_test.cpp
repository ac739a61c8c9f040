// TD-ICP (Kelly & Sukhatme 2010, Algorithm 1) on synthetic curves with a known tau and
// rotation: recovery with both variants, the sub-sample answer of the interpolated one,
// outlier rejection, bad input. The tau / td sign against the simulator is pinned in
// tdicp_dataset_test.cpp.
#include "tdvio/calib/tdicp.h"

#include <cmath>

#include <gtest/gtest.h>

#include "tdvio/core/constants.h"
#include "tdvio/core/error.h"
#include "calib/tdicp_closest_point.h"
#include "calib/tdicp_fit.h"
#include "calib/synthetic_curves.h"
#include "math/mrp.h"
#include "math/so3.h"
#include "test_support/test_rng.h"

namespace tdvio {
namespace {

const Eigen::Matrix3d kR_S_D = mrp::ToRotationMatrix(-Eigen::Vector3d(0.33, 0.33, 0.33));

double RotationErrorDeg(const Eigen::Quaterniond& q, const Eigen::Matrix3d& R) {
  return so3::Log(q.toRotationMatrix().transpose() * R).norm() * kRadToDeg;
}

Eigen::Quaterniond Perturbed(const Eigen::Matrix3d& R, const Eigen::Vector3d& deg) {
  return Eigen::Quaterniond(R * so3::Exp(deg * kDegToRad));
}

// The joint refinement's time-shift term: R_meas = R_D0_D Exp(-omega dtau) is the target
// moved along the curve to t - dtau, to first order (docs/math/tdicp.md).
TEST(TdIcpFit, TimeShiftTermMatchesMovingThePairAlongTheCurve) {
  const double t = 1.7, h = 1e-3, eps = 1e-6;
  const Eigen::Matrix3d R0 = testing::SyntheticR_W_D(0.0).transpose();
  auto target = [&](double tt) { return Eigen::Quaterniond(R0 * testing::SyntheticR_W_D(tt)); };
  TdIcpPair pair;
  pair.q_W_S = Eigen::Quaterniond(testing::SyntheticR_W_D(t + 0.01) * kR_S_D.transpose());
  pair.q_D0_D = target(t);
  pair.rate_D_rad_s = so3::LogQuat(target(t - eps).conjugate() * target(t + eps)) / (2 * eps);
  const Eigen::Vector3d rho_w = mrp::FromRotationMatrix(R0 * testing::SyntheticR_W_D(0.0));
  const Eigen::Vector3d rho_sd = mrp::FromRotationMatrix(kR_S_D);
  const Eigen::Vector3d dbg = Eigen::Vector3d::Zero();
  const Eigen::Vector3d r0 = TdIcpPairResidual(pair, rho_w.data(), rho_sd.data(), dbg.data());
  const Eigen::Vector3d r_shift = TdIcpPairResidual(pair, rho_w.data(), rho_sd.data(), dbg.data(), &h);
  TdIcpPair moved = pair;
  moved.q_D0_D = target(t - h);
  const Eigen::Vector3d r_moved = TdIcpPairResidual(moved, rho_w.data(), rho_sd.data(), dbg.data());
  ASSERT_GT((r_moved - r0).norm(), 1e-4);  // the shift matters
  EXPECT_LT((r_shift - r_moved).norm(), 0.02 * (r_moved - r0).norm());
}

TEST(TdIcp, GeodesicDistanceIsTheAngleOfTheRelativeRotation) {
  sim::SimRng rng = testing::TestRng(3);
  for (int i = 0; i < 100; ++i) {
    const Eigen::Matrix3d A = so3::Exp(testing::RandomUnitVector(&rng) * rng.Uniform(0, 3.0));
    const Eigen::Matrix3d B = so3::Exp(testing::RandomUnitVector(&rng) * rng.Uniform(0, 3.0));
    const double d = GeodesicDistance(mrp::FromRotationMatrix(A), mrp::FromRotationMatrix(B));
    EXPECT_NEAR(d, so3::Log(A.transpose() * B).norm(), 1e-9);
  }
}

struct Case {
  TdIcpVariant variant;
  double tau_s;
};

class TdIcpRecovery : public ::testing::TestWithParam<Case> {};

TEST_P(TdIcpRecovery, RecoversTauAndRotationFrom5DegreesOff) {
  const Case c = GetParam();
  sim::SimRng rng = testing::TestRng(11);
  const OrientationCurve target = testing::SyntheticTarget(8.0, 100.0, 1e-4);
  const OrientationCurve source =
      testing::SyntheticSource(0.4, 7.6, 15.0, c.tau_s, kR_S_D.transpose(), 5e-4, &rng);
  TdIcpOptions o;
  o.variant = c.variant;
  o.estimate_bias = false;
  const TdIcpResult r = RunTdIcp(source, target, Perturbed(kR_S_D, {5, -5, 5}), o);
  ASSERT_TRUE(r.converged) << r.message;
  const double tol_s = c.variant == TdIcpVariant::kPaper ? 5e-3 : 0.5e-3;
  EXPECT_NEAR(r.tau_s, c.tau_s, tol_s);
  EXPECT_DOUBLE_EQ(r.td_s, -r.tau_s);
  EXPECT_LT(RotationErrorDeg(r.q_S_D, kR_S_D), c.variant == TdIcpVariant::kPaper ? 0.5 : 0.1);
  EXPECT_GT(r.inliers, 90);
  EXPECT_GT(r.td_sigma_s, 0.0);
  EXPECT_EQ(static_cast<int>(r.history.size()), r.iterations);
}

INSTANTIATE_TEST_SUITE_P(Variants, TdIcpRecovery,
                         ::testing::Values(Case{TdIcpVariant::kPaper, 0.0373},
                                           Case{TdIcpVariant::kPaper, -0.0412},
                                           Case{TdIcpVariant::kInterpolated, 0.0373},
                                           Case{TdIcpVariant::kInterpolated, -0.0412},
                                           Case{TdIcpVariant::kInterpolated, 0.150}));

TEST(TdIcp, InterpolatedIsNotLimitedByTheTargetSamplePeriod) {
  // Noise-free: the paper's variant can only answer in (mean) multiples related to the
  // 10 ms target period, the interpolated one to the exact tau.
  const OrientationCurve target = testing::SyntheticTarget(8.0, 100.0, 1e-5);
  const OrientationCurve source =
      testing::SyntheticSource(0.4, 7.6, 15.0, 0.0337, kR_S_D.transpose(), 0.0, nullptr);
  TdIcpOptions o;
  o.estimate_bias = false;
  o.variant = TdIcpVariant::kInterpolated;
  const TdIcpResult ri = RunTdIcp(source, target, Perturbed(kR_S_D, {2, 1, -2}), o);
  ASSERT_TRUE(ri.converged) << ri.message;
  EXPECT_NEAR(ri.tau_s, 0.0337, 2e-5);
  EXPECT_LT(RotationErrorDeg(ri.q_S_D, kR_S_D), 0.01);
  o.variant = TdIcpVariant::kPaper;
  const TdIcpResult rp = RunTdIcp(source, target, Perturbed(kR_S_D, {2, 1, -2}), o);
  EXPECT_GT(std::abs(rp.tau_s - 0.0337), 10.0 * std::abs(ri.tau_s - 0.0337));
}

TEST(TdIcp, ThreeSigmaRejectionRemovesGrossOutliers) {
  sim::SimRng rng = testing::TestRng(5);
  const OrientationCurve target = testing::SyntheticTarget(8.0, 100.0, 1e-4);
  OrientationCurve source =
      testing::SyntheticSource(0.4, 7.6, 15.0, 0.02, kR_S_D.transpose(), 5e-4, &rng);
  for (size_t i = 3; i < source.size(); i += 12) {  // ~8 % of the points 15 deg off
    source[i].rho = mrp::FromQuaternion(mrp::ToQuaternion(source[i].rho) *
                                        so3::ExpQuat(Eigen::Vector3d(0.26, 0.0, 0.0)));
  }
  TdIcpOptions o;
  o.estimate_bias = false;
  const TdIcpResult with = RunTdIcp(source, target, Perturbed(kR_S_D, {3, 3, 3}), o);
  ASSERT_TRUE(with.converged) << with.message;
  EXPECT_LT(with.inliers, with.pairs);
  EXPECT_NEAR(with.tau_s, 0.02, 0.5e-3);
  EXPECT_LT(RotationErrorDeg(with.q_S_D, kR_S_D), 0.1);
  o.outlier_sigmas = 1e6;  // no rejection: the outliers pull the rotation
  const TdIcpResult without = RunTdIcp(source, target, Perturbed(kR_S_D, {3, 3, 3}), o);
  EXPECT_EQ(without.inliers, without.pairs);
  EXPECT_GT(RotationErrorDeg(without.q_S_D, kR_S_D), 3.0 * RotationErrorDeg(with.q_S_D, kR_S_D));
}

TEST(TdIcp, EstimatesAGyroBiasCorrection) {
  // A target curve integrated with a wrong bias drifts: R_D0_D(t) Exp(-t b_err) to first
  // order, d_delta_d_bg = -t I. The fit with the bias finds b_err back.
  sim::SimRng rng = testing::TestRng(8);
  OrientationCurve target = testing::SyntheticTarget(8.0, 100.0, 1e-4);
  const Eigen::Vector3d b_err(3e-3, -2e-3, 2.5e-3);
  for (OrientationSample& s : target) {
    const double t = 1e-9 * static_cast<double>(s.t_ns);
    s.d_delta_d_bg = -t * Eigen::Matrix3d::Identity();
    s.rho = mrp::FromQuaternion(mrp::ToQuaternion(s.rho) * so3::ExpQuat(t * b_err));
  }
  const OrientationCurve source =
      testing::SyntheticSource(0.4, 7.6, 15.0, -0.015, kR_S_D.transpose(), 5e-4, &rng);
  TdIcpOptions o;
  const TdIcpResult r = RunTdIcp(source, target, Perturbed(kR_S_D, {4, -2, 1}), o);
  ASSERT_TRUE(r.converged) << r.message;
  EXPECT_LT((r.bg_correction_rad_s - b_err).norm(), 3e-4) << r.bg_correction_rad_s.transpose();
  EXPECT_NEAR(r.tau_s, -0.015, 0.5e-3);
  EXPECT_LT(RotationErrorDeg(r.q_S_D, kR_S_D), 0.1);
  o.estimate_bias = false;
  const TdIcpResult nb = RunTdIcp(source, target, Perturbed(kR_S_D, {4, -2, 1}), o);
  EXPECT_GT(RotationErrorDeg(nb.q_S_D, kR_S_D), 2.0 * RotationErrorDeg(r.q_S_D, kR_S_D));
}

TEST(TdIcp, LargeDelayStartsFromTheCrossCorrelation) {
  sim::SimRng rng = testing::TestRng(9);
  const OrientationCurve target = testing::SyntheticTarget(10.0, 100.0, 1e-4);
  const OrientationCurve source =
      testing::SyntheticSource(1.0, 8.5, 15.0, -0.230, kR_S_D.transpose(), 5e-4, &rng);
  TdIcpOptions o;
  o.estimate_bias = false;
  o.max_delay_s = 0.4;
  const TdIcpResult r = RunTdIcp(source, target, Perturbed(kR_S_D, {5, 5, -5}), o);
  ASSERT_TRUE(r.converged) << r.message;
  EXPECT_NEAR(r.initial_tau_s, -0.230, 0.02);
  EXPECT_NEAR(r.cross_correlation_tau_s, -0.230, 0.02);
  EXPECT_NEAR(r.tau_s, -0.230, 0.5e-3);
}

TEST(TdIcp, SaysWhyWhenThereAreTooFewPairs) {
  const OrientationCurve target = testing::SyntheticTarget(2.0, 100.0, 1e-4);
  const OrientationCurve source =
      testing::SyntheticSource(0.5, 1.0, 15.0, 0.0, kR_S_D.transpose(), 0.0, nullptr);
  TdIcpOptions o;
  o.min_pairs = 20;
  const TdIcpResult r = RunTdIcp(source, target, Eigen::Quaterniond(kR_S_D), o);
  EXPECT_FALSE(r.converged);
  EXPECT_NE(r.message.find("too few correspondences"), std::string::npos) << r.message;
}

TEST(TdIcp, BadInputIsAnInputErrorNamingWhat) {
  const OrientationCurve target = testing::SyntheticTarget(2.0, 100.0, 1e-4);
  OrientationCurve source =
      testing::SyntheticSource(0.5, 1.5, 15.0, 0.0, kR_S_D.transpose(), 0.0, nullptr);
  source[4].t_ns = source[3].t_ns;
  try {
    RunTdIcp(source, target, Eigen::Quaterniond::Identity(), TdIcpOptions());
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("source curve's stamps"), std::string::npos) << e.what();
  }
  source[4].t_ns = source[3].t_ns + 1;
  source[5].rho.x() = std::nan("");
  EXPECT_THROW(RunTdIcp(source, target, Eigen::Quaterniond::Identity(), TdIcpOptions()),
               InputError);
  TdIcpOptions bad;
  bad.min_search_window_s = 1.0;
  EXPECT_EQ(bad.validate(), "tdicp.min_search_window_s must be <= max_delay_s");
  bad = TdIcpOptions();
  bad.max_delay_s = -1;
  EXPECT_NE(bad.validate().find("tdicp.max_delay_s must be"), std::string::npos);
}

}  // namespace
}  // namespace tdvio

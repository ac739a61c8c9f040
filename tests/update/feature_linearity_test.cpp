// Tests of update/feature_linearity.h: the pixel Hessian against the pinhole's closed form,
// the second-order rest's covariance against samples of the exact projection's rest, and
// the projected residual of one low-parallax track over many noisy re-triangulations (the
// Monte Carlo oracle of docs/math/msckf.md, "Low-parallax tracks").
#include "update/feature_linearity.h"

#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include <Eigen/Cholesky>
#include <gtest/gtest.h>

#include "math/so3.h"
#include "sim/sim_config.h"
#include "state/state_helper.h"
#include "update/msckf_updater.h"
#include "update/nullspace.h"
#include "test_support/test_rng.h"

namespace tdvio {
namespace {

CameraIntrinsics Pinhole() {
  CameraIntrinsics k = sim::CameraSimConfig::EurocIntrinsics();
  k.distortion = DistortionModel::kNone;
  k.distortion_coeffs.setZero();
  return k;
}

TEST(FeatureLinearity, PixelHessianIsThePinholesClosedForm) {
  const CameraModel camera(Pinhole());
  const double f[2] = {Pinhole().fu_px, Pinhole().fv_px};
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(0.3, -0.2, 2.0), Eigen::Vector3d(-1.0, 0.7, 4.5)}) {
    std::vector<Eigen::Matrix3d> A;
    ASSERT_TRUE(PixelHessianWrtCameraPoint(camera, p, &A));
    ASSERT_EQ(A.size(), 2u);
    const double Z = p.z();
    for (int j = 0; j < 2; ++j) {
      // u_j = f_j p_j / Z + c_j: d2/dp_j dZ = -f_j / Z^2, d2/dZ^2 = 2 f_j p_j / Z^3.
      Eigen::Matrix3d expected = Eigen::Matrix3d::Zero();
      expected(j, 2) = expected(2, j) = -f[j] / (Z * Z);
      expected(2, 2) = 2.0 * f[j] * p(j) / (Z * Z * Z);
      EXPECT_LT((A[j] - expected).norm(), 1e-5 * expected.norm()) << "row " << j << "\n" << A[j];
    }
  }
  std::vector<Eigen::Matrix3d> A;
  EXPECT_FALSE(PixelHessianWrtCameraPoint(camera, Eigen::Vector3d(0.0, 0.0, -1.0), &A));
}

// A forward-moving, turning camera over 0.3 m (lm-room's window) and one far feature:
// clones at the truth, no covariance needed for the linearisation.
struct Track {
  std::unique_ptr<State> state;
  CameraModel camera{sim::CameraSimConfig::EurocIntrinsics()};
  std::vector<int64_t> keys;
  std::vector<Eigen::Vector2d> uv;  // exact pixels
  Eigen::Vector3d p_G_f;
};

Track MakeTrack(const Eigen::Vector3d& p_C0_f, int n_clones) {
  Track tr;
  const Eigen::Quaterniond q_C_I(so3::Exp(Eigen::Vector3d(0.02, -0.01, 0.03)));
  const Eigen::Vector3d p_C_I(0.02, -0.05, 0.01);
  ImuStateValue imu;
  tr.state = std::make_unique<State>(imu, q_C_I, p_C_I, 0.0, 0);
  StateHelper::AddToCovariance(tr.state.get(), &tr.state->imu(),
                               1e-4 * Eigen::MatrixXd::Identity(15, 15));
  StateHelper::AddToCovariance(tr.state.get(), &tr.state->td(), Eigen::MatrixXd::Constant(1, 1, 1e-6));
  const Eigen::Matrix3d R_C_I = q_C_I.toRotationMatrix();
  for (int k = 0; k < n_clones; ++k) {
    const double s = static_cast<double>(k) / (n_clones - 1);
    ImuStateValue x = imu;
    // Camera C_k: forward (camera z) 0.3 m, 0.05 m sideways, yawing by 0.2 rad.
    const Eigen::Matrix3d R_G_C = so3::Exp(Eigen::Vector3d(0.0, 0.2 * s, 0.02 * s));
    const Eigen::Vector3d p_G_C(0.05 * s, 0.01 * s, 0.3 * s);
    x.q_G_I = Eigen::Quaterniond(R_G_C * R_C_I);
    x.p_G_I = p_G_C + R_G_C * p_C_I;  // T_G_I = T_G_C T_C_I
    tr.state->imu().set_value(x);
    const int64_t t = 1000000000LL + 50000000LL * k;
    tr.keys.push_back(t);
    StateHelper::AugmentClone(tr.state.get(), t, Eigen::Vector3d::Zero());
  }
  tr.p_G_f = p_C0_f;  // C_0 = G
  for (int64_t t : tr.keys) {
    const PoseVariable* c = tr.state->clone(t);
    Eigen::Vector2d uv;
    EXPECT_TRUE(PredictPixel(tr.camera, c->R_G_I(), c->p_G_I(), R_C_I, p_C_I, tr.p_G_f, &uv));
    tr.uv.push_back(uv);
  }
  return tr;
}

MsckfTrack Observe(const Track& tr, double sigma_px, sim::SimRng* rng) {
  MsckfTrack t;
  t.feature_id = 1;
  for (size_t k = 0; k < tr.keys.size(); ++k) {
    t.observations.push_back({tr.keys[k], tr.uv[k] + sigma_px * testing::NormalVector<2>(rng)});
  }
  return t;
}

// S against the sample second moment of the exact rest h(p + dp) - h(p) - H dp,
// dp ~ N(0, P) with P a quarter of the feature's P_f (the higher orders then below 5%).
TEST(FeatureLinearity, SecondOrderRestCovarianceMatchesTheSampledRest) {
  const Track tr = MakeTrack(Eigen::Vector3d(0.8, -0.4, 3.0), 11);
  const double sigma_px = 1.0;
  MsckfOptions o;
  MsckfUpdater up(o, sim::CameraSimConfig::EurocIntrinsics());
  MsckfFeatureSystem sys;
  sim::SimRng rng = testing::TestRng(41);
  ASSERT_EQ(up.Linearize(*tr.state, Observe(tr, 0.0, &rng), &sys), MsckfTrackStatus::kUsed);
  const Eigen::Matrix3d P_f = 0.25 * sigma_px * sigma_px * sys.H_f_gram.inverse();
  std::vector<Eigen::Matrix3d> A;
  ASSERT_TRUE(FeaturePixelHessians(*tr.state, tr.camera, sys, &A));
  const Eigen::MatrixXd S = SecondOrderRestCovariance(A, P_f);
  const double rel = FeatureRelativeSigma(*tr.state, sys, sigma_px);
  EXPECT_GT(rel, 0.05) << "the track should be low-parallax";
  std::printf("relative sigma %.3f\n", rel);
  const Eigen::Matrix3d L = P_f.llt().matrixL();
  const Extrinsics& ex = tr.state->extrinsics();
  const int rows = static_cast<int>(sys.r.size());
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(rows, rows);
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d dp = L * testing::NormalVector<3>(&rng);
    Eigen::VectorXd s(rows);
    for (size_t k = 0; k < sys.clone_keys.size(); ++k) {
      const PoseVariable* c = tr.state->clone(sys.clone_keys[k]);
      Eigen::Vector2d uv0, uv1;
      ASSERT_TRUE(PredictPixel(tr.camera, c->R_G_I(), c->p_G_I(), ex.R_C_I(), ex.p_C_I(),
                               sys.p_G_f, &uv0));
      ASSERT_TRUE(PredictPixel(tr.camera, c->R_G_I(), c->p_G_I(), ex.R_C_I(), ex.p_C_I(),
                               sys.p_G_f + dp, &uv1));
      s.segment<2>(2 * k) = uv1 - uv0 - sys.H_f.middleRows<2>(2 * k) * dp;
    }
    C += s * s.transpose();
  }
  C /= n;
  EXPECT_LT((C - S).norm(), 0.1 * S.norm()) << "sampled trace " << C.trace() << ", S " << S.trace();
}

// The null-space projected residual of noisy re-triangulations: its mean square is
// (2M - 3) sigma^2 + tr(Q2^T S Q2) (independent first- and second-order parts), and
// after WhitenBySecondOrderRest (2M - 3) sigma^2.
TEST(FeatureLinearity, ProjectedResidualOfNoisyRetriangulations) {
  const Track tr = MakeTrack(Eigen::Vector3d(0.8, -0.4, 5.0), 11);
  const double sigma_px = 1.0;
  MsckfOptions o;
  o.pixel_sigma_px = sigma_px;
  MsckfUpdater up(o, sim::CameraSimConfig::EurocIntrinsics());
  sim::SimRng rng = testing::TestRng(42);
  MsckfFeatureSystem sys;
  ASSERT_EQ(up.Linearize(*tr.state, Observe(tr, 0.0, &rng), &sys), MsckfTrackStatus::kUsed);
  const int rows = static_cast<int>(sys.r.size());
  std::vector<Eigen::Matrix3d> A;
  ASSERT_TRUE(FeaturePixelHessians(*tr.state, tr.camera, sys, &A));
  const Eigen::MatrixXd S =
      SecondOrderRestCovariance(A, sigma_px * sigma_px * sys.H_f_gram.inverse());
  Eigen::MatrixXd H_f = sys.H_f, Q = Eigen::MatrixXd::Identity(rows, rows);
  Eigen::VectorXd dummy = Eigen::VectorXd::Zero(rows);
  NullspaceProjectInPlace(&H_f, &Q, &dummy);  // Q: the rows of Q2^T
  std::printf("relative sigma %.3f\n", FeatureRelativeSigma(*tr.state, sys, sigma_px));
  const double excess = (Q * S * Q.transpose()).trace() / (sigma_px * sigma_px);
  const int n = 6000;
  double sum = 0.0, sum2 = 0.0, sum_w = 0.0, sum_w2 = 0.0;
  int used = 0;
  for (int i = 0; i < n; ++i) {
    MsckfFeatureSystem si;
    if (up.Linearize(*tr.state, Observe(tr, sigma_px, &rng), &si) != MsckfTrackStatus::kUsed) {
      continue;
    }
    MsckfFeatureSystem w = si;
    NullspaceProjectInPlace(&si.H_f, &si.H_x, &si.r);
    const double c = si.r.squaredNorm() / (sigma_px * sigma_px);
    ASSERT_TRUE(WhitenBySecondOrderRest(*tr.state, tr.camera, sigma_px, 1.0, &w));
    NullspaceProjectInPlace(&w.H_f, &w.H_x, &w.r);
    const double cw = w.r.squaredNorm() / (sigma_px * sigma_px);
    sum += c;
    sum2 += c * c;
    sum_w += cw;
    sum_w2 += cw * cw;
    ++used;
  }
  ASSERT_GT(used, n / 2);  // the rest fail the triangulation's parallax test
  const double dof = rows - 3;
  const double mean = sum / used, se = std::sqrt((sum2 / used - mean * mean) / used);
  const double mean_w = sum_w / used, se_w = std::sqrt((sum_w2 / used - mean_w * mean_w) / used);
  EXPECT_NEAR(mean, dof + excess, 4.0 * se) << "excess predicted " << excess;
  EXPECT_NEAR(mean_w, dof, 4.0 * se_w);
  // The projection removes nearly all of the rest (docs/math/msckf.md): the part left is
  // far below the rest before the projection.
  EXPECT_LT(excess, 0.05 * S.trace() / (sigma_px * sigma_px));
  std::printf("rows %d: rest before projection %.4f, after %.6f (sigma^2 units); mean square "
              "%.3f +- %.3f, whitened %.3f, dof %.0f\n",
              rows, S.trace() / (sigma_px * sigma_px), excess, mean, se, mean_w, dof);
}

}  // namespace
}  // namespace tdvio

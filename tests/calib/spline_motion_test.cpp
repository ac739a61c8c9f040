// The spline motion model: the blending matrices, the continuity of the spline across its
// knots, its angular rate, velocity and acceleration against finite differences of its own
// pose, and every Jacobian of its cost functions (batch_spline_terms.h) against central
// differences on the solver's manifolds.
#include <functional>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "calib/batch_ceres_terms.h"
#include "calib/batch_spline_terms.h"
#include "calib/spline_motion.h"
#include "camera/camera_model.h"
#include "math/so3.h"
#include "tdvio/core/time.h"
#include "sim/sim_config.h"
#include "test_support/numeric_diff.h"
#include "test_support/test_rng.h"

namespace tdvio {
namespace calib {
namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;
using Eigen::VectorXd;

TEST(SplineMotion, BlendingMatrices) {
  // The cubic's cumulative matrix (Qin 2000; Sommer et al. 2020, eq. 21).
  Eigen::Matrix4d cubic;
  cubic << 6, 0, 0, 0, 5, 3, -3, 1, 1, 3, 3, -2, 0, 0, 0, 1;
  EXPECT_LT((CumulativeBlendingMatrix(4) - cubic / 6.0).norm(), 1e-12);
  for (int k : {4, 6}) {
    const Eigen::MatrixXd M = SplineBlendingMatrix(k);
    // Partition of unity at every u: the columns' sums are (1, 0, ..., 0).
    Eigen::RowVectorXd unity = Eigen::RowVectorXd::Zero(k);
    unity(0) = 1;
    EXPECT_LT((M.colwise().sum() - unity).norm(), 1e-12) << k;
    const Eigen::MatrixXd Mc = CumulativeBlendingMatrix(k);
    EXPECT_LT((Mc.row(0) - unity).norm(), 1e-12) << k;
    // Non-negative weights inside the segment.
    for (double u = 0; u <= 1.0; u += 0.125) {
      const double lowest = k == 4 ? BasisAt<4, double>(M, u).col(0).minCoeff()
                                   : BasisAt<6, double>(M, u).col(0).minCoeff();
      EXPECT_GE(lowest, -1e-12) << k << " " << u;
    }
  }
}

PoseSpline RandomSpline(int order, int knots, sim::SimRng* rng) {
  PoseSpline s;
  s.order = order;
  s.epoch_ns = 1000000000;
  s.dt_s = 0.05;
  Quaterniond q = testing::RandomQuaternion(rng);
  Vector3d p = rng->Normal3();
  for (int j = 0; j < knots; ++j) {
    q = (q * so3::ExpQuat(0.15 * rng->Normal3())).normalized();  // ~3 rad/s
    p += 0.05 * rng->Normal3();
    s.q.push_back(q);
    s.p.push_back(p);
  }
  return s;
}

int64_t At(const PoseSpline& s, double t_s) { return s.epoch_ns + SecondsToNs(t_s); }

TEST(SplineMotion, ContinuousAcrossKnots) {
  sim::SimRng rng = testing::TestRng(41);
  for (int order : {4, 6}) {
    const PoseSpline s = RandomSpline(order, 12, &rng);
    for (int seg = 1; seg < s.segments(); ++seg) {
      const int64_t t = At(s, seg * s.dt_s);
      const SplineState<double> a = s.Evaluate(t - 1), b = s.Evaluate(t + 1);  // +- 1 ns
      EXPECT_LT(so3::LogQuat(a.q_B_I.conjugate() * b.q_B_I).norm(), 1e-6) << order;
      EXPECT_LT((a.p_B_I - b.p_B_I).norm(), 1e-6);
      EXPECT_LT((a.w_I - b.w_I).norm(), 1e-5);
      EXPECT_LT((a.v_B_I - b.v_B_I).norm(), 1e-5);
      EXPECT_LT((a.a_B - b.a_B).norm(), 1e-3) << "C2 for order >= 4";
    }
  }
}

TEST(SplineMotion, RatesMatchFiniteDifferencesOfThePose) {
  sim::SimRng rng = testing::TestRng(42);
  for (int order : {4, 6}) {
    SCOPED_TRACE(order);
    const PoseSpline s = RandomSpline(order, 14, &rng);
    const double h = 1e-4;
    for (int i = 0; i < 40; ++i) {
      const double t = (0.2 + 0.6 * rng.Uniform()) * s.segments() * s.dt_s;
      const SplineState<double> x = s.Evaluate(At(s, t));
      const SplineState<double> xm = s.Evaluate(At(s, t - h)), xp = s.Evaluate(At(s, t + h));
      // Body rate: Log(R(t-h)^T R(t+h)) / 2h, O(h^2).
      const Vector3d w_num = so3::LogQuat(xm.q_B_I.conjugate() * xp.q_B_I) / (2 * h);
      EXPECT_LT((x.w_I - w_num).norm(), 1e-4 * (1 + x.w_I.norm())) << x.w_I.transpose();
      const Vector3d v_num = (xp.p_B_I - xm.p_B_I) / (2 * h);
      EXPECT_LT((x.v_B_I - v_num).norm(), 1e-4 * (1 + x.v_B_I.norm()));
      const Vector3d a_num = (xp.p_B_I - 2 * x.p_B_I + xm.p_B_I) / (h * h);
      EXPECT_LT((x.a_B - a_num).norm(), 2e-3 * (1 + x.a_B.norm())) << x.a_B.transpose();
      EXPECT_GT(x.w_I.norm(), 0.1);  // the spline moves: the check is not of zeros
    }
  }
}

// A block of a cost function: its values and its manifold (nullptr: Euclidean).
struct Block {
  std::vector<double> x;
  const ceres::Manifold* manifold = nullptr;
  int tangent() const { return manifold ? manifold->TangentSize() : static_cast<int>(x.size()); }
};

// Every block's tangent Jacobian of `cost` (ambient Jacobian times PlusJacobian) against
// central differences through the manifold's Plus.
void ExpectJacobiansMatch(const ceres::CostFunction& cost, std::vector<Block> blocks,
                          double abs_tol, double rel_tol) {
  const int m = cost.num_residuals();
  auto eval = [&](const std::vector<Block>& b, double* r, std::vector<std::vector<double>>* J) {
    std::vector<const double*> p;
    for (const Block& x : b) p.push_back(x.x.data());
    std::vector<double*> jp;
    if (J != nullptr) {
      J->clear();
      for (const Block& x : b) J->emplace_back(m * x.x.size());
      for (auto& j : *J) jp.push_back(j.data());
    }
    return cost.Evaluate(p.data(), r, J != nullptr ? jp.data() : nullptr);
  };
  VectorXd r(m);
  std::vector<std::vector<double>> J;
  ASSERT_TRUE(eval(blocks, r.data(), &J));
  EXPECT_GT(r.norm(), 0.0);
  for (size_t k = 0; k < blocks.size(); ++k) {
    SCOPED_TRACE("block " + std::to_string(k));
    const int n_amb = static_cast<int>(blocks[k].x.size());
    const int n = blocks[k].tangent();
    Eigen::MatrixXd Jt = Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic,
                                                  Eigen::RowMajor>>(J[k].data(), m, n_amb);
    if (blocks[k].manifold != nullptr) {
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> P(n_amb, n);
      blocks[k].manifold->PlusJacobian(blocks[k].x.data(), P.data());
      Jt = Jt * P;
    }
    const std::vector<double> x0 = blocks[k].x;
    auto f = [&](const std::vector<double>& x) {
      std::vector<Block> b = blocks;
      b[k].x = x;
      VectorXd out(m);
      EXPECT_TRUE(eval(b, out.data(), nullptr));
      return out;
    };
    auto plus = [&](const std::vector<double>& x, const VectorXd& d) {
      std::vector<double> y(x.size());
      if (blocks[k].manifold != nullptr) {
        blocks[k].manifold->Plus(x.data(), d.data(), y.data());
      } else {
        for (size_t i = 0; i < x.size(); ++i) y[i] = x[i] + d[static_cast<Eigen::Index>(i)];
      }
      return y;
    };
    const Eigen::MatrixXd num = testing::NumericJacobian(f, x0, n, plus, 1e-6);
    EXPECT_TRUE(testing::JacobianNear(Jt, num, abs_tol, rel_tol));
    EXPECT_GT(num.norm(), 0.0) << "the residual depends on the block";
  }
}

std::vector<double> PoseBlock(const Quaterniond& q, const Vector3d& p) {
  return {q.x(), q.y(), q.z(), q.w(), p.x(), p.y(), p.z()};
}

template <int K>
void CheckCornerCost(sim::SimRng* rng) {
  const CameraModel camera(sim::CameraSimConfig::EurocIntrinsics());
  const PoseSpline s = RandomSpline(K, K, rng);
  const Eigen::MatrixXd Mc = CumulativeBlendingMatrix(K);
  const double td_lin = 0.01, td = td_lin + 0.003;  // u moves with td inside the segment
  const SplineAt at{0, 0.4, s.dt_s};
  SplineFramePose<K> pose(&Mc, at, td_lin);
  const Quaterniond q_C_I = testing::RandomQuaternion(rng);
  const Vector3d p_C_I = 0.1 * rng->Normal3();
  // A corner 1 m in front of the camera at the capture pose.
  const SplineState<double> x =
      s.Evaluate(s.epoch_ns + SecondsToNs((at.u + (td - td_lin) / s.dt_s) * s.dt_s));
  const Vector3d p_C(0.1 * rng->Normal(), 0.1 * rng->Normal(), 1.0);
  const Vector3d p_B = x.q_B_I * (q_C_I.conjugate() * (p_C - p_C_I)) + x.p_B_I;
  SplineCornerCost<K> cost(&camera, &pose, p_B, Eigen::Vector2d(300, 200), 0.5);
  PoseManifold pose_manifold;
  std::vector<Block> blocks;
  for (int j = 0; j < K; ++j) blocks.push_back({PoseBlock(s.q[j], s.p[j]), &pose_manifold});
  blocks.push_back({PoseBlock(q_C_I, p_C_I), &pose_manifold});
  blocks.push_back({{td}, nullptr});
  ExpectJacobiansMatch(cost, blocks, 1e-5, 1e-4);
}

TEST(SplineTerms, CornerJacobiansMatchCentralDifferences) {
  sim::SimRng rng = testing::TestRng(43);
  for (int trial = 0; trial < 5; ++trial) {
    CheckCornerCost<4>(&rng);
    CheckCornerCost<6>(&rng);
  }
}

template <int K>
void CheckImuCost(sim::SimRng* rng) {
  const PoseSpline s = RandomSpline(K, K, rng);
  const Eigen::MatrixXd Mc = CumulativeBlendingMatrix(K), M = SplineBlendingMatrix(K);
  SplineImuCost<K> cost(rng->Normal3(), rng->Normal3() + Vector3d(0, 0, 9.8), 0.01, 0.1, 9.81,
                        &Mc, SplineAt{0, 0.3 + 0.4 * rng->Uniform(), s.dt_s}, M,
                        rng->Uniform(0.2, 0.8));
  PoseManifold pose_manifold;
  GravityManifold gravity_manifold;
  std::vector<Block> blocks;
  for (int j = 0; j < K; ++j) blocks.push_back({PoseBlock(s.q[j], s.p[j]), &pose_manifold});
  for (int j = 0; j < K; ++j) {
    Eigen::Matrix<double, 6, 1> b;
    b << 0.05 * rng->Normal3(), 0.05 * rng->Normal3();
    blocks.push_back({std::vector<double>(b.data(), b.data() + 6), nullptr});
  }
  const Quaterniond q_B_G = testing::RandomQuaternion(rng);
  blocks.push_back({{q_B_G.x(), q_B_G.y(), q_B_G.z(), q_B_G.w()}, &gravity_manifold});
  ExpectJacobiansMatch(cost, blocks, 1e-4, 1e-4);
}

TEST(SplineTerms, ImuJacobiansMatchCentralDifferences) {
  sim::SimRng rng = testing::TestRng(44);
  for (int trial = 0; trial < 5; ++trial) {
    CheckImuCost<4>(&rng);
    CheckImuCost<6>(&rng);
  }
}

TEST(SplineTerms, BiasWalkIsTheIntegratedSquaredDerivative) {
  sim::SimRng rng = testing::TestRng(45);
  for (int order : {4, 6}) {
    const double dt = 0.04, rw_g = 2e-4, rw_a = 3e-3;
    SplineBiasWalkCost cost(order, dt, rw_g, rw_a);
    BiasSpline b;
    b.order = order;
    b.dt_s = dt;
    for (int j = 0; j < order; ++j) {
      Eigen::Matrix<double, 6, 1> c;
      c << 0.01 * rng.Normal3(), 0.01 * rng.Normal3();
      b.c.push_back(c);
    }
    std::vector<const double*> p;
    for (const auto& c : b.c) p.push_back(c.data());
    VectorXd r(6 * (order - 1));
    ASSERT_TRUE(cost.Evaluate(p.data(), r.data(), nullptr));
    // Midpoint rule on the one segment, derivative by central differences of the spline.
    double integral = 0;
    const int steps = 4000;
    for (int i = 0; i < steps; ++i) {
      const double t = (i + 0.5) / steps * dt;
      const int64_t t_ns = SecondsToNs(t);
      const Eigen::Matrix<double, 6, 1> d =
          (b.Evaluate(t_ns + 100) - b.Evaluate(t_ns - 100)) / 200e-9;
      Eigen::Matrix<double, 6, 1> w;
      w << d.head<3>() / rw_g, d.tail<3>() / rw_a;
      integral += w.squaredNorm() * dt / steps;
    }
    EXPECT_NEAR(r.squaredNorm(), integral, 1e-3 * integral) << order;
    std::vector<Block> blocks;
    for (const auto& c : b.c) blocks.push_back({std::vector<double>(c.data(), c.data() + 6), nullptr});
    ExpectJacobiansMatch(cost, blocks, 1e-6, 1e-6);
  }
}

}  // namespace
}  // namespace calib
}  // namespace tdvio

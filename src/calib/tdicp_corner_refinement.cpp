#include "calib/tdicp_corner_refinement.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <unordered_map>

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <Eigen/Sparse>

#include "calib/tdicp_closest_point.h"
#include "math/mrp.h"
#include "math/so3.h"

namespace tdvio {
namespace {

constexpr int kMaxOuterIterations = 10;
constexpr double kTdTolerance_s = 1e-9;          ///< outer loop: td moved less than this ...
constexpr double kRotationTolerance_rad = 1e-7;  ///< ... and every rotation less than this
constexpr double kHuberSigmas = 3.0;
constexpr int kG = 7;  ///< g = [phi_C (3), dtd (1), dbg (3)]

// One corner, whitened by the pixel sigma: blocks g (7), the frame's eps (3) and p_B_C (3).
class CornerCost final : public ceres::SizedCostFunction<2, kG, 3, 3> {
 public:
  CornerCost(const CameraModel* camera, const Eigen::Matrix3d& R0, const Eigen::Matrix3d& R_C_I,
             const Eigen::Vector3d& p_B, const Eigen::Vector2d& uv, double sigma_px)
      : camera_(camera), R0_(R0), R_C_I_(R_C_I), p_B_(p_B), uv_(uv), inv_sigma_(1.0 / sigma_px) {}

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const Eigen::Map<const Eigen::Matrix<double, kG, 1>> g(parameters[0]);
    const Eigen::Map<const Eigen::Vector3d> eps(parameters[1]);
    const Eigen::Map<const Eigen::Vector3d> p(parameters[2]);
    Eigen::Vector2d r;
    Eigen::Matrix<double, 2, 3> J_phi, J_eps, J_p;
    const bool want = jacobians != nullptr;
    if (!CornerRefinementResidual(*camera_, R0_, R_C_I_, p_B_, uv_, g.head<3>(), eps, p, &r,
                                  want ? &J_phi : nullptr, want ? &J_eps : nullptr,
                                  want ? &J_p : nullptr)) {
      return false;
    }
    Eigen::Map<Eigen::Vector2d> r_out(residuals);
    r_out = inv_sigma_ * r;
    if (!want) return true;
    if (jacobians[0] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 2, kG, Eigen::RowMajor>> J(jacobians[0]);
      J.setZero();
      J.leftCols<3>() = inv_sigma_ * J_phi;
    }
    if (jacobians[1] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 2, 3, Eigen::RowMajor>> J(jacobians[1]);
      J = inv_sigma_ * J_eps;
    }
    if (jacobians[2] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 2, 3, Eigen::RowMajor>> J(jacobians[2]);
      J = inv_sigma_ * J_p;
    }
    return true;
  }

 private:
  const CameraModel* camera_;
  Eigen::Matrix3d R0_, R_C_I_;
  Eigen::Vector3d p_B_;
  Eigen::Vector2d uv_;
  double inv_sigma_;
};

// The gyro between frames k and k+1, whitened by its angle random walk over the interval:
// r = Log(Exp(-a1) D^T Exp(a0) Exp(-eps0) M Exp(eps1)) / sigma, with D the gyro curve's
// rotation from t_k + td to t_k+1 + td at the linearisation point, a = w dtd + J_bg dbg its
// first-order change at each end, and M = R_k^T R_k+1 of the orientations there.
struct GyroFactor {
  Eigen::Quaterniond q_Dt, q_M;  ///< D^T, M
  Eigen::Vector3d w0, w1;
  Eigen::Matrix3d J0, J1;
  double inv_sigma = 1;

  template <class T>
  bool operator()(const T* g, const T* eps0, const T* eps1, T* residual) const {
    using V3 = Eigen::Matrix<T, 3, 1>;
    const V3 dbg(g[4], g[5], g[6]);
    const V3 a0 = w0.cast<T>() * g[3] + J0.cast<T>() * dbg;
    const V3 a1 = w1.cast<T>() * g[3] + J1.cast<T>() * dbg;
    auto q_of = [](const V3& v, T* q) { ceres::AngleAxisToQuaternion(v.data(), q); };
    auto prod = [](const T* a, const T* b, T* c) { ceres::QuaternionProduct(a, b, c); };
    T q_a1[4], q_a0[4], q_e0[4], q_e1[4];
    q_of(-a1, q_a1);
    q_of(a0, q_a0);
    const V3 e0(eps0[0], eps0[1], eps0[2]);
    const V3 e1(eps1[0], eps1[1], eps1[2]);
    q_of(-e0, q_e0);
    q_of(e1, q_e1);
    const T q_dt[4] = {T(q_Dt.w()), T(q_Dt.x()), T(q_Dt.y()), T(q_Dt.z())};
    const T q_m[4] = {T(q_M.w()), T(q_M.x()), T(q_M.y()), T(q_M.z())};
    T t1[4], t2[4], t3[4], t4[4], t5[4];
    prod(q_a1, q_dt, t1);
    prod(t1, q_a0, t2);
    prod(t2, q_e0, t3);
    prod(t3, q_m, t4);
    prod(t4, q_e1, t5);
    ceres::QuaternionToAngleAxis(t5, residual);
    for (int i = 0; i < 3; ++i) residual[i] *= T(inv_sigma);
    return true;
  }
};

// The gyro curve at the frame's IMU time t_cam + td: R_I0_I, the rate there (of its
// segment, in I) and d_delta_d_bg (tdicp_closest_point.h). False outside the curve.
bool CurveAt(const CurveView& curve, int64_t t_cam_ns, double td_s, Eigen::Matrix3d* R,
             Eigen::Vector3d* w, Eigen::Matrix3d* J_bg) {
  const int64_t epoch_ns = curve.curve->front().t_ns;
  TargetPoint p;
  if (!TargetPointAt(curve, 1e-9 * static_cast<double>(t_cam_ns - epoch_ns) + td_s, &p)) {
    return false;
  }
  *R = p.q.toRotationMatrix();
  *w = p.rate_rad_s;
  *J_bg = p.d_delta_d_bg;
  return true;
}

struct FrameData {
  size_t frame = 0;                  ///< index into frames
  Eigen::Vector3d p_B_C = Eigen::Vector3d::Zero();  ///< the camera's position in the board
  Eigen::Vector3d eps = Eigen::Vector3d::Zero();    ///< perturbation of R (inner problem)
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  ///< R_I0_I at the frame's IMU time
  std::vector<Eigen::Vector3d> p_B;  ///< its corners on the board ...
  std::vector<Eigen::Vector2d> uv;   ///< ... and their pixels
  // The gyro curve at t_k + td (linearisation point).
  Eigen::Matrix3d Rc = Eigen::Matrix3d::Identity();
  Eigen::Vector3d w = Eigen::Vector3d::Zero();
  Eigen::Matrix3d J_bg = Eigen::Matrix3d::Zero();
};

}  // namespace

bool CornerRefinementResidual(const CameraModel& camera, const Eigen::Matrix3d& R0_C_B,
                              const Eigen::Matrix3d& R_C_I, const Eigen::Vector3d& p_B,
                              const Eigen::Vector2d& uv_px, const Eigen::Vector3d& phi_C,
                              const Eigen::Vector3d& eps, const Eigen::Vector3d& p_B_C,
                              Eigen::Vector2d* r_px, Eigen::Matrix<double, 2, 3>* d_r_d_phi,
                              Eigen::Matrix<double, 2, 3>* d_r_d_eps,
                              Eigen::Matrix<double, 2, 3>* d_r_d_p) {
  const Eigen::Vector3d phi = phi_C - R_C_I * eps;
  const Eigen::Matrix3d R_C_B = so3::Exp(phi) * R0_C_B;
  const Eigen::Vector3d p_C = R_C_B * (p_B - p_B_C);
  Eigen::Vector2d uv;
  Eigen::Matrix<double, 2, 3> duv_dpc;
  const bool jac = d_r_d_phi != nullptr || d_r_d_eps != nullptr || d_r_d_p != nullptr;
  if (!camera.Project(p_C, &uv, jac ? &duv_dpc : nullptr)) return false;
  *r_px = uv_px - uv;
  // d(Exp(phi) w)/d phi = -[Exp(phi) w]x J_l(phi) (docs/math/so3.md); r = uv - pi(p_C).
  const Eigen::Matrix<double, 2, 3> dr_dphi =
      jac ? Eigen::Matrix<double, 2, 3>(duv_dpc * so3::Skew(p_C) * so3::LeftJacobian(phi))
          : Eigen::Matrix<double, 2, 3>::Zero();
  if (d_r_d_phi) *d_r_d_phi = dr_dphi;
  if (d_r_d_eps) *d_r_d_eps = -dr_dphi * R_C_I;
  if (d_r_d_p) *d_r_d_p = duv_dpc * R_C_B;
  return true;
}

CornerRefinement RefineOverCorners(const CameraModel& camera,
                                   const std::vector<CameraFrame>& frames,
                                   const std::vector<Landmark>& landmarks, const BoardCurve& board,
                                   const std::vector<ImuSample>& imu,
                                   const ImuCurveOptions& imu_options,
                                   const CornerRefinementStart& start,
                                   const TdIcpBoardOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  CornerRefinement out;
  std::unordered_map<int64_t, Eigen::Vector3d> by_id;
  for (const Landmark& l : landmarks) by_id[l.id] = l.p_m;
  Eigen::Matrix3d R_C_I = start.q_C_I.normalized().toRotationMatrix();
  const Eigen::Matrix3d R_I0_B = start.q_I0_B.normalized().toRotationMatrix();
  double td_s = start.td_s;
  Eigen::Vector3d bg = start.bg_rad_s;
  ImuCurveOptions curve_options = imu_options;
  curve_options.use_given_bias = true;
  curve_options.given_bg_rad_s = bg;
  const double q_gyro = imu_options.gyro_noise_density * imu_options.gyro_noise_density;

  // The frames within the IMU's span at the start, their orientations on the gyro curve.
  ImuCurve curve = IntegrateImuCurve(imu, curve_options);
  std::vector<FrameData> data;
  {
    const CurveView view(curve.curve, curve.curve.front().t_ns);
    for (size_t i = 0; i < board.frame_index.size(); ++i) {
      FrameData d;
      d.frame = board.frame_index[i];
      if (!CurveAt(view, frames[d.frame].t_ns, td_s, &d.R, &d.w, &d.J_bg)) continue;
      // The camera's position in the board frame from the PnP fit: p_B_C = -R_B_C p_C_B.
      d.p_B_C = -mrp::ToRotationMatrix(board.curve[i].rho) * board.p_C_B_m[i];
      for (const FeatureObservation& o : frames[d.frame].features) {
        const auto it = by_id.find(o.feature_id);
        if (it == by_id.end() || !o.uv_px.allFinite()) continue;
        d.p_B.push_back(it->second);
        d.uv.push_back(o.uv_px);
      }
      if (!d.p_B.empty()) data.push_back(std::move(d));
    }
  }
  if (data.size() < 3) {
    out.report.message = "corner refinement: only " + std::to_string(data.size()) +
                  " board frames within the IMU's span";
    return out;
  }
  const double sigma_px = options.pixel_sigma_px;
  ceres::Problem::Options problem_options;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::HuberLoss huber(kHuberSigmas);
  Eigen::Matrix<double, kG, 1> g;
  bool converged = false;
  std::unique_ptr<ceres::Problem> problem;
  for (int outer = 0; outer < kMaxOuterIterations && !converged; ++outer) {
    if (outer > 0) {  // the bias moved: integrate again (the first pass uses the start's)
      curve_options.given_bg_rad_s = bg;
      curve = IntegrateImuCurve(imu, curve_options);
    }
    const CurveView view(curve.curve, curve.curve.front().t_ns);
    for (FrameData& d : data) {
      if (!CurveAt(view, frames[d.frame].t_ns, td_s, &d.Rc, &d.w, &d.J_bg)) {
        out.report.message = "corner refinement: td moved a frame out of the IMU's span";
        return out;
      }
      d.eps.setZero();
    }
    g.setZero();
    problem = std::make_unique<ceres::Problem>(problem_options);
    int corners = 0;
    for (FrameData& d : data) {
      const Eigen::Matrix3d R0 = R_C_I * d.R.transpose() * R_I0_B;
      for (size_t j = 0; j < d.p_B.size(); ++j) {
        problem->AddResidualBlock(new CornerCost(&camera, R0, R_C_I, d.p_B[j], d.uv[j], sigma_px),
                                  &huber, g.data(), d.eps.data(), d.p_B_C.data());
        ++corners;
      }
    }
    for (size_t k = 0; k + 1 < data.size(); ++k) {
      const FrameData& a = data[k];
      const FrameData& b = data[k + 1];
      auto* f = new GyroFactor;
      f->q_Dt = Eigen::Quaterniond((a.Rc.transpose() * b.Rc).transpose());
      f->q_M = Eigen::Quaterniond(a.R.transpose() * b.R);
      f->w0 = a.w;
      f->w1 = b.w;
      f->J0 = start.estimate_bias ? a.J_bg : Eigen::Matrix3d::Zero();
      f->J1 = start.estimate_bias ? b.J_bg : Eigen::Matrix3d::Zero();
      const double dt = 1e-9 * static_cast<double>(frames[b.frame].t_ns - frames[a.frame].t_ns);
      f->inv_sigma = 1.0 / std::sqrt(q_gyro * dt);
      problem->AddResidualBlock(new ceres::AutoDiffCostFunction<GyroFactor, 3, kG, 3, 3>(f),
                                nullptr, g.data(), data[k].eps.data(), data[k + 1].eps.data());
    }
    if (!start.estimate_bias) {
      problem->SetManifold(g.data(), new ceres::SubsetManifold(kG, {4, 5, 6}));
    }
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::SPARSE_SCHUR;
    so.max_num_iterations = 30;
    so.num_threads = 1;
    ceres::Solver::Summary summary;
    ceres::Solve(so, problem.get(), &summary);
    out.report.solver_iterations += static_cast<int>(summary.iterations.size());
    out.report.outer_iterations = outer + 1;
    out.report.corners = corners;
    if (!summary.IsSolutionUsable() || !g.allFinite()) {
      out.report.message = "corner refinement: the solver failed (" + summary.message + ")";
      return out;
    }
    double largest_eps = 0;
    for (FrameData& d : data) {
      d.R = d.R * so3::Exp(d.eps);
      largest_eps = std::max(largest_eps, d.eps.norm());
    }
    R_C_I = so3::Exp(g.head<3>()) * R_C_I;
    td_s += g(3);
    if (start.estimate_bias) bg += g.tail<3>();
    converged = std::abs(g(3)) < kTdTolerance_s && g.head<3>().norm() < kRotationTolerance_rad &&
                largest_eps < kRotationTolerance_rad;
  }
  if (!converged) {
    out.report.message = "corner refinement: not converged in " + std::to_string(kMaxOuterIterations) +
                  " re-linearisations";
    return out;
  }
  // The information at the answer (the last problem, linearised there to first order):
  // J^T J over [g, eps..., p...], g's covariance its block of the inverse.
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks.push_back(g.data());
  for (FrameData& d : data) eo.parameter_blocks.push_back(d.eps.data());
  for (FrameData& d : data) eo.parameter_blocks.push_back(d.p_B_C.data());
  g.setZero();
  for (FrameData& d : data) d.eps.setZero();
  double cost = 0;
  std::vector<double> residuals;
  ceres::CRSMatrix crs;
  problem->Evaluate(eo, &cost, &residuals, nullptr, &crs);
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(crs.values.size());
  for (int r = 0; r < crs.num_rows; ++r) {
    for (int i = crs.rows[r]; i < crs.rows[r + 1]; ++i) trip.emplace_back(r, crs.cols[i], crs.values[i]);
  }
  Eigen::SparseMatrix<double> J(crs.num_rows, crs.num_cols);
  J.setFromTriplets(trip.begin(), trip.end());
  const Eigen::SparseMatrix<double> H = Eigen::SparseMatrix<double>(J.transpose()) * J;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(H);
  const int dim_g = start.estimate_bias ? kG : kG - 3;
  if (ldlt.info() != Eigen::Success) {
    out.report.message = "corner refinement: the fit does not determine td and the rotations";
    return out;
  }
  const Eigen::MatrixXd E = Eigen::MatrixXd::Identity(crs.num_cols, dim_g);
  const Eigen::MatrixXd X = ldlt.solve(E);
  const Eigen::MatrixXd cov = X.topRows(dim_g);
  if (!cov.allFinite() || !(cov(3, 3) > 0)) {
    out.report.message = "corner refinement: the fit does not determine td";
    return out;
  }
  double sum_r2 = 0;
  int n = 0;
  for (const FrameData& d : data) {
    const Eigen::Matrix3d R0 = R_C_I * d.R.transpose() * R_I0_B;
    for (size_t j = 0; j < d.p_B.size(); ++j) {
      Eigen::Vector2d r;
      if (!CornerRefinementResidual(camera, R0, R_C_I, d.p_B[j], d.uv[j], Eigen::Vector3d::Zero(),
                                    Eigen::Vector3d::Zero(), d.p_B_C, &r)) {
        continue;
      }
      sum_r2 += r.squaredNorm();
      ++n;
    }
  }
  out.report.ok = true;
  out.report.td_s = td_s;
  out.report.td_sigma_s = std::sqrt(cov(3, 3));
  out.q_C_I = Eigen::Quaterniond(R_C_I).normalized();
  out.rot_cov_C_I_rad2 = cov.topLeftCorner<3, 3>();
  out.bg_rad_s = bg;
  out.report.frames = static_cast<int>(data.size());
  out.report.rms_px = n > 0 ? std::sqrt(sum_r2 / (2.0 * n)) : 0.0;
  out.report.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace tdvio

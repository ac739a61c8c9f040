#include "state/state_helper.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <utility>

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include "tdvio/core/error.h"
#include "math/so3.h"
#include "state/gauge.h"

namespace tdvio {

namespace {

std::vector<int> Indices(const std::vector<Variable*>& vars, const char* where) {
  std::vector<int> idx;
  for (const Variable* v : vars) {
    if (!v->estimated()) {
      throw FilterError(std::string(where) + ": variable '" + v->name() + "' is not estimated");
    }
    for (int i = 0; i < v->size(); ++i) idx.push_back(v->id() + i);
  }
  return idx;
}

// A <- (A + A^T) / 2 through a temporary: `A = 0.5 * (A + A.transpose())` aliases in Eigen
// (it reads A^T while writing A) and leaves A asymmetric.
void Symmetrize(Eigen::MatrixXd* A) {
  const Eigen::MatrixXd At = A->transpose();
  *A = 0.5 * (*A + At);
}

bool IsSymmetricPd(const Eigen::MatrixXd& A) {
  if (!A.allFinite()) return false;
  if ((A - A.transpose()).cwiseAbs().maxCoeff() > 1e-9 * (1.0 + A.cwiseAbs().maxCoeff())) {
    return false;
  }
  Eigen::LLT<Eigen::MatrixXd> llt(A);
  return llt.info() == Eigen::Success;
}

}  // namespace

void StateHelper::AddToCovariance(State* state, Variable* var, const Eigen::MatrixXd& cov) {
  if (var->estimated()) {
    throw FilterError("StateHelper::AddToCovariance: '" + var->name() + "' is already estimated");
  }
  if (cov.rows() != var->size() || cov.cols() != var->size() || !IsSymmetricPd(cov)) {
    throw FilterError("StateHelper::AddToCovariance: prior of '" + var->name() +
                      "' must be a symmetric positive definite " + std::to_string(var->size()) +
                      "x" + std::to_string(var->size()) + " matrix");
  }
  const int n = state->dim();
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(n + var->size(), n + var->size());
  P.topLeftCorner(n, n) = state->P_;
  P.bottomRightCorner(var->size(), var->size()) = cov;
  state->P_ = std::move(P);
  var->id_ = n;
  state->order_.push_back(var);
}

void StateHelper::SetInitialCovariance(State* state, const std::vector<Variable*>& vars,
                                       const Eigen::MatrixXd& cov) {
  const std::vector<int> idx = Indices(vars, "StateHelper::SetInitialCovariance");
  const int m = static_cast<int>(idx.size());
  if (cov.rows() != m || cov.cols() != m || !IsSymmetricPd(cov)) {
    throw FilterError("StateHelper::SetInitialCovariance: covariance must be symmetric PD and " +
                      std::to_string(m) + "x" + std::to_string(m));
  }
  state->P_(idx, Eigen::all).setZero();
  state->P_(Eigen::all, idx).setZero();
  state->P_(idx, idx) = cov;
}

void StateHelper::Propagate(State* state, const std::vector<Variable*>& vars,
                            const Eigen::MatrixXd& Phi, const Eigen::MatrixXd& Q, int64_t t_ns) {
  const std::vector<int> idx = Indices(vars, "StateHelper::Propagate");
  const int m = static_cast<int>(idx.size());
  if (Phi.rows() != m || Phi.cols() != m || Q.rows() != m || Q.cols() != m) {
    throw FilterError("StateHelper::Propagate: Phi and Q must be " + std::to_string(m) + "x" +
                      std::to_string(m));
  }
  if (!Phi.allFinite() || !Q.allFinite()) {
    throw FilterError("StateHelper::Propagate: non-finite Phi or Q");
  }
  Eigen::MatrixXd& P = state->P_;
  const Eigen::MatrixXd A = Phi * P(idx, Eigen::all);  // new P[v, all], except P[v, v]
  Eigen::MatrixXd Pvv = A(Eigen::all, idx) * Phi.transpose() + Q;
  Symmetrize(&Pvv);
  P(idx, Eigen::all) = A;
  P(Eigen::all, idx) = A.transpose();
  P(idx, idx) = Pvv;
  state->t_ns_ = t_ns;
}

EkfUpdateTerms StateHelper::PrepareUpdate(const State& state, const std::vector<Variable*>& vars,
                                          const Eigen::MatrixXd& H, const Eigen::VectorXd& r,
                                          const Eigen::MatrixXd& R) {
  const std::vector<int> idx = Indices(vars, "StateHelper::EkfUpdate");
  const int m = static_cast<int>(idx.size());
  const int k = static_cast<int>(r.size());
  if (H.rows() != k || H.cols() != m || R.rows() != k || R.cols() != k) {
    std::ostringstream os;
    os << "StateHelper::EkfUpdate: sizes H " << H.rows() << "x" << H.cols() << ", r " << k
       << ", R " << R.rows() << "x" << R.cols() << " do not match " << m << " error columns";
    throw FilterError(os.str());
  }
  EkfUpdateTerms t;
  t.dim = state.dim();
  t.rows = k;
  if (k == 0) return t;
  if (!H.allFinite() || !r.allFinite() || !R.allFinite()) {
    throw UpdateRejected("StateHelper::EkfUpdate: non-finite H, r or R");
  }
  const Eigen::MatrixXd& P = state.P_;
  const int n = state.dim();
  // M = P H^T (n x k) over the listed columns (a view when they are contiguous, else
  // gathered) and S = H M[idx] + R. A square upper-triangular H (CompressMeasurementInPlace's
  // output) uses triangular products: half the flops.
  const bool contiguous = std::adjacent_find(idx.begin(), idx.end(), [](int a, int b) {
                            return b != a + 1;
                          }) == idx.end();
  const bool triangular = k == m && H.isUpperTriangular(0.0);
  Eigen::MatrixXd Pc_gathered, Mr_gathered;
  if (!contiguous) Pc_gathered = P(Eigen::all, idx);
  const Eigen::Ref<const Eigen::MatrixXd> Pc =
      contiguous ? Eigen::Ref<const Eigen::MatrixXd>(P.middleCols(idx.front(), m))
                 : Eigen::Ref<const Eigen::MatrixXd>(Pc_gathered);
  Eigen::MatrixXd M(n, k);
  if (triangular) {
    M.noalias() = Pc * H.triangularView<Eigen::Upper>().transpose();
  } else {
    M.noalias() = Pc * H.transpose();
  }
  if (!contiguous) Mr_gathered = M(idx, Eigen::all);
  const Eigen::Ref<const Eigen::MatrixXd> Mr =
      contiguous ? Eigen::Ref<const Eigen::MatrixXd>(M.middleRows(idx.front(), m))
                 : Eigen::Ref<const Eigen::MatrixXd>(Mr_gathered);
  Eigen::MatrixXd S = R;
  if (triangular) {
    S.noalias() += H.triangularView<Eigen::Upper>() * Mr;
  } else {
    S.noalias() += H * Mr;
  }
  Symmetrize(&S);
  Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(S);  // in place: S holds L
  if (llt.info() != Eigen::Success) {
    throw UpdateRejected("StateHelper::EkfUpdate: innovation covariance S (" +
                         std::to_string(k) + "x" + std::to_string(k) +
                         ") is not positive definite");
  }
  // With S = L L^T, W = L^-1 M^T (k x n) and v = L^-1 r: the optimal gain K = M S^-1 gives
  // dx = K r = W^T v, r^T S^-1 r = |v|^2 and the Joseph form (eq. 31 with this K)
  //   (I-KH)P(I-KH)^T + K R K^T = P - K M^T - M K^T + K S K^T = P - M S^-1 M^T = P - W^T W,
  // a symmetric rank-k downdate of the lower triangle (ApplyUpdate): about a third of the
  // flops of the expanded Joseph form, and symmetric by construction.
  t.W = M.transpose();
  llt.matrixL().solveInPlace(t.W);
  Eigen::VectorXd Lr = r;
  llt.matrixL().solveInPlace(Lr);
  t.chi2 = Lr.squaredNorm();
  t.dx.resize(n);
  t.dx.noalias() = t.W.transpose() * Lr;
  // td held (State::set_hold_td): the consider update moves nothing else of it.
  t.held = state.hold_td() && state.td().estimated() ? state.td().id() : -1;
  if (t.held >= 0) t.dx(t.held) = 0.0;
  t.L = std::move(S);  // the factor in place (its lower triangle): no copy
  t.H = H;
  t.R = R;
  t.idx = idx;
  return t;
}

UpdateInfo StateHelper::ApplyUpdate(State* state, const EkfUpdateTerms& terms,
                                    bool check_full_pd) {
  UpdateInfo info;
  info.rows = terms.rows;
  info.chi2 = terms.chi2;
  if (terms.dim != state->dim()) {
    throw FilterError("StateHelper::EkfUpdate: update terms for a " + std::to_string(terms.dim) +
                      "-dim state applied to a " + std::to_string(state->dim()) + "-dim one");
  }
  if (terms.rows == 0) return info;
  const int n = state->dim(), k = terms.rows;
  if (terms.W.rows() != k || terms.W.cols() != n || terms.dx.size() != n) {
    throw FilterError("StateHelper::EkfUpdate: inconsistent update terms");
  }
  Eigen::MatrixXd Pn = state->P_;
  Pn.selfadjointView<Eigen::Lower>().rankUpdate(terms.W.transpose(), -1.0);
  for (int j = 0; j < n; ++j) {
    for (int i = j + 1; i < n; ++i) Pn(j, i) = Pn(i, j);  // exactly symmetric
  }
  if (terms.held >= 0) {
    // Schmidt-Kalman: with the held gain row zero, P+ is P - W^T W except on the held
    // diagonal block, which keeps its prior (the cross terms are those of the optimal gain).
    Pn(terms.held, terms.held) = state->P_(terms.held, terms.held);
  }
  if (!terms.dx.allFinite()) {
    throw UpdateRejected("StateHelper::EkfUpdate: non-finite correction (state unchanged)");
  }
  // Cheap O(n^2) test at every update; the full tolerant PSD test (covariance_check.h)
  // every covariance_check().full_check_interval-th update with check_full_pd. A just
  // augmented covariance is exactly singular (eq. 36), so no strict Cholesky here.
  const CovarianceCheckOptions& copt = state->check_options_;
  const bool full = check_full_pd && state->updates_since_full_check_ + 1 >= copt.full_check_interval;
  auto check = [&](const Eigen::MatrixXd& M) {
    return full ? CheckCovarianceFull(M, copt.relative_tolerance)
                : CheckCovarianceCheap(M, copt.relative_tolerance);
  };
  CovarianceCheckResult chk = check(Pn);
  if (!chk.ok && terms.L.rows() == k && terms.H.rows() == k) {
    // The Joseph form with the same gain, K = W^T L^-1: (I-KH) P (I-KH)^T + K R K^T.
    Eigen::MatrixXd K =
        terms.L.transpose().triangularView<Eigen::Upper>().solve(terms.W).transpose();
    if (terms.held >= 0) K.row(terms.held).setZero();  // Joseph is valid for any gain
    Eigen::MatrixXd A = Eigen::MatrixXd::Identity(n, n);
    for (size_t c = 0; c < terms.idx.size(); ++c) A.col(terms.idx[c]).noalias() -= K * terms.H.col(c);
    Eigen::MatrixXd Pj = A * state->P_ * A.transpose();
    Pj.noalias() += K * terms.R * K.transpose();
    Symmetrize(&Pj);
    const CovarianceCheckResult chk_joseph = check(Pj);
    if (chk_joseph.ok) {
      Pn = std::move(Pj);
      chk = chk_joseph;
    }
  }
  if (!chk.ok) {
    throw UpdateRejected("StateHelper::EkfUpdate: " + chk.reason + " (after update, " +
                         std::to_string(k) + " rows, also in the Joseph form; state unchanged)");
  }
  if (check_full_pd) state->updates_since_full_check_ = full ? 0 : state->updates_since_full_check_ + 1;
  state->P_ = std::move(Pn);
  for (Variable* v : state->order_) v->BoxPlus(terms.dx.segment(v->id(), v->size()));
  return info;
}

UpdateInfo StateHelper::EkfUpdate(State* state, const std::vector<Variable*>& vars,
                                  const Eigen::MatrixXd& H, const Eigen::VectorXd& r,
                                  const Eigen::MatrixXd& R, bool check_full_pd) {
  return ApplyUpdate(state, PrepareUpdate(*state, vars, H, r, R), check_full_pd);
}

Eigen::Matrix<double, 6, 1> StateHelper::CloneTdJacobian(const ImuStateValue& imu,
                                                         const Eigen::Vector3d& w_I_rad_s) {
  // Pose at t + td_hat + dtd: R_G_I Exp(w dtd) = Exp(R_G_I w dtd) R_G_I, p + v dtd.
  Eigen::Matrix<double, 6, 1> J;
  J.head<3>() = imu.q_G_I * w_I_rad_s;
  J.tail<3>() = imu.v_G_I;
  return J;
}

PoseVariable* StateHelper::AugmentClone(State* state, int64_t t_cam_ns,
                                        const Eigen::Vector3d& w_I_rad_s) {
  if (state->clones_.count(t_cam_ns) != 0) {
    throw FilterError("StateHelper::AugmentClone: a clone for t_cam_ns=" +
                      std::to_string(t_cam_ns) + " exists");
  }
  const ImuState& imu = *state->imu_;
  if (!imu.estimated()) throw FilterError("StateHelper::AugmentClone: IMU not estimated");
  const int n = state->dim();
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(6, n);
  J.block<3, 3>(0, imu.id() + ImuState::kTheta).setIdentity();
  J.block<3, 3>(3, imu.id() + ImuState::kP).setIdentity();
  if (state->td_->estimated()) J.col(state->td_->id()) = CloneTdJacobian(imu.value(), w_I_rad_s);
  const Eigen::MatrixXd JP = J * state->P_;  // 6 x n
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(n + 6, n + 6);
  P.topLeftCorner(n, n) = state->P_;
  P.block(n, 0, 6, n) = JP;
  P.block(0, n, n, 6) = JP.transpose();
  Eigen::Matrix<double, 6, 6> Pcc = JP * J.transpose();
  P.block<6, 6>(n, n) = 0.5 * (Pcc + Pcc.transpose());
  state->P_ = std::move(P);
  auto clone = std::make_unique<PoseVariable>(imu.value().q_G_I, imu.value().p_G_I,
                                              "clone_" + std::to_string(t_cam_ns));
  clone->id_ = n;
  PoseVariable* raw = clone.get();
  state->order_.push_back(raw);
  state->clones_.emplace(t_cam_ns, std::move(clone));
  return raw;
}

LandmarkVariable* StateHelper::InitializeLandmark(State* state, int64_t feature_id,
                                                  const Eigen::Vector3d& p_G_f,
                                                  const std::vector<Variable*>& vars,
                                                  const Eigen::MatrixXd& H_x1,
                                                  const Eigen::Matrix3d& H_f1,
                                                  const Eigen::Vector3d& r1, double sigma2) {
  const char* where = "StateHelper::InitializeLandmark";
  if (state->landmarks_.count(feature_id) != 0) {
    throw FilterError(std::string(where) + ": landmark " + std::to_string(feature_id) +
                      " exists");
  }
  const std::vector<int> idx = Indices(vars, where);
  const int m = static_cast<int>(idx.size());
  if (H_x1.rows() != 3 || H_x1.cols() != m || !(sigma2 > 0.0)) {
    throw FilterError(std::string(where) + ": H_x1 must be 3x" + std::to_string(m) +
                      " and sigma2 > 0");
  }
  const Eigen::FullPivLU<Eigen::Matrix3d> lu(H_f1);
  if (!H_f1.allFinite() || !H_x1.allFinite() || !r1.allFinite() || !lu.isInvertible()) {
    throw FilterError(std::string(where) + ": H_f1 singular or non-finite input");
  }
  const Eigen::Matrix3d Hinv = lu.inverse();
  const Eigen::MatrixXd A = Hinv * H_x1;                       // 3 x m
  const Eigen::MatrixXd Pxa = state->P_(idx, Eigen::all);     // m x n
  const Eigen::MatrixXd Pfa = -A * Pxa;                        // 3 x n
  Eigen::Matrix3d Pff = -Pfa(Eigen::all, idx) * A.transpose();
  Pff.noalias() += sigma2 * Hinv * Hinv.transpose();
  Pff = (0.5 * (Pff + Pff.transpose())).eval();
  if (!IsSymmetricPd(Pff)) {
    throw FilterError(std::string(where) + ": landmark covariance not positive definite");
  }
  const int n = state->dim();
  Eigen::MatrixXd P(n + 3, n + 3);
  P.topLeftCorner(n, n) = state->P_;
  P.block(n, 0, 3, n) = Pfa;
  P.block(0, n, n, 3) = Pfa.transpose();
  P.block<3, 3>(n, n) = Pff;
  state->P_ = std::move(P);
  auto lm = std::make_unique<LandmarkVariable>(feature_id, p_G_f);  // first estimate p_G_f
  lm->set(p_G_f + Hinv * r1);
  lm->id_ = n;
  LandmarkVariable* raw = lm.get();
  state->order_.push_back(raw);
  state->landmarks_.emplace(feature_id, std::move(lm));
  return raw;
}

void StateHelper::ReanchorFirstEstimates(State* state, bool imu, bool clones, bool keep_gauge) {
  std::vector<Variable*> vars;
  if (state->imu().estimated()) vars.push_back(&state->imu());
  for (auto& kv : state->clones()) {
    if (kv.second->estimated()) vars.push_back(kv.second.get());
  }
  // Landmarks keep their first estimates; their gauge rows enter the transport unchanged.
  for (auto& kv : state->landmarks()) {
    if (kv.second->estimated()) vars.push_back(kv.second.get());
  }
  const bool transport = keep_gauge && !vars.empty();
  Eigen::MatrixXd N0;
  if (transport) N0 = GaugeAtFirstEstimates(vars, &state->imu());
  if (imu) state->imu().SaveFirstEstimate();
  if (clones) {
    for (auto& kv : state->clones()) kv.second->SaveFirstEstimate();
  }
  if (!transport) return;
  const Eigen::MatrixXd N1 = GaugeAtFirstEstimates(vars, &state->imu());
  const Eigen::MatrixXd T = GaugeTransport(N0, N1);
  Propagate(state, vars, T, Eigen::MatrixXd::Zero(T.rows(), T.cols()), state->t_ns());
}

void StateHelper::Marginalize(State* state, Variable* var) {
  if (var == state->imu_.get()) {
    throw FilterError("StateHelper::Marginalize: the IMU state cannot be marginalised");
  }
  if (!var->estimated()) {
    throw FilterError("StateHelper::Marginalize: '" + var->name() + "' is not estimated");
  }
  const int id = var->id(), sz = var->size(), n = state->dim();
  std::vector<int> keep;
  for (int i = 0; i < n; ++i) {
    if (i < id || i >= id + sz) keep.push_back(i);
  }
  state->P_ = Eigen::MatrixXd(state->P_(keep, keep));
  auto& order = state->order_;
  order.erase(std::remove(order.begin(), order.end(), var), order.end());
  for (Variable* v : order) {
    if (v->id_ > id) v->id_ -= sz;
  }
  var->id_ = -1;
  for (auto it = state->clones_.begin(); it != state->clones_.end(); ++it) {
    if (it->second.get() == var) {
      state->clones_.erase(it);
      return;
    }
  }
  for (auto it = state->landmarks_.begin(); it != state->landmarks_.end(); ++it) {
    if (it->second.get() == var) {
      state->landmarks_.erase(it);
      return;
    }
  }
}

void StateHelper::CheckCovariance(const State& state, const char* where) {
  const CovarianceCheckResult r = TestCovariance(state);
  if (!r.ok) throw FilterError(std::string(where) + ": " + r.reason);
}

CovarianceCheckResult StateHelper::TestCovariance(const State& state) {
  return CheckCovarianceFull(state.P_, state.check_options_.relative_tolerance);
}

}  // namespace tdvio

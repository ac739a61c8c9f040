#include "update/map_iterated_update.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Cholesky>

#include "tdvio/core/error.h"
#include "tdvio/core/time.h"
#include "math/so3.h"
#include "update/measurement_compression.h"

namespace tdvio {

namespace {

// Offsets of the variables in the error vector of lin.vars (-1 when absent).
struct Columns {
  int imu = -1, ext = -1, td = -1, board = -1;
};

Columns ColumnsOf(const State& state, const std::vector<Variable*>& vars) {
  Columns c;
  int col = 0;
  for (const Variable* v : vars) {
    if (v == &state.imu()) c.imu = col;
    if (v == &state.extrinsics()) c.ext = col;
    if (v == &state.td()) c.td = col;
    if (v == state.board_gravity()) c.board = col;
    col += v->size();
  }
  return c;
}

// The Gauss-Newton point of prior + whitened rows, dx = (P^-1 + H^T H)^-1 H^T y (which is
// P H^T (H P H^T + I)^-1 y); false when the information matrix is not positive definite.
bool GaussNewtonStep(const Eigen::MatrixXd& P_inv, const MapLinearization& lin,
                     const Eigen::VectorXd& y, Eigen::VectorXd* dx) {
  const Eigen::MatrixXd A = P_inv + lin.H.transpose() * lin.H;
  const Eigen::LLT<Eigen::MatrixXd> llt(A);
  if (llt.info() != Eigen::Success) return false;
  *dx = llt.solve(lin.H.transpose() * y);
  return dx->allFinite();
}


}  // namespace

bool IteratePoint(const State& state, const std::vector<Variable*>& vars,
                  const MapUpdater& updater, const Eigen::VectorXd& dx, int64_t dt_ns,
                  const Eigen::Vector3d& w_I_rad_s, const ImuBuffer& imu,
                  const Propagator& propagator, MapLinearizationPoint* at, std::string* why) {
  const Columns col = ColumnsOf(state, vars);
  const ImuStateValue& x0 = state.imu().value();
  const bool has_dx = dx.size() > 0;
  const ImuStateValue xi = has_dx ? x0.BoxPlus(dx.segment<ImuState::kSize>(col.imu)) : x0;
  *at = updater.PointAt(state, w_I_rad_s);
  if (has_dx && col.ext >= 0) {
    at->in.q_C_I = LeftPerturb(at->in.q_C_I, dx.segment<3>(col.ext + Extrinsics::kPhi));
    at->in.p_C_I += dx.segment<3>(col.ext + Extrinsics::kP);
  }
  if (has_dx && col.board >= 0) {
    const Eigen::Vector3d db(dx(col.board), dx(col.board + 1), 0.0);
    at->in.R_G_B = so3::Orthonormalize(so3::Exp(db) * at->in.R_G_B);
  }
  // The IMU pose at the iterate's observation time t_cam + dt + td_0 + dtd, along the IMU.
  const int64_t t0 = state.t_ns();
  int64_t t1 = t0 + dt_ns;
  if (has_dx && col.td >= 0) t1 += SecondsToNs(dx(col.td));
  if (!imu.empty()) t1 = std::clamp(t1, imu.oldest_t_ns(), imu.newest_t_ns());
  ImuStateValue yi = xi;
  Matrix15d Phi = Matrix15d::Identity();
  Eigen::Vector3d w_I = w_I_rad_s + x0.bg_rad_s - xi.bg_rad_s;
  if (t1 != t0) {
    const PropagationResult pr = propagator.ShiftValue(imu, xi, t0, t1, &yi, &Phi);
    if (!pr.ok) {
      *why = "iterate: " + pr.message;
      return false;
    }
    w_I = pr.w_I_rad_s;
  }
  at->in.q_G_I = yi.q_G_I;
  at->in.p_G_I = yi.p_G_I;
  at->in.v_G_I = yi.v_G_I;
  at->in.w_I_rad_s = w_I;
  at->dpose_dimu = Phi.topRows<6>();
  at->shifted = true;
  return true;
}

MapLinearization StackFrames(std::vector<MapLinearization>&& frames, bool identity_noise) {
  bool any_g = false;
  Eigen::Index rows = 0;
  for (const MapLinearization& f : frames) {
    any_g = any_g || f.G.size() > 0;
    rows += f.r.size();
  }
  Eigen::MatrixXd G;
  if (any_g) G = Eigen::MatrixXd::Zero(rows, 6 * static_cast<Eigen::Index>(frames.size()));
  MapLinearization out;
  Eigen::Index row = 0;
  for (size_t i = 0; i < frames.size(); ++i) {
    MapLinearization& f = frames[i];
    const Eigen::Index n = f.r.size();
    if (f.G.size() > 0) G.block(row, 6 * static_cast<Eigen::Index>(i), n, 6) = f.G;
    row += n;
    f.G.resize(0, 0);
    AppendRows(&out, std::move(f), identity_noise);
  }
  out.G = std::move(G);
  return out;
}

MapLinearization LinearizeFrames(State* state, const std::vector<MapUpdateFrame>& frames,
                                 const MapUpdater& updater, const Eigen::VectorXd& dx,
                                 bool gate, bool whiten, const Eigen::Vector3d& w_I_rad_s,
                                 const ImuBuffer& imu, const Propagator& propagator,
                                 std::string* why) {
  const std::vector<Variable*> vars = updater.Variables(state);
  int m = 0;
  for (const Variable* v : vars) m += v->size();
  std::vector<MapLinearization> per_frame;
  per_frame.reserve(frames.size());
  for (const MapUpdateFrame& f : frames) {
    MapLinearization l;
    if (f.dt_ns == 0 && dx.size() == 0) {
      l = updater.Linearize(state, f.frame, w_I_rad_s);
    } else {
      MapLinearizationPoint at;
      std::string w;
      if (!IteratePoint(*state, vars, updater, dx, f.dt_ns, w_I_rad_s, imu, propagator, &at,
                        &w)) {
        if (why != nullptr) *why = w;
        l.vars = vars;
        l.H.resize(0, m);
        l.r.resize(0);
        per_frame.push_back(std::move(l));  // keeps the frames' G blocks in place
        continue;
      }
      at.pose_noise_cov = f.pose_noise_cov;
      l = updater.Linearize(state, f.frame, at, gate);
    }
    if (whiten) WhitenRows(&l);
    per_frame.push_back(std::move(l));
  }
  MapLinearization out = StackFrames(std::move(per_frame), /*identity_noise=*/whiten);
  out.vars = vars;
  if (out.H.rows() == 0) {
    out.H.resize(0, m);
    out.r.resize(0);
    out.R.resize(0, 0);
    out.G.resize(0, 0);
  }
  return out;
}

bool FoldPoseNoise(MapLinearization* lin, const Eigen::MatrixXd& pose_noise, double* dropped_sq) {
  *dropped_sq = 0.0;
  if (lin->G.size() == 0) return true;
  const Eigen::Index n = lin->H.cols(), g = lin->G.cols();
  if (pose_noise.rows() != g || pose_noise.cols() != g) {
    throw FilterError("FoldPoseNoise: pose noise " + std::to_string(pose_noise.rows()) + " x " +
                      std::to_string(pose_noise.cols()) + " for " + std::to_string(g) +
                      " columns of G");
  }
  Eigen::MatrixXd A(lin->r.size(), n + g);
  A << lin->H, lin->G;
  Eigen::VectorXd r = std::move(lin->r);
  CompressMeasurementInPlace(&A, &r, dropped_sq);
  const Eigen::MatrixXd Gc = A.rightCols(g);
  Eigen::MatrixXd S = Gc * pose_noise * Gc.transpose();
  S.diagonal().array() += 1.0;
  const Eigen::LLT<Eigen::MatrixXd> llt(S);
  if (llt.info() != Eigen::Success) return false;  // rows of a far-off iterate (huge G)
  lin->H = llt.matrixL().solve(A.leftCols(n));
  lin->r = llt.matrixL().solve(r);
  lin->G.resize(0, 0);
  return true;
}

MapIterationResult IterateMapUpdate(State* state, const std::vector<MapUpdateFrame>& frames,
                                    const MapUpdater& updater, const MapLinearization& lin0,
                                    const Eigen::Vector3d& w_I_rad_s, const ImuBuffer& imu,
                                    const Propagator& propagator,
                                    const MapIterationOptions& options,
                                    const Eigen::MatrixXd& pose_noise) {
  MapIterationResult out;
  out.iterations = 1;
  out.dx = Eigen::VectorXd::Zero(lin0.H.cols());
  // Every linearisation over dx alone, the frames' pose noise marginalised; what the
  // compression leaves out of the objective is kept beside it.
  bool with_noise = pose_noise.size() > 0;
  auto fold = [&](MapLinearization* l, double* dropped_sq) {
    *dropped_sq = 0.0;
    if (!with_noise) {
      l->G.resize(0, 0);
      return true;
    }
    return FoldPoseNoise(l, pose_noise, dropped_sq);
  };
  MapLinearization lin = lin0;  // at the state: dx = 0
  if (lin.R.size() > 0) WhitenRows(&lin);
  double lin_dropped = 0.0;
  if (!fold(&lin, &lin_dropped)) {
    // Not at the prior's own rows in practice; then without the pose noise throughout, so
    // that every iterate is compared on the same objective.
    with_noise = false;
    lin = lin0;
    if (lin.R.size() > 0) WhitenRows(&lin);
    lin.G.resize(0, 0);
    out.why = "the first window's pose noise could not be folded at the prior";
  }
  Eigen::VectorXd dx = out.dx;
  auto finish = [&]() {
    // The update from the prior with the last linearisation: x0 [+] K (r + H dx), R = I.
    lin.r += lin.H * dx;
    CompressMeasurementInPlace(&lin.H, &lin.r);
    lin.R = Eigen::MatrixXd::Identity(lin.r.size(), lin.r.size());
    out.lin = std::move(lin);
    out.dx = dx;
    return out;
  };
  if (lin0.r.size() == 0) {
    out.why = "no observation";
    return finish();
  }
  const std::vector<const Variable*> cvars(lin0.vars.begin(), lin0.vars.end());
  const Eigen::MatrixXd P = state->Covariance(cvars);
  const Eigen::VectorXd sigma = P.diagonal().cwiseSqrt();
  const Eigen::LLT<Eigen::MatrixXd> P_llt(P);
  if (P_llt.info() != Eigen::Success) {
    out.why = "the prior covariance is not positive definite";
    return finish();
  }
  const Eigen::MatrixXd P_inv = P_llt.solve(Eigen::MatrixXd::Identity(P.rows(), P.cols()));
  // The Gauss-Newton objective: prior plus (whitened) observations at the iterate.
  auto cost = [&](const Eigen::VectorXd& d, const MapLinearization& l) {
    return d.dot(P_inv * d) + l.r.squaredNorm();
  };
  double J = cost(dx, lin) + lin_dropped;
  Eigen::VectorXd step;
  if (!GaussNewtonStep(P_inv, lin, lin.r, &step)) {
    out.why = "information matrix not positive definite";
    return finish();
  }
  for (int it = 2; it <= options.max_iterations; ++it) {
    // The step towards the Gauss-Newton point, halved while it does not lower the objective.
    bool accepted = false;
    double scale = 1.0;
    for (int h = 0; h <= options.max_step_halvings && out.iterations < options.max_iterations;
         ++h, scale *= 0.5) {
      const Eigen::VectorXd cand = dx + scale * (step - dx);
      std::string why;
      MapLinearization l = LinearizeFrames(state, frames, updater, cand, /*gate=*/false,
                                           /*whiten=*/true, w_I_rad_s, imu, propagator, &why);
      ++out.iterations;
      // An observation left the view (or a frame the IMU data) at this iterate.
      if (l.r.size() != lin0.r.size()) {
        out.why = why.empty() ? "an observation left the view at an iterate" : why;
        continue;
      }
      double l_dropped = 0.0;
      if (!fold(&l, &l_dropped)) {
        out.why = "the marginal noise of an iterate is not positive definite";
        continue;
      }
      const double Jc = cost(cand, l) + l_dropped;
      if (Jc < J) {
        dx = cand;
        lin = std::move(l);
        lin_dropped = l_dropped;
        J = Jc;
        accepted = true;
        break;
      }
    }
    if (!accepted) {
      if (out.why.empty()) out.why = "no step lowers the objective";
      break;
    }
    out.why.clear();
    Eigen::VectorXd step_next;
    if (!GaussNewtonStep(P_inv, lin, lin.r + lin.H * dx, &step_next)) {
      out.why = "information matrix not positive definite at an iterate";
      break;
    }
    const double change = ((step_next - dx).array() / sigma.array()).abs().maxCoeff();
    step = step_next;
    if (change < options.tolerance_sigma) {
      out.converged = true;
      break;
    }
  }
  return finish();
}

}  // namespace tdvio

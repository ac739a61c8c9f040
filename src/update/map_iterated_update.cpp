#include "update/map_iterated_update.h"

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include <Eigen/Cholesky>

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

MapLinearization LinearizeFrames(State* state, const std::vector<MapUpdateFrame>& frames,
                                 const MapUpdater& updater, const Eigen::VectorXd& dx,
                                 bool gate, bool whiten, const Eigen::Vector3d& w_I_rad_s,
                                 const ImuBuffer& imu, const Propagator& propagator,
                                 std::string* why) {
  MapLinearization out;
  out.vars = updater.Variables(state);
  for (const MapUpdateFrame& f : frames) {
    MapLinearization l;
    if (f.dt_ns == 0 && dx.size() == 0) {
      l = updater.Linearize(state, f.frame, w_I_rad_s);
    } else {
      MapLinearizationPoint at;
      std::string w;
      if (!IteratePoint(*state, out.vars, updater, dx, f.dt_ns, w_I_rad_s, imu, propagator,
                        &at, &w)) {
        if (why != nullptr) *why = w;
        continue;
      }
      l = updater.Linearize(state, f.frame, at, gate);
    }
    if (whiten) WhitenRows(&l);
    AppendRows(&out, std::move(l), /*identity_noise=*/whiten);
  }
  if (out.H.rows() == 0) {
    int m = 0;
    for (const Variable* v : out.vars) m += v->size();
    out.H.resize(0, m);
    out.r.resize(0);
    out.R.resize(0, 0);
  }
  return out;
}

MapIterationResult IterateMapUpdate(State* state, const std::vector<MapUpdateFrame>& frames,
                                    const MapUpdater& updater, const MapLinearization& lin0,
                                    const Eigen::Vector3d& w_I_rad_s, const ImuBuffer& imu,
                                    const Propagator& propagator,
                                    const MapIterationOptions& options) {
  MapIterationResult out;
  out.iterations = 1;
  out.dx = Eigen::VectorXd::Zero(lin0.H.cols());
  MapLinearization lin = lin0;  // at the state: dx = 0
  if (lin.R.size() > 0) WhitenRows(&lin);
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
  double J = cost(dx, lin);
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
      const double Jc = cost(cand, l);
      if (Jc < J) {
        dx = cand;
        lin = std::move(l);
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

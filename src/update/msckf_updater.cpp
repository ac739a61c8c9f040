#include "update/msckf_updater.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <map>
#include <memory>
#include <set>
#include <sstream>

#include <Eigen/Cholesky>

#include "tdvio/core/error.h"
#include "core/option_check.h"
#include "math/so3.h"
#include "state/gauge.h"
#include "state/state_helper.h"
#include "update/chi2.h"
#include "update/feature_linearity.h"
#include "update/measurement_compression.h"
#include "update/nullspace.h"

namespace tdvio {

std::string MsckfOptions::validate() const {
  if (!(std::isfinite(pixel_sigma_px) && pixel_sigma_px > 0.0)) {
    return "pixel_sigma_px must be finite and > 0 (got " + std::to_string(pixel_sigma_px) + ")";
  }
  return CheckOptions(*this);
}

MsckfUpdater::MsckfUpdater(const MsckfOptions& options, const CameraIntrinsics& intrinsics)
    : options_(options), camera_(intrinsics) {
  const std::string why = options_.validate();
  if (!why.empty()) throw InputError("MsckfUpdater: invalid options: " + why);
}

double MsckfUpdater::GateThreshold(int dof) {
  if (dof < 1) return 0.0;
  if (static_cast<int>(chi2_cache_.size()) <= dof) chi2_cache_.resize(dof + 1, 0.0);
  if (chi2_cache_[dof] == 0.0) chi2_cache_[dof] = ChiSquareQuantile(options_.gating_probability, dof);
  return chi2_cache_[dof];
}

MsckfTrackStatus MsckfUpdater::Linearize(const State& state, const MsckfTrack& track,
                                         MsckfFeatureSystem* system,
                                         TriangulationStatus* triangulation_status,
                                         MsckfCounters* counts) const {
  return LinearizeTrack(state, track, camera_, options_, options_.jacobians, system,
                        triangulation_status, counts);
}

struct MsckfUpdater::Stacked {
  std::vector<Variable*> vars;  ///< clones used (by stamp), then the extrinsics if used
  Eigen::MatrixXd H;            ///< compressed
  Eigen::VectorXd r;            ///< compressed
};

namespace {

// Error-state indices of the variables, in order.
std::vector<int> ErrorIndices(const std::vector<const Variable*>& vars) {
  std::vector<int> idx;
  for (const Variable* v : vars) {
    for (int j = 0; j < v->size(); ++j) idx.push_back(v->id() + j);
  }
  return idx;
}

// Values of every variable of the state (the iterated update restarts from them).
struct StateValues {
  ImuStateValue imu;
  Eigen::Quaterniond q_C_I;
  Eigen::Vector3d p_C_I;
  double td_s = 0.0;
  Eigen::Matrix3d R_G_B = Eigen::Matrix3d::Identity();
  std::map<int64_t, std::pair<Eigen::Quaterniond, Eigen::Vector3d>> clones;
  std::map<int64_t, Eigen::Vector3d> landmarks;  // SLAM landmarks (filter/slam_mode.h)

  explicit StateValues(const State& s)
      : imu(s.imu().value()),
        q_C_I(s.extrinsics().q_C_I()),
        p_C_I(s.extrinsics().p_C_I()),
        td_s(s.td().td_s()) {
    if (s.board_gravity()) R_G_B = s.board_gravity()->R_G_B();
    for (const auto& [t, c] : s.clones()) clones.emplace(t, std::make_pair(c->q_G_I(), c->p_G_I()));
    for (const auto& [id, f] : s.landmarks()) landmarks.emplace(id, f->p_G_f());
  }
  void RestoreTo(State* s) const {
    s->imu().set_value(imu);
    s->extrinsics().set(q_C_I, p_C_I);
    s->td().set(td_s);
    if (s->board_gravity()) s->board_gravity()->set(R_G_B);
    for (const auto& [t, qp] : clones) s->clone(t)->set(qp.first, qp.second);
    for (const auto& [id, p] : landmarks) s->landmark(id)->set(p);
  }
};

}  // namespace

void MsckfUpdater::BuildStacked(const State& state, const std::vector<MsckfTrack>& tracks,
                                MsckfJacobians jacobians, const Eigen::VectorXd* e,
                                MsckfCounters* counts,
                                Stacked* out) {
  MsckfCounters& cnt = *counts;
  const double sigma2 = options_.pixel_sigma_px * options_.pixel_sigma_px;
  struct Accepted {
    std::vector<int64_t> keys;
    bool with_ex;
    Eigen::MatrixXd H;
    Eigen::VectorXd r;
  };
  std::vector<Accepted> accepted;
  // The feature linearity test applies once td has settled (docs/math/msckf.md,
  // "Low-parallax tracks"): the first window, td still far off, needs those tracks.
  const double td_max = options_.feature_test_max_td_sigma_s;
  const bool test_linearity = options_.max_feature_relative_sigma > 0.0 &&
                              (td_max == 0.0 || state.td_sigma_s() <= td_max);
  MsckfFeatureSystem sys;
  for (const MsckfTrack& track : tracks) {
    ++cnt.tracks;
    TriangulationStatus ts = TriangulationStatus::kOk;
    const MsckfTrackStatus st = LinearizeTrack(state, track, camera_, options_, jacobians, &sys, &ts, &cnt);
    if (st == MsckfTrackStatus::kTooShort) {
      ++cnt.too_short;
      continue;
    }
    if (st == MsckfTrackStatus::kTriangulationFailed) {
      ++cnt.triangulation_failed;
      ++cnt.triangulation[static_cast<int>(ts)];
      continue;
    }
    if (st == MsckfTrackStatus::kProjectionFailed) {
      ++cnt.projection_failed;
      continue;
    }
    if (test_linearity && !(FeatureRelativeSigma(state, sys, options_.pixel_sigma_px) <=
                            options_.max_feature_relative_sigma)) {
      ++cnt.poorly_conditioned;
      continue;
    }
    // R = sigma^2 I + scale S (the feature's second-order rest), by whitening the rows.
    if (options_.second_order_inflation > 0.0 &&
        !WhitenBySecondOrderRest(state, camera_, options_.pixel_sigma_px,
                                 options_.second_order_inflation, &sys,
                                 options_.triangulation.min_depth_m)) {
      ++cnt.poorly_conditioned;
      continue;
    }
    // Left null-space projection removes dp_f (Mourikis & Roumeliotis 2007 eq. 23-24).
    NullspaceProjectInPlace(&sys.H_f, &sys.H_x, &sys.r);
    std::vector<const Variable*> vars;
    for (int64_t t : sys.clone_keys) vars.push_back(state.clone(t));
    if (sys.with_extrinsics) vars.push_back(&state.extrinsics());
    // Iterated update: residual wrt the prior, r(x_i) + H_i (x_i [-] x0).
    if (e) sys.r += sys.H_x * (*e)(ErrorIndices(vars));
    if (options_.enable_gating) {
      const Eigen::MatrixXd P = state.Covariance(vars);
      Eigen::MatrixXd S = sys.H_x * P * sys.H_x.transpose();
      S.diagonal().array() += sigma2;
      Eigen::LDLT<Eigen::MatrixXd> ldlt(S);
      const double gamma = sys.r.dot(ldlt.solve(sys.r));
      if (!(gamma <= GateThreshold(static_cast<int>(sys.r.size())))) {
        ++cnt.gated;
        continue;
      }
      cnt.nis_used += gamma;
      cnt.nis_dof += static_cast<int64_t>(sys.r.size());
    }
    ++cnt.tracks_used;
    cnt.observations_used += static_cast<int64_t>(sys.clone_keys.size());
    accepted.push_back({sys.clone_keys, sys.with_extrinsics, sys.H_x, sys.r});
  }
  out->vars.clear();
  out->H.resize(0, 0);
  out->r.resize(0);
  if (accepted.empty()) return;

  // Stack over the union of the clones used (by stamp) and the extrinsics.
  std::map<int64_t, int> clone_col;
  bool with_ex = false;
  int rows = 0;
  for (const Accepted& a : accepted) {
    for (int64_t t : a.keys) clone_col.emplace(t, 0);
    with_ex = with_ex || a.with_ex;
    rows += static_cast<int>(a.r.size());
  }
  // The variables are the state's own (EkfUpdate needs them non-const).
  State& mutable_state = const_cast<State&>(state);
  int cols = 0;
  for (auto& [t, col] : clone_col) {
    col = cols;
    cols += 6;
    out->vars.push_back(mutable_state.clone(t));
  }
  const int ex_col = cols;
  if (with_ex) {
    out->vars.push_back(&mutable_state.extrinsics());
    cols += 6;
  }
  Eigen::MatrixXd& H = out->H;
  Eigen::VectorXd& r = out->r;
  H = Eigen::MatrixXd::Zero(rows, cols);
  r.resize(rows);
  int row = 0;
  for (const Accepted& a : accepted) {
    const int n = static_cast<int>(a.r.size());
    for (size_t k = 0; k < a.keys.size(); ++k) {
      H.block(row, clone_col.at(a.keys[k]), n, 6) = a.H.middleCols(6 * k, 6);
    }
    if (a.with_ex) H.block(row, ex_col, n, 6) = a.H.middleCols(6 * a.keys.size(), 6);
    r.segment(row, n) = a.r;
    row += n;
  }
  cnt.rows_before_compression = rows;
  // QR compression (Mourikis & Roumeliotis 2007 eq. 26-28); R stays σ² I.
  CompressMeasurementInPlace(&H, &r);
  cnt.rows_after_compression = r.size();
}

std::string MsckfIterationOptions::validate() const {
  std::ostringstream os;
  if (max_iterations < 1) {
    os << "max_iterations must be >= 1 (got " << max_iterations << ")";
  } else if (!(min_correction_sigma >= 0.0 && std::isfinite(min_correction_sigma))) {
    os << "min_correction_sigma must be finite and >= 0 (got " << min_correction_sigma << ")";
  } else if (!(tolerance_sigma > 0.0 && std::isfinite(tolerance_sigma))) {
    os << "tolerance_sigma must be finite and > 0 (got " << tolerance_sigma << ")";
  } else if (max_step_halvings < 0) {
    os << "max_step_halvings must be >= 0 (got " << max_step_halvings << ")";
  } else if (!(linear_tolerance_sigma >= 0.0 && std::isfinite(linear_tolerance_sigma))) {
    os << "linear_tolerance_sigma must be finite and >= 0 (got " << linear_tolerance_sigma << ")";
  }
  return os.str();
}

MsckfUpdateResult MsckfUpdater::Update(State* state, const std::vector<MsckfTrack>& tracks,
                                       const MsckfIterationOptions& iteration) {
  const std::string why = iteration.validate();
  if (!why.empty()) throw InputError("MsckfUpdater::Update: iteration." + why);
  const int max_iterations = iteration.max_iterations;
  MsckfUpdateResult result;
  const double sigma2 = options_.pixel_sigma_px * options_.pixel_sigma_px;
  // Iterated EKF (docs/math/msckf.md, "Iterated update"): x0, P0 = the prior; e = x_i [-] x0.
  std::unique_ptr<StateValues> x0;
  if (max_iterations > 1) x0 = std::make_unique<StateValues>(*state);
  const Eigen::MatrixXd& P0 = state->covariance();  // unchanged until the final EkfUpdate
  Eigen::VectorXd e = Eigen::VectorXd::Zero(state->dim());
  Stacked s;
  Stacked plain;               // the first (plain, FEJ) linearisation
  MsckfCounters plain_counts;
  // The EKF terms (P0 H^T, Cholesky of S, dx) of s and of plain, computed once in the loop
  // and reused by the final update (StateHelper::PrepareUpdate / ApplyUpdate).
  EkfUpdateTerms terms, plain_terms;
  bool have_terms = false;
  Eigen::VectorXd e_prev = e;  // the last iterate whose linearisation was kept
  int used_prev = 0;           // tracks used there
  int halvings = 0;            // consecutive step halvings
  for (int it = 0;; ++it) {
    result.counts = MsckfCounters();
    // Iteration 0 at the configured Jacobians; re-linearisations at the iterate (current
    // values), observability-constrained with kOc.
    const MsckfJacobians jac = it == 0 || (options_.jacobians == MsckfJacobians::kOc &&
                                           iteration.constrain_iterations)
                                   ? options_.jacobians
                                   : MsckfJacobians::kCurrent;
    BuildStacked(*state, tracks, jac, it > 0 ? &e : nullptr, &result.counts, &s);
    result.iterations = it + 1;
    ++result.linearisations;
    have_terms = false;
    // Step control: if the step left fewer than half the tracks usable (they triangulate
    // behind the camera or fail the gate at the new iterate: the Gauss-Newton step was far
    // too long, e.g. a velocity step of metres per second over the window), go back half
    // way towards the previous iterate and re-linearise there (docs/math/msckf.md,
    // "Iterated update").
    const int used = result.counts.tracks_used;
    if (it > 0 && 2 * used < used_prev && halvings < iteration.max_step_halvings &&
        it + 1 < max_iterations) {
      ++halvings;
      ++result.step_halvings;
      e = e_prev + 0.5 * (e - e_prev);
      x0->RestoreTo(state);
      for (Variable* v : state->estimated_variables()) v->BoxPlus(e.segment(v->id(), v->size()));
      continue;
    }
    halvings = 0;
    if (s.vars.empty()) break;
    if (it + 1 >= max_iterations) break;
    // e_{i+1} = K_i (r(x_i) + H_i e_i), K_i = P0 H_i^T (H_i P0 H_i^T + R)^-1: the dx of an
    // EKF update from the prior (the state's covariance is still P0).
    try {
      terms = StateHelper::PrepareUpdate(*state, s.vars, s.H, s.r,
                                         sigma2 * Eigen::MatrixXd::Identity(s.r.size(), s.r.size()));
    } catch (const FilterError&) {
      break;  // the final EkfUpdate below reports it
    }
    have_terms = true;
    const Eigen::VectorXd e_next = terms.dx;
    if (!e_next.allFinite()) break;
    double step = 0.0;
    for (int j = 0; j < state->dim(); ++j) {
      step = std::max(step, std::abs(e_next(j) - e(j)) / std::sqrt(std::max(P0(j, j), 1e-300)));
    }
    result.last_step = step;
    // Small plain correction: the plain (FEJ) update. Converged: this linearisation is the last.
    if (it == 0 && step < iteration.min_correction_sigma) break;
    if (step < iteration.tolerance_sigma) break;
    if (it == 1 && result.step_halvings == 0 && step < iteration.linear_tolerance_sigma) {
      s = std::move(plain);  // linear enough: the plain update of the first linearisation
      terms = std::move(plain_terms);
      result.counts = plain_counts;
      result.iterations = 1;
      break;
    }
    if (it == 0) {
      plain = s;
      plain_counts = result.counts;
      plain_terms = terms;
    }
    used_prev = used;
    e_prev = e;
    e = e_next;
    x0->RestoreTo(state);
    for (Variable* v : state->estimated_variables()) v->BoxPlus(e.segment(v->id(), v->size()));
  }
  // The final update from the prior with the last linearisation.
  if (x0) x0->RestoreTo(state);
  MsckfCounters& cnt = result.counts;
  if (s.vars.empty()) {
    total_.Add(cnt);
    return result;
  }
  const Eigen::MatrixXd R = sigma2 * Eigen::MatrixXd::Identity(s.r.size(), s.r.size());
  UpdateInfo info;
  try {
    info = have_terms
               ? StateHelper::ApplyUpdate(state, terms, options_.check_covariance_pd)
               : StateHelper::EkfUpdate(state, s.vars, s.H, s.r, R, options_.check_covariance_pd);
  } catch (const FilterError&) {
    total_.Add(cnt);  // the tracks were examined; the state is unchanged (the prior)
    throw;
  }
  cnt.updates = 1;
  result.updated = true;
  result.rows = info.rows;
  result.chi2 = info.chi2;
  total_.Add(cnt);
  return result;
}

}  // namespace tdvio

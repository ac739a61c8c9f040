#include "tdvio/update/msckf_updater.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <map>
#include <memory>
#include <set>
#include <sstream>

#include <Eigen/Cholesky>

#include "tdvio/core/error.h"
#include "tdvio/math/so3.h"
#include "tdvio/state/gauge.h"
#include "tdvio/state/state_helper.h"
#include "tdvio/update/chi2.h"
#include "tdvio/update/measurement_compression.h"
#include "tdvio/update/nullspace.h"

namespace tdvio {

std::string MsckfOptions::validate() const {
  std::ostringstream os;
  if (!(pixel_sigma_px > 0.0)) {
    os << "pixel_sigma_px must be > 0 (got " << pixel_sigma_px << ")";
  } else if (!(gating_probability > 0.0 && gating_probability < 1.0)) {
    os << "gating_probability must be in (0, 1) (got " << gating_probability << ")";
  } else if (min_track_length < 2) {
    os << "min_track_length must be >= 2 (got " << min_track_length << ")";
  } else if (!(min_depth_m > 0.0)) {
    os << "min_depth_m must be > 0 (got " << min_depth_m << ")";
  } else {
    const std::string t = triangulation.validate();
    if (!t.empty()) os << "triangulation." << t;
  }
  return os.str();
}

void ApplyObservabilityConstraint(const std::vector<Eigen::Vector3d>& p_G_I_fej,
                                  bool with_extrinsics, const Eigen::Vector3d& p_G_f,
                                  Eigen::MatrixXd* H_x, Eigen::MatrixXd* H_f) {
  // docs/math/msckf.md, "Observability-constrained Jacobians" (Hesch et al. 2014; per
  // track): the minimal (Frobenius) change of the whole row block [H_x | H_f] with
  // [H_x | H_f] N = 0, i.e. H* = H (I - N (N^T N)^-1 N^T).
  const int m = static_cast<int>(p_G_I_fej.size());
  const int nx = 6 * m + (with_extrinsics ? 6 : 0);
  if (H_x->cols() != nx || H_f->cols() != 3 || H_x->rows() != H_f->rows()) {
    throw InputError("ApplyObservabilityConstraint: H_x must have " + std::to_string(nx) +
                     " columns and H_f 3, with equal rows (got " + std::to_string(H_x->cols()) +
                     ", " + std::to_string(H_f->cols()) + ", rows " +
                     std::to_string(H_x->rows()) + "/" + std::to_string(H_f->rows()) + ")");
  }
  const Eigen::Vector3d ez = Eigen::Vector3d::UnitZ();
  Eigen::MatrixXd N_x = Eigen::MatrixXd::Zero(nx, 4);  // extrinsic rows stay 0
  for (int k = 0; k < m; ++k) N_x.middleRows<6>(6 * k) = PoseGaugeRows(p_G_I_fej[k]);
  Eigen::Matrix<double, 3, 4> N_f;
  N_f.leftCols<3>().setIdentity();  // dp_f = t
  N_f.col(3) = ez.cross(p_G_f);     // dp_f = e_z x p_f (current triangulation)
  const Eigen::MatrixXd HN = (*H_x) * N_x + (*H_f) * N_f;  // rows x 4
  const Eigen::Matrix4d NtN = N_x.transpose() * N_x + N_f.transpose() * N_f;
  const Eigen::MatrixXd C = NtN.ldlt().solve(HN.transpose()).transpose();  // H N (N^T N)^-1
  H_x->noalias() -= C * N_x.transpose();
  H_f->noalias() -= C * N_f.transpose();
}

const char* MsckfTrackStatusName(MsckfTrackStatus status) {
  switch (status) {
    case MsckfTrackStatus::kUsed: return "used";
    case MsckfTrackStatus::kTooShort: return "too_short";
    case MsckfTrackStatus::kTriangulationFailed: return "triangulation_failed";
    case MsckfTrackStatus::kProjectionFailed: return "projection_failed";
    case MsckfTrackStatus::kGated: return "gated";
  }
  return "unknown";
}

void MsckfCounters::Add(const MsckfCounters& o) {
  tracks += o.tracks;
  tracks_used += o.tracks_used;
  too_short += o.too_short;
  triangulation_failed += o.triangulation_failed;
  for (int i = 0; i < kNumTriangulationStatus; ++i) triangulation[i] += o.triangulation[i];
  projection_failed += o.projection_failed;
  gated += o.gated;
  observations_used += o.observations_used;
  observations_without_clone += o.observations_without_clone;
  observations_undistort_failed += o.observations_undistort_failed;
  observations_duplicate += o.observations_duplicate;
  updates += o.updates;
  rows_before_compression += o.rows_before_compression;
  rows_after_compression += o.rows_after_compression;
}

std::string MsckfCounters::Summary() const {
  std::ostringstream os;
  os << "tracks=" << tracks << " used=" << tracks_used << " too_short=" << too_short
     << " triangulation{";
  bool first = true;
  for (int i = 1; i < kNumTriangulationStatus; ++i) {
    if (triangulation[i] == 0) continue;
    os << (first ? "" : " ") << TriangulationStatusName(static_cast<TriangulationStatus>(i))
       << "=" << triangulation[i];
    first = false;
  }
  os << "} projection_failed=" << projection_failed << " gated=" << gated
     << " obs_used=" << observations_used << " obs_without_clone=" << observations_without_clone
     << " obs_undistort_failed=" << observations_undistort_failed
     << " obs_duplicate=" << observations_duplicate << " updates=" << updates
     << " rows=" << rows_before_compression << "->" << rows_after_compression;
  return os.str();
}

bool PredictPixel(const CameraModel& camera, const Eigen::Matrix3d& R_G_I,
                  const Eigen::Vector3d& p_G_I, const Eigen::Matrix3d& R_C_I,
                  const Eigen::Vector3d& p_C_I, const Eigen::Vector3d& p_G_f,
                  Eigen::Vector2d* uv_px, Eigen::Matrix<double, 2, 6>* duv_dpose,
                  Eigen::Matrix<double, 2, 6>* duv_dextrinsics,
                  Eigen::Matrix<double, 2, 3>* duv_dpf, double min_depth_m) {
  // Li & Mourikis eq. 23 for an IMU-pose clone; Jacobians: docs/math/msckf.md.
  const Eigen::Vector3d d_G = p_G_f - p_G_I;
  const Eigen::Matrix3d R_I_G = R_G_I.transpose();
  const Eigen::Vector3d p_I = R_I_G * d_G;
  const Eigen::Vector3d p_C = R_C_I * p_I + p_C_I;
  const bool want_jac = duv_dpose || duv_dextrinsics || duv_dpf;
  Eigen::Matrix<double, 2, 3> duv_dpc;
  if (!camera.Project(p_C, uv_px, want_jac ? &duv_dpc : nullptr, min_depth_m)) return false;
  if (!want_jac) return true;
  const Eigen::Matrix<double, 2, 3> duv_dpG = duv_dpc * R_C_I * R_I_G;  // d uv / d p_G_f
  if (duv_dpose) {
    duv_dpose->leftCols<3>() = duv_dpG * so3::Skew(d_G);  // d p_C / d dθ_G
    duv_dpose->rightCols<3>() = -duv_dpG;                 // d p_C / d dp_G_I
  }
  if (duv_dextrinsics) {
    duv_dextrinsics->leftCols<3>() = -duv_dpc * so3::Skew(R_C_I * p_I);  // d p_C / d dφ_C
    duv_dextrinsics->rightCols<3>() = duv_dpc;                          // d p_C / d dp_C_I
  }
  if (duv_dpf) *duv_dpf = duv_dpG;
  return true;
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
  return LinearizeImpl(state, track, options_.jacobians, system, triangulation_status, counts);
}

MsckfTrackStatus MsckfUpdater::LinearizeImpl(const State& state, const MsckfTrack& track,
                                             MsckfJacobians jacobians,
                                             MsckfFeatureSystem* system,
                                             TriangulationStatus* triangulation_status,
                                             MsckfCounters* counts) const {
  if (triangulation_status) *triangulation_status = TriangulationStatus::kOk;
  // Usable observations, ordered by frame stamp (= clone key).
  std::map<int64_t, Eigen::Vector2d> obs;  // t_cam_ns -> uv_px
  std::map<int64_t, Eigen::Vector2d> xn;
  for (const MsckfObservation& o : track.observations) {
    if (state.clone(o.t_cam_ns) == nullptr) {
      if (counts) ++counts->observations_without_clone;
      continue;
    }
    if (obs.count(o.t_cam_ns) != 0) {
      if (counts) ++counts->observations_duplicate;
      continue;
    }
    Eigen::Vector2d x;
    if (!o.uv_px.allFinite() || !camera_.Undistort(o.uv_px, &x)) {
      if (counts) ++counts->observations_undistort_failed;
      continue;
    }
    obs.emplace(o.t_cam_ns, o.uv_px);
    xn.emplace(o.t_cam_ns, x);
  }
  if (static_cast<int>(obs.size()) < options_.min_track_length) return MsckfTrackStatus::kTooShort;

  // Camera poses from the current clones and extrinsics: T_G_C = T_G_I T_I_C.
  const Extrinsics& ex = state.extrinsics();
  const Eigen::Matrix3d R_C_I = ex.R_C_I();
  const Eigen::Vector3d p_C_I = ex.p_C_I();
  std::vector<Eigen::Isometry3d> T_G_C;
  std::vector<Eigen::Vector2d> xs;
  T_G_C.reserve(obs.size());
  xs.reserve(obs.size());
  for (const auto& [t, x] : xn) {
    const PoseVariable* c = state.clone(t);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = c->R_G_I() * R_C_I.transpose();
    T.translation() = c->p_G_I() - T.linear() * p_C_I;
    T_G_C.push_back(T);
    xs.push_back(x);
  }
  const TriangulationResult tri = TriangulatePoint(T_G_C, xs, options_.triangulation);
  if (!tri.ok()) {
    if (triangulation_status) *triangulation_status = tri.status;
    return MsckfTrackStatus::kTriangulationFailed;
  }

  const int m = static_cast<int>(obs.size());
  const bool with_ex = ex.estimated();
  const int cols = 6 * m + (with_ex ? 6 : 0);
  system->feature_id = track.feature_id;
  system->clone_keys.clear();
  system->with_extrinsics = with_ex;
  system->p_G_f = tri.p_G_f;
  system->H_x = Eigen::MatrixXd::Zero(2 * m, cols);
  system->H_f.resize(2 * m, 3);
  system->r.resize(2 * m);
  int k = 0;
  for (const auto& [t, uv] : obs) {
    const PoseVariable* c = state.clone(t);
    Eigen::Vector2d uv_hat;
    if (!PredictPixel(camera_, c->R_G_I(), c->p_G_I(), R_C_I, p_C_I, tri.p_G_f, &uv_hat,
                      nullptr, nullptr, nullptr, options_.min_depth_m)) {
      return MsckfTrackStatus::kProjectionFailed;
    }
    // Jacobians at the clone's first estimate (FEJ) or at its current value (current, oc).
    const bool use_fej = jacobians == MsckfJacobians::kFej;
    const Eigen::Matrix3d R_G_I_lin = use_fej ? c->q_G_I_fej().toRotationMatrix() : c->R_G_I();
    const Eigen::Vector3d p_G_I_lin = use_fej ? c->p_G_I_fej() : c->p_G_I();
    Eigen::Vector2d uv_lin;
    Eigen::Matrix<double, 2, 6> J_pose, J_ex;
    Eigen::Matrix<double, 2, 3> J_f;
    if (!PredictPixel(camera_, R_G_I_lin, p_G_I_lin, R_C_I, p_C_I, tri.p_G_f, &uv_lin, &J_pose,
                      &J_ex, &J_f, options_.min_depth_m)) {
      return MsckfTrackStatus::kProjectionFailed;
    }
    system->clone_keys.push_back(t);
    system->r.segment<2>(2 * k) = uv - uv_hat;
    system->H_x.block<2, 6>(2 * k, 6 * k) = J_pose;
    if (with_ex) system->H_x.block<2, 6>(2 * k, 6 * m) = J_ex;
    system->H_f.block<2, 3>(2 * k, 0) = J_f;
    ++k;
  }
  if (jacobians == MsckfJacobians::kOc) {
    std::vector<Eigen::Vector3d> p_fej;
    p_fej.reserve(m);
    for (int64_t t : system->clone_keys) p_fej.push_back(state.clone(t)->p_G_I_fej());
    ApplyObservabilityConstraint(p_fej, with_ex, tri.p_G_f, &system->H_x, &system->H_f);
  }
  return MsckfTrackStatus::kUsed;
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

  explicit StateValues(const State& s)
      : imu(s.imu().value()),
        q_C_I(s.extrinsics().q_C_I()),
        p_C_I(s.extrinsics().p_C_I()),
        td_s(s.td().td_s()) {
    if (s.board_gravity()) R_G_B = s.board_gravity()->R_G_B();
    for (const auto& [t, c] : s.clones()) clones.emplace(t, std::make_pair(c->q_G_I(), c->p_G_I()));
  }
  void RestoreTo(State* s) const {
    s->imu().set_value(imu);
    s->extrinsics().set(q_C_I, p_C_I);
    s->td().set(td_s);
    if (s->board_gravity()) s->board_gravity()->set(R_G_B);
    for (const auto& [t, qp] : clones) s->clone(t)->set(qp.first, qp.second);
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
  MsckfFeatureSystem sys;
  for (const MsckfTrack& track : tracks) {
    ++cnt.tracks;
    TriangulationStatus ts = TriangulationStatus::kOk;
    const MsckfTrackStatus st = LinearizeImpl(state, track, jacobians, &sys, &ts, &cnt);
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

MsckfTrackCollector::MsckfTrackCollector(int max_track_length)
    : max_track_length_(max_track_length) {
  if (max_track_length < 2) {
    throw InputError("MsckfTrackCollector: max_track_length must be >= 2 (got " +
                     std::to_string(max_track_length) + ")");
  }
}

std::vector<MsckfTrack> MsckfTrackCollector::AddFrame(
    int64_t t_cam_ns, const std::vector<FeatureObservation>& features) {
  std::set<int64_t> seen;
  for (const FeatureObservation& o : features) {
    MsckfTrack& tr = tracks_[o.feature_id];
    tr.feature_id = o.feature_id;
    tr.observations.push_back({t_cam_ns, o.uv_px});
    seen.insert(o.feature_id);
  }
  std::vector<MsckfTrack> ended;
  for (auto it = tracks_.begin(); it != tracks_.end();) {
    if (seen.count(it->first) == 0 ||
        static_cast<int>(it->second.observations.size()) >= max_track_length_) {
      ended.push_back(std::move(it->second));
      it = tracks_.erase(it);
    } else {
      ++it;
    }
  }
  return ended;
}

std::vector<MsckfTrack> MsckfTrackCollector::EndTracksWithAtLeast(int min_observations) {
  std::vector<MsckfTrack> ended;
  for (auto it = tracks_.begin(); it != tracks_.end();) {
    if (static_cast<int>(it->second.observations.size()) >= min_observations) {
      ended.push_back(std::move(it->second));
      it = tracks_.erase(it);
    } else {
      ++it;
    }
  }
  return ended;
}

void MsckfTrackCollector::RemoveFrame(int64_t t_cam_ns) {
  for (auto it = tracks_.begin(); it != tracks_.end();) {
    auto& obs = it->second.observations;
    obs.erase(std::remove_if(obs.begin(), obs.end(),
                             [&](const MsckfObservation& o) { return o.t_cam_ns == t_cam_ns; }),
              obs.end());
    it = obs.empty() ? tracks_.erase(it) : std::next(it);
  }
}

}  // namespace tdvio

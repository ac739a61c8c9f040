#include "update/slam_updater.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "tdvio/core/error.h"
#include "state/state_helper.h"
#include "update/chi2.h"
#include "update/measurement_compression.h"
#include "update/msckf_linearization.h"
#include "update/nullspace.h"
#include "update/slam_measurement.h"

namespace tdvio {

namespace {

// Rows over their own variables, to be stacked over the union of all blocks' variables.
struct RowBlock {
  std::vector<Variable*> vars;
  Eigen::MatrixXd H;
  Eigen::VectorXd r;
};

// Stacks the blocks over the union of their variables (ordered by covariance index).
void StackBlocks(const std::vector<RowBlock>& blocks, std::vector<Variable*>* vars,
                 Eigen::MatrixXd* H, Eigen::VectorXd* r) {
  std::map<int, Variable*> by_id;
  int rows = 0;
  for (const RowBlock& b : blocks) {
    for (Variable* v : b.vars) by_id.emplace(v->id(), v);
    rows += static_cast<int>(b.r.size());
  }
  std::map<const Variable*, int> col;
  int cols = 0;
  vars->clear();
  for (const auto& [id, v] : by_id) {
    col[v] = cols;
    cols += v->size();
    vars->push_back(v);
  }
  H->setZero(rows, cols);
  r->resize(rows);
  int row = 0;
  for (const RowBlock& b : blocks) {
    const int n = static_cast<int>(b.r.size());
    int c = 0;
    for (Variable* v : b.vars) {
      H->block(row, col.at(v), n, v->size()) = b.H.middleCols(c, v->size());
      c += v->size();
    }
    r->segment(row, n) = b.r;
    row += n;
  }
}

// Stacks the blocks, QR-compresses them (when they have more rows than columns) and applies
// one EKF update with R = sigma2 I. Returns its UpdateInfo; rows before / after the
// compression in *rows_before / *rows_after.
UpdateInfo UpdateWithBlocks(State* state, const std::vector<RowBlock>& blocks, double sigma2,
                            bool check_pd, int64_t* rows_before, int64_t* rows_after) {
  std::vector<Variable*> vars;
  Eigen::MatrixXd H;
  Eigen::VectorXd r;
  StackBlocks(blocks, &vars, &H, &r);
  *rows_before = r.size();
  CompressMeasurementInPlace(&H, &r);
  *rows_after = r.size();
  const Eigen::MatrixXd R = sigma2 * Eigen::MatrixXd::Identity(r.size(), r.size());
  return StateHelper::EkfUpdate(state, vars, H, r, R, check_pd);
}

// r^T (H P H^T + sigma2 I)^-1 r over the block's variables.
double Mahalanobis(const State& state, const RowBlock& b, double sigma2) {
  std::vector<const Variable*> cv(b.vars.begin(), b.vars.end());
  const Eigen::MatrixXd P = state.Covariance(cv);
  Eigen::MatrixXd S = b.H * P * b.H.transpose();
  S.diagonal().array() += sigma2;
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(S);
  return b.r.dot(ldlt.solve(b.r));
}

}  // namespace

SlamUpdater::SlamUpdater(const MsckfOptions& options, const CameraIntrinsics& intrinsics)
    : options_(options), camera_(intrinsics) {
  const std::string why = options_.validate();
  if (!why.empty()) throw InputError("SlamUpdater: invalid options: " + why);
  gate_2dof_ = ChiSquareQuantile(options_.gating_probability, 2);
}

bool SlamUpdater::Linearize(const State& state, const LandmarkVariable& landmark,
                            const Eigen::Vector2d& uv_px, const Eigen::Vector3d& w_I_rad_s,
                            std::vector<Variable*>* vars,
                            Eigen::Matrix<double, 2, Eigen::Dynamic>* H, Eigen::Vector2d* r) const {
  const ImuState& imu = state.imu();
  const Extrinsics& ex = state.extrinsics();
  const bool fej = options_.jacobians == MsckfJacobians::kFej;
  const ImuStateValue& x_lin = fej ? imu.fej() : imu.value();
  const Eigen::Vector3d& p_f_lin = fej ? landmark.p_G_f_fej() : landmark.p_G_f();
  Eigen::Vector2d uv_hat;
  SlamObservationJacobians J;
  if (!PredictLandmarkPixel(camera_, imu.value(), x_lin, w_I_rad_s, ex.R_C_I(), ex.p_C_I(),
                            landmark.p_G_f(), p_f_lin, &uv_hat, &J,
                            options_.triangulation.min_depth_m)) {
    return false;
  }
  *r = uv_px - uv_hat;
  const bool with_ex = ex.estimated();
  const bool with_td = state.td().estimated();
  Eigen::MatrixXd H_x(2, with_ex ? 12 : 6);
  H_x.leftCols<6>() = J.d_uv_d_imu_pose;
  if (with_ex) H_x.rightCols<6>() = J.d_uv_d_extrinsics;
  Eigen::MatrixXd H_f = J.d_uv_d_p_G_f;
  if (options_.jacobians == MsckfJacobians::kOc) {
    // The IMU pose is the one "clone"; its gauge rows at the IMU's first estimate, the
    // landmark's at its own (docs/math/slam.md, "Consistency").
    ApplyObservabilityConstraint({imu.fej().p_G_I}, with_ex, landmark.p_G_f_fej(), &H_x, &H_f);
  }
  // The variables (all const in `state`; the update needs them mutable).
  State& s = const_cast<State&>(state);
  vars->clear();
  vars->push_back(&s.imu());
  if (with_ex) vars->push_back(&s.extrinsics());
  if (with_td) vars->push_back(&s.td());
  vars->push_back(s.landmark(landmark.feature_id()));
  const int cols = ImuState::kSize + (with_ex ? 6 : 0) + (with_td ? 1 : 0) + 3;
  H->setZero(2, cols);
  H->leftCols<6>() = H_x.leftCols<6>();  // [dθ_G, dp_G_I]; velocity and biases 0
  int c = ImuState::kSize;
  if (with_ex) {
    H->middleCols<6>(c) = H_x.rightCols<6>();
    c += 6;
  }
  if (with_td) H->col(c++) = J.d_uv_d_td;  // eq. 26
  H->rightCols<3>() = H_f;
  return true;
}

SlamUpdateResult SlamUpdater::Update(State* state, const std::vector<SlamObservation>& observations,
                                     const Eigen::Vector3d& w_I_rad_s) const {
  SlamUpdateResult out;
  const double sigma2 = options_.pixel_sigma_px * options_.pixel_sigma_px;
  std::vector<RowBlock> blocks;
  blocks.reserve(observations.size());
  for (const SlamObservation& o : observations) {
    const LandmarkVariable* lm = state->landmark(o.feature_id);
    if (lm == nullptr) continue;
    if (!o.uv_px.allFinite()) {
      ++out.observations.non_finite;
      continue;
    }
    RowBlock b;
    Eigen::Matrix<double, 2, Eigen::Dynamic> H;
    Eigen::Vector2d r;
    if (!Linearize(*state, *lm, o.uv_px, w_I_rad_s, &b.vars, &H, &r)) {
      ++out.observations.behind_camera;
      continue;
    }
    b.H = H;
    b.r.resize(2);
    b.r << r(0), r(1);
    if (options_.enable_gating) {
      const double gamma = Mahalanobis(*state, b, sigma2);
      if (!(gamma <= gate_2dof_)) {
        ++out.observations.gated;
        continue;
      }
      out.observations.nis_used += gamma;
      out.observations.nis_dof += 2;
    }
    ++out.observations.used;
    blocks.push_back(std::move(b));
  }
  if (blocks.empty()) return out;
  int64_t before = 0, after = 0;
  const UpdateInfo info =
      UpdateWithBlocks(state, blocks, sigma2, options_.check_covariance_pd, &before, &after);
  out.updated = true;
  out.rows = info.rows;
  return out;
}

std::vector<LandmarkInitStatus> SlamUpdater::Initialize(State* state,
                                                        const std::vector<MsckfTrack>& tracks,
                                                        MsckfCounters* counts,
                                                        double max_relative_sigma) const {
  const double sigma2 = options_.pixel_sigma_px * options_.pixel_sigma_px;
  std::vector<LandmarkInitStatus> status;
  status.reserve(tracks.size());
  std::vector<RowBlock> blocks;
  MsckfFeatureSystem sys;
  for (const MsckfTrack& track : tracks) {
    TriangulationStatus ts = TriangulationStatus::kOk;
    MsckfCounters local;
    const MsckfTrackStatus st =
        LinearizeTrack(*state, track, camera_, options_, options_.jacobians, &sys, &ts, &local);
    if (st == MsckfTrackStatus::kUsed && sys.r.size() > 3) {
      // Conditioning (docs/math/slam.md, "Parametrisation"): the landmark's sigma from the
      // pixel noise alone, against its distance to the newest clone's camera. Q^T of H_f's
      // QR first: 3 feature rows (the landmark), the rest its left null space.
      FeatureQrInPlace(&sys.H_f, &sys.H_x, &sys.r);
      const Eigen::Matrix3d Rinv = sys.H_f.topLeftCorner<3, 3>().triangularView<Eigen::Upper>().solve(
          Eigen::Matrix3d::Identity());
      const Eigen::Matrix3d C = sigma2 * Rinv * Rinv.transpose();
      const double sigma_max = std::sqrt(std::max(0.0, Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(
                                                           C, Eigen::EigenvaluesOnly)
                                                           .eigenvalues()
                                                           .maxCoeff()));
      Eigen::Matrix3d R_C_G;
      Eigen::Vector3d p_G_C;
      CameraOfClone(*state, sys.clone_keys.back(), &R_C_G, &p_G_C);  // LinearizeTrack used it
      const double distance = (sys.p_G_f - p_G_C).norm();
      if (!(sigma_max <= max_relative_sigma * distance)) {
        status.push_back(LandmarkInitStatus::kPoorlyConditioned);
        continue;
      }
    }
    if (st != MsckfTrackStatus::kUsed || sys.r.size() <= 3) {
      status.push_back(LandmarkInitStatus::kLinearizationFailed);  // not counted: see header
      continue;
    }
    if (counts) {
      ++counts->tracks;
      counts->observations_without_clone += local.observations_without_clone;
      counts->observations_duplicate += local.observations_duplicate;
    }
    const int n2 = static_cast<int>(sys.r.size()) - 3;
    RowBlock b;
    for (int64_t t : sys.clone_keys) b.vars.push_back(state->clone(t));
    if (sys.with_extrinsics) b.vars.push_back(&state->extrinsics());
    b.H = sys.H_x.bottomRows(n2);
    b.r = sys.r.tail(n2);
    if (options_.enable_gating) {
      const double gamma = Mahalanobis(*state, b, sigma2);
      if (!(gamma <= ChiSquareQuantile(options_.gating_probability, n2))) {
        if (counts) ++counts->gated;
        status.push_back(LandmarkInitStatus::kGated);
        continue;
      }
      if (counts) {
        counts->nis_used += gamma;
        counts->nis_dof += n2;
      }
    }
    try {
      StateHelper::InitializeLandmark(state, track.feature_id, sys.p_G_f, b.vars,
                                      sys.H_x.topRows(3), sys.H_f.topLeftCorner<3, 3>(),
                                      sys.r.head<3>(), sigma2);
    } catch (const FilterError&) {
      status.push_back(LandmarkInitStatus::kRejected);
      continue;
    }
    if (counts) {
      ++counts->tracks_used;
      counts->observations_used += static_cast<int64_t>(sys.clone_keys.size());
    }
    status.push_back(LandmarkInitStatus::kInitialized);
    blocks.push_back(std::move(b));
  }
  if (blocks.empty()) return status;
  int64_t before = 0, after = 0;
  UpdateWithBlocks(state, blocks, sigma2, options_.check_covariance_pd, &before, &after);
  if (counts) {
    counts->rows_before_compression += before;
    counts->rows_after_compression += after;
    ++counts->updates;
  }
  return status;
}

}  // namespace tdvio

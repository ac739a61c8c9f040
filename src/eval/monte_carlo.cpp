#include "eval/monte_carlo.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <map>
#include <sstream>

#include "tdvio/core/constants.h"
#include "tdvio/core/error.h"
#include "tdvio/core/time.h"
#include "tdvio/eval/estimation_error.h"
#include "tdvio/filter/estimator.h"
#include "tdvio/io/dataset.h"
#include "core/parallel_for.h"
#include "eval/divergence_tracker.h"
#include "io/json_writer.h"
#include "math/so3.h"
#include "pipeline/replay.h"
#include "sim/random.h"
#include "sim/scenarios.h"
#include "sim/simulator.h"

namespace tdvio {

namespace {

// Our own stream of the simulator's seeded generator for the initial-guess perturbations.
constexpr auto kPerturbationStream = static_cast<sim::RngStream>(100);

double NeesOf(const Eigen::VectorXd& e, const Eigen::MatrixXd& P) {
  Eigen::LDLT<Eigen::MatrixXd> ldlt(P);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) return std::nan("");
  return e.dot(ldlt.solve(e));
}

// One block's NEES: its error against its marginal covariance (nan when not positive).
double BlockNees(const Eigen::VectorXd& e, const Eigen::MatrixXd& P, int start, int dim) {
  return NeesOf(e.segment(start, dim), P.block(start, start, dim, dim));
}

// The per-block NEES of one sample (kNeesBlocks entries, see NeesBlockName).
std::array<double, kNeesBlocks> BlockNeesOf(const EstimationError& err) {
  std::array<double, kNeesBlocks> b{};
  b[0] = BlockNees(err.imu, err.P_imu, 0, 2);
  b[1] = BlockNees(err.imu, err.P_imu, 2, 1);
  for (int k = 0; k < 4; ++k) b[2 + k] = BlockNees(err.imu, err.P_imu, 3 + 3 * k, 3);
  if (err.extrinsics_estimated) {
    b[6] = BlockNees(err.extrinsics, err.P_extrinsics, 0, 3);
    b[7] = BlockNees(err.extrinsics, err.P_extrinsics, 3, 3);
  }
  return b;
}

// NEES (1 dof) of one extrinsic error component along an axis of the IMU frame: k = 0..2
// the rotation error dφ_C (a C-frame vector) about IMU x, y, z, k = 3..5 the translation
// error dp_C_I along them (its marginal variance in that direction).
double ExtrinsicAxisNees(const EstimationError& err, const Eigen::Quaterniond& q_C_I, int k) {
  const Eigen::Vector3d a_C = q_C_I.normalized() * Eigen::Vector3d::Unit(k % 3);  // axis in C
  const int start = k < 3 ? 0 : 3;
  const double e = a_C.dot(err.extrinsics.segment<3>(start));
  const double var = a_C.dot(err.P_extrinsics.block<3, 3>(start, start) * a_C);
  return var > 0.0 ? e * e / var : std::nan("");
}

// NEES of the IMU state's observable part in VIO: tilt (about G x, y), velocity, biases.
double ObservableImuNees(const EstimationError& err) {
  const std::array<int, 11> idx{0, 1, 6, 7, 8, 9, 10, 11, 12, 13, 14};
  return NeesOf(err.imu(idx), err.P_imu(idx, idx));
}

size_t FrameIndex(const std::vector<CameraFrame>& frames, int64_t t_cam_ns) {
  auto it = std::lower_bound(frames.begin(), frames.end(), t_cam_ns,
                             [](const CameraFrame& f, int64_t t) { return f.t_ns < t; });
  return static_cast<size_t>(it - frames.begin());
}

}  // namespace

std::string MonteCarloOptions::validate() const {
  if (trials < 1) return "trials must be >= 1";
  if (first_trial < 0) return "first_trial must be >= 0";
  if (threads < 1) return "threads must be >= 1";
  if (!(td_sigma_s >= 0) || !(extrinsic_rotation_sigma_rad >= 0) ||
      !(extrinsic_translation_sigma_m >= 0)) {
    return "perturbation sigmas must be >= 0";
  }
  if (!(std::abs(initial_td_s) <= 1.0)) return "initial_td_s must be within 1 s";
  if (!(diverged_nees_per_dof > 0) || !(diverged_td_sigmas > 0) || !(diverged_hold_s >= 0)) {
    return "diverged_nees_per_dof and diverged_td_sigmas must be > 0, diverged_hold_s >= 0";
  }
  std::string why = sim.validate();
  if (!why.empty()) return "simulation: " + why;
  why = estimator.validate();
  if (!why.empty()) return "estimator: " + why;
  return "";
}

MonteCarloOptions MonteCarloDefaults(const std::string& scenario) {
  MonteCarloOptions o;
  o.scenario = scenario;
  o.sim = sim::ScenarioConfig(scenario);  // throws for an unknown name
  o.estimator.init.mode = InitMode::kGroundTruth;
  // The protocols start from a realistic initial error: that of an initialiser (the init
  // sigmas), drawn around the truth (perturb_initial_state), not the ground truth's own.
  // Kelly & Sukhatme's board scenarios start in motion 0.9 m from the board: there an
  // initialiser has the board's PnP poses, whose difference gives the velocity to cm/s, so
  // their start errors are the ground-truth init's own (not a static initialiser's 0.5 m/s,
  // which is 0.5 m of dead reckoning before the first window's update, at 0.9 m).
  const bool board_start = scenario.rfind("ks-board", 0) == 0;
  InitOptions& in = o.estimator.init;
  if (!board_start) {
    in.groundtruth_sigma_attitude_rad = in.sigma_roll_pitch_rad;
    in.groundtruth_sigma_position_m = in.sigma_position_m;
    in.groundtruth_sigma_velocity_mps = in.sigma_velocity_mps;
    in.groundtruth_sigma_gyro_bias_rad_s = in.sigma_gyro_bias_rad_s;
    in.groundtruth_sigma_accel_bias_mps2 = in.sigma_accel_bias_mps2;
  }
  if (scenario == "lm-drift") {
    // sec. 7.2.4: td follows its own (linear) model; the filter models it as a random walk.
    o.td_sigma_s = 0.0;
    o.estimator.propagation.td_model = TdModel::kRandomWalk;
    // Swept over {1e-3, 3e-3, 1e-2} s/sqrt(s) on seed 1 (docs/RESULTS.md): 1e-3 lags the
    // 1 ms/s drift (td NEES 2.8), 1e-2 follows it with more noise; 3e-3 in between.
    o.estimator.propagation.td_random_walk_sigma = 3e-3;
    o.estimator.prior.td_sigma_s = 0.050;
  } else if (scenario == "qs-vio") {
    o.fixed_td = true;
    o.fixed_td_s = 0.015;
    o.estimator.mode = FilterMode::kMsckf;
    o.extrinsic_rotation_sigma_rad = 1.0 * kDegToRad;
    o.extrinsic_translation_sigma_m = 0.02;
    o.estimator.prior.td_sigma_s = 0.050;
  } else {
    o.estimator.prior.td_sigma_s = o.td_sigma_s;
  }
  return o;
}

MonteCarloTrialSetup SetUpMonteCarloTrial(const MonteCarloOptions& options, int index) {
  MonteCarloTrialSetup setup;
  const uint64_t trial_seed = sim::SplitMix64(options.seed * 0x9E3779B97F4A7C15ULL + index);
  setup.rng = sim::SimRng(trial_seed, kPerturbationStream);
  sim::SimRng& rng = setup.rng;

  setup.sim = options.sim;
  sim::SimulationConfig& cfg = setup.sim;
  if (cfg.time_offset.model == sim::TimeOffsetConfig::Model::kConstant) {
    cfg.time_offset.td0_s =
        options.fixed_td ? options.fixed_td_s : options.td_mean_s + options.td_sigma_s * rng.Normal();
  }
  try {
    setup.run = sim::Simulate(cfg, trial_seed);
  } catch (const std::exception& e) {
    setup.failure = std::string("simulation failed: ") + e.what();
    return setup;
  }
  const Dataset& ds = setup.run.dataset;
  if (ds.frames.empty() || ds.groundtruth.empty()) {
    setup.failure = "simulation produced no frames or no ground truth";
    return setup;
  }

  // The initial guess: truth perturbed; the priors match the perturbation.
  CameraImuCalibration& guess = setup.guess;
  guess = setup.run.truth.calib;
  // Drawn also when not applied, so that the trial's later draws stay the same.
  const double scale = options.perturb_extrinsics ? 1.0 : 0.0;
  const Eigen::Vector3d dphi = scale * options.extrinsic_rotation_sigma_rad * rng.Normal3();
  const Eigen::Vector3d dp = scale * options.extrinsic_translation_sigma_m * rng.Normal3();
  guess.q_C_I = (so3::ExpQuat(dphi) * setup.run.truth.calib.q_C_I).normalized();
  guess.p_C_I = setup.run.truth.calib.p_C_I + dp;
  guess.td_s = options.initial_td_s;
  return setup;
}

TrialResult RunMonteCarloTrial(const MonteCarloOptions& options, int index) {
  TrialResult out;
  out.index = index;
  const auto start = std::chrono::steady_clock::now();
  MonteCarloTrialSetup setup = SetUpMonteCarloTrial(options, index);
  if (!setup.failure.empty()) {
    out.failure = setup.failure;
    return out;
  }
  sim::SimRng& rng = setup.rng;
  const sim::SimulationConfig& cfg = setup.sim;
  const sim::SimulatedRun& run = setup.run;
  const Dataset& ds = run.dataset;
  CameraImuCalibration guess = setup.guess;

  EstimatorOptions eo = options.estimator;
  eo.update.pixel_sigma_px = std::max(cfg.camera.pixel_noise_px, 1e-3);
  if (options.extrinsic_rotation_sigma_rad > 0) {
    eo.prior.extrinsic_rotation_sigma_rad = options.extrinsic_rotation_sigma_rad;
  }
  if (options.extrinsic_translation_sigma_m > 0) {
    eo.prior.extrinsic_translation_sigma_m = options.extrinsic_translation_sigma_m;
  }
  if (cfg.camera.timestamp_jitter_s > 0) eo.update.timestamp_jitter_sigma_s = cfg.camera.timestamp_jitter_s;
  eo.init.mode = InitMode::kGroundTruth;
  if (options.bootstrap_tdicp) {
    TdIcpBootstrapOptions bo = options.bootstrap;
    SetBootstrapSourceFor(eo, &bo);
    bo.calibration.board.pixel_sigma_px = eo.update.pixel_sigma_px;  // the simulated noise
    TdIcpBootstrap b;
    try {
      b = BootstrapTdIcp(ds, guess, run.truth.noise.gyro_noise_density, bo);
      ApplyTdIcpBootstrap(b, &guess, &eo);
    } catch (const InputError& e) {
      out.failure = std::string("TD-ICP bootstrap: ") + e.what();
      return out;
    }
    out.bootstrapped = b.ok;
    if (b.ok) {
      out.bootstrap_td_error_s = b.seeded.td_s - run.truth.calib.td_s;
      out.bootstrap_rotation_error_deg =
          so3::LogQuat(run.truth.calib.q_C_I.conjugate() * b.seeded.q_C_I).norm() * kRadToDeg;
    }
  }

  // Board layouts: the filter's world frame is gravity-aligned with its origin at the board's
  // (Estimator::SetMapLandmarks, kBoard: board origin = G origin), so the truth is taken in
  // that frame: the simulator's G moved to the board's origin (the same axes; R_G_B is the
  // board's rotation).
  const bool board = run.truth.landmark_frame == "board";
  std::vector<GroundTruthSample> truth = ds.groundtruth;
  if (board) {
    for (GroundTruthSample& g : truth) g.p_G_I -= run.truth.T_G_B.translation();
  }

  try {
    Estimator est(eo, guess, run.truth.noise);
    if (eo.mode == FilterMode::kMap) {
      est.SetMapLandmarks(ds.landmarks, board ? LandmarkFrame::kBoard : LandmarkFrame::kWorld);
    }
    GroundTruthSample gt0;
    if (!InterpolateGroundTruth(truth, ds.frames.front().t_ns + SecondsToNs(guess.td_s), &gt0)) {
      gt0 = truth.front();
    }
    if (options.perturb_initial_state) {
      // Drawn from the prior the estimator claims for this ground-truth init.
      const Eigen::Matrix<double, 15, 1> sig =
          eo.init.PriorSigmas(true, gt0.has_velocity, gt0.has_biases);
      // Drawn z, y, x: the order of the earlier code's draws, so the trials stay the same.
      const double n2 = rng.Normal(), n1 = rng.Normal(), n0 = rng.Normal();
      const Eigen::Vector3d dtheta_G(sig(0) * n0, sig(1) * n1, sig(2) * n2);
      gt0.q_G_I = (so3::ExpQuat(dtheta_G) * gt0.q_G_I).normalized();
      gt0.p_G_I += sig.segment<3>(3).cwiseProduct(rng.Normal3());
      if (gt0.has_velocity) gt0.v_G_I += sig.segment<3>(6).cwiseProduct(rng.Normal3());
      if (gt0.has_biases) {
        gt0.bg_rad_s += sig.segment<3>(9).cwiseProduct(rng.Normal3());
        gt0.ba_mps2 += sig.segment<3>(12).cwiseProduct(rng.Normal3());
      }
    }
    est.SetGroundTruthInit(gt0, run.truth.T_G_B.linear());

    const int64_t t_mid_ns =
        ds.frames.front().t_ns + (ds.frames.back().t_ns - ds.frames.front().t_ns) / 2;
    std::ofstream trace;
    if (!options.trace_dir.empty()) {
      const std::string path = options.trace_dir + "/trial_" + std::to_string(index) + ".csv";
      trace.open(path);
      if (!trace) throw InputError(path + ": cannot open for writing");
      trace << "t_s,status,td_ms,td_sigma_ms,td_true_ms,p_err_m,q_err_deg,nees_imu,used,gated,"
               "tracks,tracks_used,tracks_gated,triangulation_failed,triangulation_behind,"
               "triangulation_large_error,linearisations,nis_per_dof,nees_extrinsics,nees_q_C_I,"
               "nees_p_C_I,nees_theta_xy,nees_theta_z,nees_p_G_I,nees_v_G_I,nees_bg,nees_ba,"
               "nees_phi_C_Ix,nees_phi_C_Iy,nees_phi_C_Iz,nees_p_C_I_Ix,nees_p_C_I_Iy,"
               "nees_p_C_I_Iz\n";
    }
    // True landmark positions (G), for the SLAM landmarks' errors.
    std::map<int64_t, Eigen::Vector3d> true_landmarks;
    if (eo.mode == FilterMode::kSlam && !board) {
      for (const Landmark& l : ds.landmarks) true_landmarks.emplace(l.id, l.p_m);
    }
    DivergenceTracker divergence(options.diverged_hold_s);
    const bool vio = eo.mode != FilterMode::kMap;
    int losses_seen = 0;
    const int64_t t_first_ns = ds.frames.front().t_ns;
    auto take_losses = [&](const Estimator& e) {
      // A loss shows at the next frame evaluated (the estimator is re-initialised by then).
      if (e.health().losses == losses_seen) return;
      losses_seen = e.health().losses;
      divergence.AddLoss(DtSeconds(e.health().lost_t_ns, t_first_ns));
    };
    ReplayOptions ro;
    ro.on_processed = [&](const FrameResult& fr, const Estimator& e) {
      take_losses(e);
      const EstimateSnapshot s = e.estimate();
      const size_t k = FrameIndex(ds.frames, fr.t_cam_ns);
      if (k >= run.truth.frame_td_s.size()) return;
      CameraImuCalibration truth_calib = run.truth.calib;
      truth_calib.td_s = run.truth.frame_td_s[k];
      GroundTruthSample gt;
      if (!InterpolateGroundTruth(truth, s.t_ns, &gt)) return;
      const EstimationError err = ErrorAgainst(s, gt, truth_calib);
      const double nees_imu = NeesOf(err.imu, err.P_imu);
      // nan (covariance not positive definite) counts as beyond.
      const bool td_beyond = err.td_estimated && !(err.td_s * err.td_s <= options.diverged_td_sigmas *
                                                   options.diverged_td_sigmas * err.P_td);
      const double nk = options.diverged_nees_per_dof;
      const bool ext_beyond = err.extrinsics_estimated &&
                              !(NeesOf(err.extrinsics, err.P_extrinsics) <= 6 * nk);
      bool imu_beyond;
      if (vio) {
        const double nees_observable = ObservableImuNees(err);
        imu_beyond = !(nees_observable <= 11 * nk);
      } else {
        imu_beyond = !(nees_imu <= 15 * nk);
      }
      divergence.AddFrame(DtSeconds(s.t_ns, t_first_ns), imu_beyond || ext_beyond || td_beyond);
      out.true_td_s = truth_calib.td_s;
      out.final_td_error_s = -err.td_s;  // err = truth - estimate
      out.final_td_sigma_s = std::sqrt(std::max(err.P_td, 0.0));
      if (trace.is_open()) {
        trace << DtSeconds(fr.t_cam_ns, ds.frames.front().t_ns) << ","
              << FrameStatusName(fr.status) << "," << 1e3 * s.td_s << ","
              << 1e3 * s.sigma_td_s() << "," << 1e3 * truth_calib.td_s << ","
              << err.imu.segment<3>(3).norm() << ","
              << kRadToDeg * err.imu.head<3>().norm() << "," << nees_imu
              << "," << fr.observations.used << "," << fr.observations.gated << ","
              << fr.msckf.tracks << "," << fr.msckf.tracks_used << "," << fr.msckf.gated << ","
              << fr.msckf.triangulation_failed << ","
              << fr.msckf.triangulation[static_cast<int>(TriangulationStatus::kBehindCamera)] << ","
              << fr.msckf.triangulation[static_cast<int>(TriangulationStatus::kLargeReprojectionError)]
              << "," << fr.linearisations << ","
              << (fr.observations.nis_used + fr.msckf.nis_used) /
                     static_cast<double>(std::max<int64_t>(1, fr.observations.nis_dof + fr.msckf.nis_dof));
        if (err.extrinsics_estimated) {
          trace << "," << NeesOf(err.extrinsics, err.P_extrinsics) << ","
                << BlockNees(err.extrinsics, err.P_extrinsics, 0, 3) << ","
                << BlockNees(err.extrinsics, err.P_extrinsics, 3, 3);
        } else {
          trace << ",,,";
        }
        const std::array<double, kNeesBlocks> blocks = BlockNeesOf(err);
        for (int b = 0; b < 6; ++b) trace << "," << blocks[b];  // the IMU state's blocks
        // The extrinsics' NEES per axis of the IMU frame (1 dof each; a weakly observable
        // axis, e.g. along the rotation axis of a planar motion, shows here).
        for (int b = 0; b < 6; ++b) {
          trace << ",";
          if (err.extrinsics_estimated) trace << ExtrinsicAxisNees(err, truth_calib.q_C_I, b);
        }
        trace << "\n";
      }
      if (fr.t_cam_ns < t_mid_ns) return;
      ++out.samples;
      out.sq_td_s2 += err.td_s * err.td_s;
      out.sq_q_rad2 += err.imu.segment<3>(0).squaredNorm();
      out.sq_p_m2 += err.imu.segment<3>(3).squaredNorm();
      out.sq_v_mps2 += err.imu.segment<3>(6).squaredNorm();
      out.sq_qci_rad2 += err.extrinsics.head<3>().squaredNorm();
      out.sq_pci_m2 += err.extrinsics.tail<3>().squaredNorm();
      out.nees_imu += nees_imu;
      if (err.extrinsics_estimated) out.nees_ext += NeesOf(err.extrinsics, err.P_extrinsics);
      if (err.td_estimated) out.nees_td += err.td_s * err.td_s / err.P_td;
      const std::array<double, kNeesBlocks> b = BlockNeesOf(err);
      for (int k = 0; k < kNeesBlocks; ++k) out.nees_block[k] += b[k];
      if (!true_landmarks.empty()) {
        for (const LandmarkEstimate& l : e.landmarks()) {
          auto it = true_landmarks.find(l.feature_id);
          if (it == true_landmarks.end()) continue;
          const Eigen::Vector3d dp = it->second - l.p_G_f;
          const double nees = NeesOf(dp, l.P);
          if (!std::isfinite(nees)) continue;
          ++out.landmark_samples;
          out.sq_pf_m2 += dp.squaredNorm();
          out.nees_landmarks += nees;
        }
      }
    };
    const ReplayResult rr = RunReplay(ds, &est, ro);
    take_losses(est);
    divergence.Finish();
    out.truth_diverged = divergence.diverged();
    out.truth_diverged_s = divergence.onset_s();
    out.false_alarm = divergence.first_loss_false_alarm();
    out.frames_used = static_cast<int>(rr.counters.frames_used);
    out.observations_rejected = rr.counters.observations.rejected();
    const FilterHealth& h = est.health();
    out.losses = h.losses;
    out.recoveries = h.recoveries;
    out.lost_at_end = h.lost;
    if (h.losses > 0) {
      out.first_lost_s = DtSeconds(h.first_lost_t_ns, t_first_ns);
      out.lost_reason = h.reason;
    }
    out.detection_delay_s = divergence.detection_delay_s();
    if (rr.stopped) {
      out.outcome = TrialOutcome::kFailed;
      out.failure = "estimator stopped: " + rr.stop_reason;
    } else if (divergence.silent()) {
      out.outcome = TrialOutcome::kSilentDiverged;
      std::ostringstream os;
      os << "diverged at " << std::fixed << std::setprecision(2) << out.truth_diverged_s
         << " s (NEES above " << options.diverged_nees_per_dof << " x dof or td error beyond "
         << options.diverged_td_sigmas << " sigma) without a loss reported";
      out.failure = os.str();
    } else if (h.losses > 0) {
      out.outcome = TrialOutcome::kLost;
      std::ostringstream os;
      os << "lost track at " << std::fixed << std::setprecision(2) << out.first_lost_s
         << " s (" << h.reason << ")"
         << (h.lost ? ", not recovered" : ", recovered " + std::to_string(h.recoveries) + "x")
         << (out.false_alarm ? "; the truth says it had not diverged (false alarm)" : "");
      out.failure = os.str();
    } else if (out.samples == 0) {
      out.outcome = TrialOutcome::kFailed;
      out.failure = "no processed frame in the second half";
    } else {
      out.outcome = TrialOutcome::kOk;
      out.ok = true;
    }
  } catch (const std::exception& e) {
    out.failure = e.what();
  }
  out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

const char* TrialOutcomeName(TrialOutcome outcome) {
  switch (outcome) {
    case TrialOutcome::kOk: return "ok";
    case TrialOutcome::kLost: return "lost";
    case TrialOutcome::kSilentDiverged: return "silent_diverged";
    case TrialOutcome::kFailed: return "failed";
  }
  return "";
}

const char* NeesBlockName(int block) {
  static constexpr const char* kNames[kNeesBlocks] = {"theta_xy", "theta_z", "p_G_I", "v_G_I",
                                                      "bg",       "ba",      "q_C_I", "p_C_I"};
  return block >= 0 && block < kNeesBlocks ? kNames[block] : "";
}

int NeesBlockDim(int block) { return block == 0 ? 2 : block == 1 ? 1 : 3; }

MonteCarloSummary RunMonteCarlo(const MonteCarloOptions& options) {
  MonteCarloSummary sum;
  sum.options = options;
  const auto start = std::chrono::steady_clock::now();
  sum.trials.resize(options.trials);
  ParallelFor(options.trials, options.threads,
              [&](int i) { sum.trials[i] = RunMonteCarloTrial(options, options.first_trial + i); });
  double n = 0, td = 0, p = 0, q = 0, v = 0, pci = 0, qci = 0, ni = 0, ne = 0, nt = 0, ftd = 0;
  double nf = 0, pf = 0, nnf = 0;
  std::vector<double> delays;
  for (const TrialResult& t : sum.trials) {
    switch (t.outcome) {
      case TrialOutcome::kLost: ++sum.trials_lost; break;
      case TrialOutcome::kSilentDiverged: ++sum.trials_silent; break;
      case TrialOutcome::kFailed: ++sum.trials_failed; break;
      case TrialOutcome::kOk: break;
    }
    if (t.outcome == TrialOutcome::kLost && !t.lost_at_end) ++sum.trials_recovered;
    if (t.false_alarm) ++sum.false_alarms;
    if (std::isfinite(t.detection_delay_s)) delays.push_back(t.detection_delay_s);
    if (!t.ok) continue;
    ++sum.trials_ok;
    n += t.samples;
    td += t.sq_td_s2; p += t.sq_p_m2; q += t.sq_q_rad2; v += t.sq_v_mps2;
    pci += t.sq_pci_m2; qci += t.sq_qci_rad2;
    ni += t.nees_imu; ne += t.nees_ext; nt += t.nees_td;
    ftd += t.final_td_error_s * t.final_td_error_s;
    for (int k = 0; k < kNeesBlocks; ++k) sum.nees_block[k] += t.nees_block[k];
    nf += static_cast<double>(t.landmark_samples);
    pf += t.sq_pf_m2;
    nnf += t.nees_landmarks;
  }
  if (nf > 0) {
    sum.rmse_p_f_m = std::sqrt(pf / nf);
    sum.nees_landmarks = nnf / nf;
  }
  if (n > 0) {
    sum.rmse_td_ms = 1e3 * std::sqrt(td / n);
    sum.rmse_p_I_m = std::sqrt(p / n);
    sum.rmse_q_I_deg = kRadToDeg * std::sqrt(q / n);
    sum.rmse_v_I_mps = std::sqrt(v / n);
    sum.rmse_p_CI_m = std::sqrt(pci / n);
    sum.rmse_q_CI_deg = kRadToDeg * std::sqrt(qci / n);
    sum.nees_imu = ni / n;
    sum.nees_extrinsics = ne / n;
    sum.nees_td = nt / n;
    for (double& b : sum.nees_block) b /= n;
    sum.final_td_rmse_ms = 1e3 * std::sqrt(ftd / sum.trials_ok);
  }
  if (!delays.empty()) {
    std::sort(delays.begin(), delays.end());
    sum.detection_delay_median_s = delays[delays.size() / 2];
    sum.detection_delay_max_s = delays.back();
  }
  sum.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return sum;
}

namespace {

struct PaperRow {
  const char* source;
  double td_ms, p_m, q_deg, v_mps, pci_m, qci_deg, nees_imu, nees_ext, nees_td;
  double pf_m = std::nan(""), nees_lm = std::nan("");  ///< SLAM landmarks (Table 2)
};

// Li & Mourikis 2014: Table 1 (map-based) and the NEES values of sec. 7.2.1.
bool PaperReference(const MonteCarloOptions& o, PaperRow* row) {
  if (o.scenario == "lm-map") {
    *row = {"Li & Mourikis 2014, Table 1", 1.519, 0.096, 0.10, 0.021, 0.088, 0.036, 15.32, 6.6,
            0.99};
    return true;
  }
  if (o.scenario == "lm-room" && o.estimator.mode == FilterMode::kSlam) {
    // Table 2 (RMSE) and the NEES of sec. 7.2.2.
    *row = {"Li & Mourikis 2014, Table 2 and sec. 7.2.2", 0.1, 0.078, 0.26, 0.017, 0.01, 0.07,
            17.00, 6.66, 0.87, 0.094, 4.48};
    return true;
  }
  if (o.scenario == "qs-vio" && o.fixed_td) {
    const double td_ms = o.fixed_td_s * 1e3;
    const double nan = std::nan("");
    double vins = nan;
    if (std::abs(td_ms - 5) < 0.5) vins = 0.36;
    if (std::abs(td_ms - 15) < 0.5) vins = 0.61;
    if (std::abs(td_ms - 30) < 0.5) vins = 0.68;
    *row = {"VINS-Mono, Qin & Shen 2018 Table I", vins, nan, nan, nan, nan, nan, nan, nan, nan};
    return true;
  }
  return false;
}

std::string Cell(double v, int prec) {
  if (!std::isfinite(v)) return "-";
  std::ostringstream os;
  os << std::fixed << std::setprecision(prec) << v;
  return os.str();
}

}  // namespace

void PrintMonteCarloTable(const MonteCarloSummary& s, std::ostream& os) {
  PaperRow paper{};
  const bool has_paper = PaperReference(s.options, &paper);
  const double nan = std::nan("");
  struct Line { const char* name; double ours, ref; int prec; };
  const Line lines[] = {
      {"RMSE td [ms]", s.rmse_td_ms, has_paper ? paper.td_ms : nan, 3},
      {"RMSE p_G_I [m]", s.rmse_p_I_m, has_paper ? paper.p_m : nan, 3},
      {"RMSE q_G_I [deg]", s.rmse_q_I_deg, has_paper ? paper.q_deg : nan, 3},
      {"RMSE v_G_I [m/s]", s.rmse_v_I_mps, has_paper ? paper.v_mps : nan, 3},
      {"RMSE p_C_I [m]", s.rmse_p_CI_m, has_paper ? paper.pci_m : nan, 4},
      {"RMSE q_C_I [deg]", s.rmse_q_CI_deg, has_paper ? paper.qci_deg : nan, 4},
      {"NEES IMU (15)", s.nees_imu, has_paper ? paper.nees_imu : nan, 2},
      {"NEES T_C_I (6)", s.nees_extrinsics, has_paper ? paper.nees_ext : nan, 2},
      {"NEES td (1)", s.nees_td, has_paper ? paper.nees_td : nan, 2},
      {"RMSE p_G_f [m]", s.rmse_p_f_m, has_paper ? paper.pf_m : nan, 3},
      {"NEES landmark (3)", s.nees_landmarks, has_paper ? paper.nees_lm : nan, 2},
      {"final td RMSE [ms]", s.final_td_rmse_ms, nan, 4},
  };
  os << "Monte Carlo: scenario " << s.options.scenario << ", mode "
     << FilterModeName(s.options.estimator.mode) << ", " << s.trials_ok << "/"
     << s.options.trials << " trials ok, seed " << s.options.seed << ", " << std::fixed
     << std::setprecision(1) << s.wall_s << " s wall\n";
  os << "  outcomes: " << s.trials_ok << " ok, " << s.trials_lost << " lost (" << s.trials_recovered
     << " recovered), " << s.trials_silent << " diverged silently, " << s.trials_failed
     << " failed; false alarms " << s.false_alarms << "; detection delay median "
     << Cell(s.detection_delay_median_s, 2) << " s, max " << Cell(s.detection_delay_max_s, 2)
     << " s\n";
  os << "  averages over the ok trials and the second half of each trajectory\n";
  os << "  " << std::left << std::setw(22) << "quantity" << std::right << std::setw(12) << "tdvio"
     << std::setw(12) << "paper" << "\n";
  for (const Line& l : lines) {
    os << "  " << std::left << std::setw(22) << l.name << std::right << std::setw(12)
       << Cell(l.ours, l.prec) << std::setw(12) << Cell(l.ref, l.prec) << "\n";
  }
  os << "  NEES per block (dof):";
  for (int k = 0; k < kNeesBlocks; ++k) {
    os << " " << NeesBlockName(k) << " (" << NeesBlockDim(k) << ") " << Cell(s.nees_block[k], 2)
       << (k + 1 < kNeesBlocks ? "," : "\n");
  }
  if (has_paper) os << "  paper: " << paper.source << "\n";
  for (const TrialResult& t : s.trials) {
    if (!t.ok) os << "  trial " << t.index << " failed: " << t.failure << "\n";
  }
}

void WriteMonteCarloJson(const MonteCarloSummary& s, std::ostream& os) {
  JsonWriter w(&os);
  w.BeginObject();
  w.String("scenario", s.options.scenario);
  w.String("mode", FilterModeName(s.options.estimator.mode));
  w.Integer("trials", s.options.trials);
  w.Integer("trials_ok", s.trials_ok);
  w.Integer("trials_lost", s.trials_lost);
  w.Integer("trials_recovered", s.trials_recovered);
  w.Integer("trials_silent_diverged", s.trials_silent);
  w.Integer("trials_failed", s.trials_failed);
  w.Integer("false_alarms", s.false_alarms);
  w.Number("detection_delay_median_s", s.detection_delay_median_s);
  w.Number("detection_delay_max_s", s.detection_delay_max_s);
  w.Integer("seed", static_cast<long long>(s.options.seed));
  w.Number("wall_s", s.wall_s);
  w.BeginObject("rmse");
  w.Number("td_ms", s.rmse_td_ms).Number("p_I_m", s.rmse_p_I_m).Number("q_I_deg", s.rmse_q_I_deg);
  w.Number("v_I_mps", s.rmse_v_I_mps).Number("p_CI_m", s.rmse_p_CI_m);
  w.Number("q_CI_deg", s.rmse_q_CI_deg).Number("p_f_m", s.rmse_p_f_m);
  w.EndObject();
  w.BeginObject("nees");
  w.Number("imu", s.nees_imu).Number("extrinsics", s.nees_extrinsics).Number("td", s.nees_td);
  w.Number("landmarks", s.nees_landmarks);
  w.EndObject();
  w.BeginObject("nees_blocks");
  for (int k = 0; k < kNeesBlocks; ++k) w.Number(NeesBlockName(k), s.nees_block[k]);
  w.EndObject();
  w.Number("final_td_rmse_ms", s.final_td_rmse_ms);
  std::vector<double> errs_ms, sig_ms, true_ms, trial_imu, trial_ext, trial_td;
  for (const TrialResult& t : s.trials) {
    const double m = t.ok && t.samples > 0 ? 1.0 / t.samples : std::nan("");
    trial_imu.push_back(t.nees_imu * m);
    trial_ext.push_back(t.nees_ext * m);
    trial_td.push_back(t.nees_td * m);
    errs_ms.push_back(t.ok ? 1e3 * t.final_td_error_s : std::nan(""));
    sig_ms.push_back(t.ok ? 1e3 * t.final_td_sigma_s : std::nan(""));
    true_ms.push_back(1e3 * t.true_td_s);
  }
  w.NumberArray("final_td_error_ms", errs_ms);
  w.NumberArray("final_td_sigma_ms", sig_ms);
  w.NumberArray("true_td_ms", true_ms);
  w.NumberArray("trial_nees_imu", trial_imu);
  w.NumberArray("trial_nees_extrinsics", trial_ext);
  w.NumberArray("trial_nees_td", trial_td);
  if (s.options.bootstrap_tdicp) {
    std::vector<double> td_ms, rot_deg;
    for (const TrialResult& t : s.trials) {
      td_ms.push_back(1e3 * t.bootstrap_td_error_s);
      rot_deg.push_back(t.bootstrap_rotation_error_deg);
    }
    w.NumberArray("bootstrap_td_error_ms", td_ms);
    w.NumberArray("bootstrap_rotation_error_deg", rot_deg);
  }
  w.BeginArray("outcomes");
  for (const TrialResult& t : s.trials) w.String(TrialOutcomeName(t.outcome));
  w.EndArray();
  std::vector<double> lost_s, onset_s;
  for (const TrialResult& t : s.trials) {
    lost_s.push_back(t.first_lost_s);
    onset_s.push_back(t.truth_diverged_s);
  }
  w.NumberArray("first_lost_s", lost_s);
  w.NumberArray("truth_diverged_s", onset_s);
  w.BeginArray("failures");
  for (const TrialResult& t : s.trials) {
    if (!t.ok) w.String(std::to_string(t.index) + ": " + t.failure);
  }
  w.EndArray();
  w.EndObject();
}

}  // namespace tdvio

#include "eval/tdicp_monte_carlo.h"

#include <chrono>
#include <cmath>
#include <iomanip>

#include "tdvio/core/error.h"
#include "calib/orientation_curve_board.h"
#include "calib/orientation_curve_encoders.h"
#include "camera/camera_model.h"
#include "core/parallel_for.h"
#include "io/json_writer.h"
#include "math/mrp.h"
#include "math/so3.h"
#include "sim/encoder_sim.h"
#include "sim/random.h"
#include "sim/scenarios.h"
#include "sim/simulator.h"

namespace tdvio {
namespace {

// The trial draws (true delay, rotation perturbation) come from their own stream.
constexpr sim::RngStream kTdIcpTrialStream = static_cast<sim::RngStream>(0x7d1c);

uint64_t TrialSeed(uint64_t seed, int board, int index) {
  return seed * 1000003ULL + static_cast<uint64_t>(board) * 100003ULL + static_cast<uint64_t>(index);
}

TdIcpMethodStats Stats(const std::vector<TdIcpTrial>& trials, int board,
                       TdIcpMethodResult TdIcpTrial::*method) {
  TdIcpMethodStats s;
  std::vector<double> e, r, td;
  double iters = 0, wall = 0;
  for (const TdIcpTrial& t : trials) {
    if (t.board != board) continue;
    ++s.trials;
    const TdIcpMethodResult& m = t.*method;
    if (!m.ok) {
      ++s.failed;
      continue;
    }
    e.push_back(1e3 * m.tau_error_s);
    r.push_back(m.rotation_error_deg);
    td.push_back(t.true_td_s);
    iters += m.iterations;
    wall += m.wall_s;
  }
  const double n = static_cast<double>(e.size());
  if (e.empty()) return s;
  double se = 0, sa = 0, sr = 0;
  for (size_t i = 0; i < e.size(); ++i) {
    se += e[i];
    sa += std::abs(e[i]);
    s.tau_max_abs_ms = std::max(s.tau_max_abs_ms, std::abs(e[i]));
    sr += r[i];
  }
  s.tau_mean_ms = se / n;
  s.tau_mean_abs_ms = sa / n;
  s.rot_mean_abs_deg = sr / n;
  double ve = 0, vr = 0, mtd = 0;
  for (double x : td) mtd += x / n;
  double ctd = 0, vtd = 0;
  for (size_t i = 0; i < e.size(); ++i) {
    ve += (e[i] - s.tau_mean_ms) * (e[i] - s.tau_mean_ms);
    vr += (r[i] - s.rot_mean_abs_deg) * (r[i] - s.rot_mean_abs_deg);
    ctd += (e[i] - s.tau_mean_ms) * (td[i] - mtd);
    vtd += (td[i] - mtd) * (td[i] - mtd);
  }
  s.tau_std_ms = n > 1 ? std::sqrt(ve / (n - 1)) : 0.0;
  s.rot_std_deg = n > 1 ? std::sqrt(vr / (n - 1)) : 0.0;
  s.corr_initial_delay = (ve > 0 && vtd > 0) ? ctd / std::sqrt(ve * vtd) : 0.0;
  s.avg_iterations = iters / n;
  s.mean_wall_s = wall / n;
  return s;
}

void WriteStats(JsonWriter* j, const std::string& key, const TdIcpMethodStats& s) {
  j->BeginObject(key);
  j->Integer("trials", s.trials).Integer("failed", s.failed);
  j->Number("avg_iterations", s.avg_iterations);
  j->Number("tau_error_mean_ms", s.tau_mean_ms).Number("tau_error_std_ms", s.tau_std_ms);
  j->Number("tau_error_mean_abs_ms", s.tau_mean_abs_ms).Number("tau_error_max_abs_ms", s.tau_max_abs_ms);
  j->Number("rotation_error_mean_abs_deg", s.rot_mean_abs_deg).Number("rotation_error_std_deg", s.rot_std_deg);
  j->Number("mean_wall_s", s.mean_wall_s);
  j->Number("corr_true_delay_error", s.corr_initial_delay);
  j->EndObject();
}

void WriteMethod(JsonWriter* j, const std::string& key, const TdIcpMethodResult& m) {
  j->BeginObject(key);
  j->Bool("ok", m.ok).Number("tau_error_s", m.tau_error_s);
  j->Number("rotation_error_deg", m.rotation_error_deg).Integer("iterations", m.iterations);
  j->Number("wall_s", m.wall_s);
  j->EndObject();
}

}  // namespace

sim::SimulationConfig PaperBoardConfig(int which) { return sim::KsPaperBoard(which); }

sim::SimulationConfig EncoderBoardConfig(int which, TdIcpSensor sensor) {
  if (sensor == TdIcpSensor::kImu) return PaperBoardConfig(which);
  return sim::ScenarioConfig((sensor == TdIcpSensor::kWheelYaw ? "ks-wheel" : "ks-pantilt") +
                             std::to_string(which));
}

namespace {

// A wheel or pan-tilt trial: board source curve, encoder target curve (stamped in the
// reference clock), both variants and the cross-correlation.
TdIcpTrial RunEncoderTrial(const TdIcpMonteCarloOptions& options, int board, int index,
                           uint64_t seed, double true_td_s, const Eigen::Vector3d& perturb) {
  TdIcpTrial trial;
  trial.board = board;
  trial.index = index;
  trial.true_td_s = true_td_s;
  sim::SimulationConfig config = EncoderBoardConfig(board, options.sensor);
  config.time_offset.td0_s = true_td_s;
  config.encoder.sigma_rad = options.encoder_sigma_rad;
  const sim::SimulatedRun run = sim::Simulate(config, seed);
  const bool wheel = options.sensor == TdIcpSensor::kWheelYaw;
  const OrientationCurve target = EncoderCurve(options.sensor, run.encoder, options.encoder_sigma_rad);
  const CameraModel camera(run.truth.calib.intrinsics);
  TdIcpBoardOptions bo = options.calibration.board;
  bo.pixel_sigma_px = run.truth.pixel_noise_px;
  const BoardCurve source = BuildBoardCurve(camera, run.dataset.frames, run.dataset.landmarks, bo);
  // D = Y (the encoders' frame): R_S_D = R_C_Y = R_C_I R_Y_I^T.
  const Eigen::Quaterniond q_C_Y = run.truth.q_C_E;
  const Eigen::Quaterniond guess = q_C_Y * so3::ExpQuat(perturb);
  const double true_tau = -true_td_s;
  auto score = [&](const TdIcpResult& r, TdIcpMethodResult* m) {
    m->ok = r.converged;
    m->tau_error_s = r.tau_s - true_tau;
    if (wheel) {
      const Eigen::Vector3d a_true = q_C_Y * Eigen::Vector3d::UnitZ();
      const Eigen::Vector3d a_est = r.q_S_D * Eigen::Vector3d::UnitZ();
      m->rotation_error_deg = std::acos(std::min(1.0, a_true.dot(a_est))) * kRadToDeg;
    } else {
      m->rotation_error_deg = so3::LogQuat(q_C_Y.conjugate() * r.q_S_D).norm() * kRadToDeg;
    }
    m->iterations = r.iterations;
    m->wall_s = r.wall_s;
  };
  TdIcpOptions o = options.calibration.tdicp;
  o.estimate_bias = false;  // encoders have no bias
  o.variant = TdIcpVariant::kPaper;
  const TdIcpResult paper = RunTdIcp(source.curve, target, guess, o);
  score(paper, &trial.paper);
  o.variant = TdIcpVariant::kInterpolated;
  const TdIcpResult interp = RunTdIcp(source.curve, target, guess, o);
  score(interp, &trial.interpolated);
  trial.cross_correlation.ok = std::isfinite(interp.cross_correlation_tau_s);
  trial.cross_correlation.tau_error_s = interp.cross_correlation_tau_s - true_tau;
  trial.cross_correlation.rotation_error_deg = std::nan("");
  return trial;
}

}  // namespace

std::string TdIcpMonteCarloOptions::validate() const {
  if (!(encoder_sigma_rad > 0)) return "encoder_sigma_rad must be > 0";
  if (boards.empty()) return "boards must not be empty";
  for (int b : boards) {
    if (b < 1 || b > 3) return "boards must be 1, 2 or 3";
  }
  if (trials < 1) return "trials must be >= 1";
  if (threads < 1) return "threads must be >= 1";
  if (!(td_sigma_s >= 0) || !(rotation_sigma_rad >= 0)) return "sigmas must be >= 0";
  return calibration.validate();
}

TdIcpTrial RunTdIcpTrial(const TdIcpMonteCarloOptions& options, int board, int index) {
  TdIcpTrial trial;
  trial.board = board;
  trial.index = index;
  const uint64_t seed = TrialSeed(options.seed, board, index);
  sim::SimRng rng(seed, kTdIcpTrialStream);
  trial.true_td_s = options.td_sigma_s * rng.Normal();
  Eigen::Vector3d perturb;
  for (int i = 0; i < 3; ++i) perturb(i) = options.rotation_sigma_rad * rng.Normal();
  if (options.sensor != TdIcpSensor::kImu) {
    return RunEncoderTrial(options, board, index, seed, trial.true_td_s, perturb);
  }
  sim::SimulationConfig config = PaperBoardConfig(board);
  config.time_offset.td0_s = trial.true_td_s;
  const sim::SimulatedRun run = sim::Simulate(config, seed);
  CameraImuCalibration guess = run.truth.calib;
  guess.td_s = 0.0;
  guess.q_C_I = run.truth.calib.q_C_I * so3::ExpQuat(perturb);
  const double true_tau = -trial.true_td_s;
  // TD-ICP's own answer (result), whether or not it was refined afterwards.
  auto score = [&](const TdIcpCalibration& c, TdIcpMethodResult* m) {
    m->ok = c.ok;
    m->tau_error_s = c.result.tau_s - true_tau;
    m->rotation_error_deg =
        so3::LogQuat(run.truth.calib.q_C_I.conjugate() * c.result.q_S_D).norm() * kRadToDeg;
    m->iterations = c.result.iterations;
    m->wall_s = c.wall_s - c.refinement.wall_s;
  };
  TdIcpCalibrationOptions o = options.calibration;
  o.board.pixel_sigma_px = run.truth.pixel_noise_px;
  o.tdicp.variant = TdIcpVariant::kPaper;
  o.board.refine_corners = false;  // the paper's algorithm alone
  const TdIcpCalibration paper = CalibrateTdIcp(run.dataset, guess, run.truth.noise.gyro_noise_density, o);
  score(paper, &trial.paper);
  o.tdicp.variant = TdIcpVariant::kInterpolated;
  o.board.refine_corners = true;
  const TdIcpCalibration interp = CalibrateTdIcp(run.dataset, guess, run.truth.noise.gyro_noise_density, o);
  score(interp, &trial.interpolated);
  trial.refined.ok = interp.ok && interp.refinement.ok;
  trial.refined.tau_error_s = -interp.calib.td_s - true_tau;
  trial.refined.rotation_error_deg =
      so3::LogQuat(run.truth.calib.q_C_I.conjugate() * interp.calib.q_C_I).norm() * kRadToDeg;
  trial.refined.iterations = interp.refinement.outer_iterations;
  trial.refined.wall_s = interp.refinement.wall_s;
  trial.cross_correlation.ok = std::isfinite(interp.result.cross_correlation_tau_s);
  trial.cross_correlation.tau_error_s = interp.result.cross_correlation_tau_s - true_tau;
  trial.cross_correlation.rotation_error_deg = std::nan("");
  return trial;
}

TdIcpMonteCarloSummary RunTdIcpMonteCarlo(const TdIcpMonteCarloOptions& options) {
  const std::string why = options.validate();
  if (!why.empty()) throw InputError("TD-ICP Monte Carlo options: " + why);
  const auto t0 = std::chrono::steady_clock::now();
  TdIcpMonteCarloSummary s;
  s.options = options;
  const int per = options.trials;
  const int total = per * static_cast<int>(options.boards.size());
  s.trials.resize(total);
  ParallelFor(total, options.threads, [&](int k) {
    s.trials[k] = RunTdIcpTrial(options, options.boards[k / per], k % per);
  });
  for (int b : options.boards) {
    s.paper.push_back(Stats(s.trials, b, &TdIcpTrial::paper));
    s.interpolated.push_back(Stats(s.trials, b, &TdIcpTrial::interpolated));
    s.refined.push_back(Stats(s.trials, b, &TdIcpTrial::refined));
    s.cross_correlation.push_back(Stats(s.trials, b, &TdIcpTrial::cross_correlation));
  }
  s.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return s;
}

void PrintTdIcpMonteCarloTable(const TdIcpMonteCarloSummary& s, std::ostream& os) {
  os << "TD-ICP Monte Carlo (Kelly & Sukhatme 2010, Table 1 conditions), target sensor "
     << ChoiceName(kTdIcpSensorChoices, s.options.sensor) << ": " << s.options.trials
     << " trials per set, true delay ~ N(0, " << 1e3 * s.options.td_sigma_s
     << " ms), rotation perturbed " << s.options.rotation_sigma_rad * kRadToDeg
     << " deg per axis; tau error = estimate - truth\n";
  os << "set method             fail iters  tau mean  tau std  mean|e|  max|e|  rot mean|e|  rot std  wall_ms\n";
  os << std::fixed;
  auto row = [&](int b, const char* name, const TdIcpMethodStats& m, bool rot) {
    os << std::setw(3) << b << " " << std::left << std::setw(18) << name << std::right
       << std::setw(5) << m.failed << std::setw(6) << std::setprecision(1) << m.avg_iterations
       << std::setw(10) << std::setprecision(3) << m.tau_mean_ms << std::setw(9) << m.tau_std_ms
       << std::setw(9) << m.tau_mean_abs_ms << std::setw(8) << m.tau_max_abs_ms;
    if (rot) {
      os << std::setw(13) << m.rot_mean_abs_deg << std::setw(9) << m.rot_std_deg;
    } else {
      os << std::setw(13) << "-" << std::setw(9) << "-";
    }
    os << std::setw(9) << std::setprecision(1) << 1e3 * m.mean_wall_s << "\n";
  };
  for (size_t i = 0; i < s.options.boards.size(); ++i) {
    row(s.options.boards[i], "paper", s.paper[i], true);
    row(s.options.boards[i], "interpolated", s.interpolated[i], true);
    if (s.options.sensor == TdIcpSensor::kImu) {
      row(s.options.boards[i], "+ corner refine", s.refined[i], true);
    }
    row(s.options.boards[i], "cross-correlation", s.cross_correlation[i], false);
  }
  os << std::defaultfloat << "wall " << s.wall_s << " s\n";
}

void WriteTdIcpMonteCarloJson(const TdIcpMonteCarloSummary& s, std::ostream& os) {
  JsonWriter j(&os);
  j.BeginObject();
  j.String("protocol", "Kelly & Sukhatme 2010 sec. 6 / Table 1");
  j.String("sensor", ChoiceName(kTdIcpSensorChoices, s.options.sensor));
  j.Number("encoder_sigma_rad", s.options.encoder_sigma_rad);
  j.Integer("trials_per_set", s.options.trials).Integer("seed", static_cast<long long>(s.options.seed));
  j.Number("td_sigma_s", s.options.td_sigma_s);
  j.Number("rotation_sigma_deg", s.options.rotation_sigma_rad * kRadToDeg);
  j.Number("max_delay_s", s.options.calibration.tdicp.max_delay_s);
  j.Number("wall_s", s.wall_s);
  j.BeginArray("sets");
  for (size_t i = 0; i < s.options.boards.size(); ++i) {
    j.BeginObject();
    j.String("scenario", "ks-board" + std::to_string(s.options.boards[i]));
    WriteStats(&j, "paper", s.paper[i]);
    WriteStats(&j, "interpolated", s.interpolated[i]);
    if (s.options.sensor == TdIcpSensor::kImu) WriteStats(&j, "refined", s.refined[i]);
    WriteStats(&j, "cross_correlation", s.cross_correlation[i]);
    j.EndObject();
  }
  j.EndArray();
  j.BeginArray("trials");
  for (const TdIcpTrial& t : s.trials) {
    j.BeginObject();
    j.Integer("set", t.board).Integer("trial", t.index).Number("true_td_s", t.true_td_s);
    WriteMethod(&j, "paper", t.paper);
    WriteMethod(&j, "interpolated", t.interpolated);
    if (s.options.sensor == TdIcpSensor::kImu) WriteMethod(&j, "refined", t.refined);
    WriteMethod(&j, "cross_correlation", t.cross_correlation);
    j.EndObject();
  }
  j.EndArray();
  j.EndObject();
  os << "\n";
}

}  // namespace tdvio

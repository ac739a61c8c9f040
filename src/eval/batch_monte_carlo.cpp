#include "eval/batch_monte_carlo.h"

#include <chrono>
#include <cmath>
#include <iomanip>

#include <Eigen/Cholesky>

#include "tdvio/core/constants.h"
#include "core/parallel_for.h"
#include "io/json_writer.h"
#include "math/so3.h"
#include "pipeline/replay.h"
#include "tdvio/eval/estimation_error.h"
#include "tdvio/filter/estimator.h"

namespace tdvio {

namespace {

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Errors e (rotation 3, translation 3, td) against the covariance P of the same tangent.
void FillErrors(const Eigen::Matrix<double, 7, 1>& e, const Eigen::Matrix<double, 7, 7>& P,
                CalibrationTrialError* out) {
  out->td_error_s = -e(6);
  out->td_sigma_s = std::sqrt(std::max(P(6, 6), 0.0));
  out->rot_error_rad = e.head<3>().norm();
  out->trans_error_m = e.segment<3>(3).norm();
  out->nees_td = P(6, 6) > 0 ? e(6) * e(6) / P(6, 6) : std::nan("");
  const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(P.topLeftCorner<6, 6>());
  out->nees_extrinsics = ldlt.isPositive() ? e.head<6>().dot(ldlt.solve(e.head<6>())) : std::nan("");
  out->ok = std::isfinite(out->nees_extrinsics) && std::isfinite(out->nees_td);
  if (!out->ok) out->failure = "covariance not positive definite";
}

CalibrationTrialError BatchTrial(const MonteCarloTrialSetup& setup, BatchCalibrationOptions o) {
  CalibrationTrialError out;
  const sim::SimTruth& truth = setup.run.truth;
  o.corner_sigma_px = std::max(setup.sim.camera.pixel_noise_px, 1e-3);
  // The simulator's IMU samples are period means (sim_config.h, ImuSimConfig::average).
  o.imu_samples = setup.sim.imu.average ? BatchImuSamples::kAverage : BatchImuSamples::kPoint;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    const BatchCalibrationResult r =
        CalibrateBatch(setup.run.dataset, truth.noise, BatchSeedFromCamchain(setup.guess), o);
    out.wall_s = Seconds(t0);
    if (!r.covariance_ok) {
      out.failure = "no covariance";
      return out;
    }
    // The batch's tangent: q_true = q_est Exp(dphi), p_true = p_est + dp.
    Eigen::Matrix<double, 7, 1> e;
    e.head<3>() = so3::LogQuat(r.calib.q_C_I.conjugate() * truth.calib.q_C_I);
    e.segment<3>(3) = truth.calib.p_C_I - r.calib.p_C_I;
    e(6) = truth.calib.td_s - r.calib.td_s;
    FillErrors(e, r.covariance, &out);
    if (out.ok && !r.converged) {
      out.ok = false;
      out.failure = "not converged: " + r.message;
    }
  } catch (const std::exception& ex) {
    out.failure = ex.what();
  }
  return out;
}

CalibrationTrialError FilterTrial(const MonteCarloOptions& options,
                                  const MonteCarloTrialSetup& setup) {
  CalibrationTrialError out;
  const sim::SimTruth& truth = setup.run.truth;
  EstimatorOptions eo = options.estimator;
  eo.mode = FilterMode::kMap;
  eo.init.mode = InitMode::kStatic;
  eo.update.pixel_sigma_px = std::max(setup.sim.camera.pixel_noise_px, 1e-3);
  if (options.extrinsic_rotation_sigma_rad > 0) {
    eo.prior.extrinsic_rotation_sigma_rad = options.extrinsic_rotation_sigma_rad;
  }
  if (options.extrinsic_translation_sigma_m > 0) {
    eo.prior.extrinsic_translation_sigma_m = options.extrinsic_translation_sigma_m;
  }
  const auto t0 = std::chrono::steady_clock::now();
  try {
    Estimator est(eo, setup.guess, truth.noise);
    est.SetMapLandmarks(setup.run.dataset.landmarks, truth.landmark_frame == "board"
                                                          ? LandmarkFrame::kBoard
                                                          : LandmarkFrame::kWorld);
    const ReplayResult replay = RunReplay(setup.run.dataset, &est);
    out.wall_s = Seconds(t0);
    const std::string diagnosis = DiagnoseRun(replay);
    if (replay.records.empty() || !diagnosis.empty()) {
      out.failure = diagnosis.empty() ? "no estimate" : diagnosis;
      return out;
    }
    const EstimateSnapshot& s = replay.records.back().estimate;
    const EstimationError err =
        ErrorAgainst(s, setup.run.dataset.groundtruth.back(), truth.calib);
    Eigen::Matrix<double, 7, 1> e;
    e << err.extrinsics, err.td_s;
    Eigen::Matrix<double, 7, 7> P = Eigen::Matrix<double, 7, 7>::Zero();
    P.topLeftCorner<6, 6>() = err.P_extrinsics;
    P(6, 6) = err.P_td;
    FillErrors(e, P, &out);
  } catch (const std::exception& ex) {
    out.failure = ex.what();
  }
  return out;
}

void Accumulate(const CalibrationTrialError& r, CalibrationMonteCarloStats* s) {
  if (!r.ok) return;
  ++s->ok;
  s->rmse_td_ms += r.td_error_s * r.td_error_s;
  s->rmse_q_CI_deg += r.rot_error_rad * r.rot_error_rad;
  s->rmse_p_CI_mm += r.trans_error_m * r.trans_error_m;
  s->nees_td += r.nees_td;
  s->nees_extrinsics += r.nees_extrinsics;
  s->mean_wall_s += r.wall_s;
}

void Finish(CalibrationMonteCarloStats* s) {
  if (s->ok == 0) return;
  const double n = s->ok;
  s->rmse_td_ms = 1e3 * std::sqrt(s->rmse_td_ms / n);
  s->rmse_q_CI_deg = kRadToDeg * std::sqrt(s->rmse_q_CI_deg / n);
  s->rmse_p_CI_mm = 1e3 * std::sqrt(s->rmse_p_CI_mm / n);
  s->nees_td /= n;
  s->nees_extrinsics /= n;
  s->mean_wall_s /= n;
}

}  // namespace

BatchTrialResult RunBatchMonteCarloTrial(const MonteCarloOptions& options,
                                         const BatchCalibrationOptions& batch, int index) {
  BatchTrialResult out;
  out.index = index;
  const MonteCarloTrialSetup setup = SetUpMonteCarloTrial(options, index);
  if (!setup.failure.empty()) {
    out.batch.failure = out.filter.failure = setup.failure;
    return out;
  }
  out.true_td_s = setup.run.truth.calib.td_s;
  out.filter = FilterTrial(options, setup);
  out.batch = BatchTrial(setup, batch);
  return out;
}

BatchMonteCarloSummary RunBatchMonteCarlo(const MonteCarloOptions& options,
                                          const BatchCalibrationOptions& batch) {
  BatchMonteCarloSummary s;
  s.trials = options.trials;
  s.results.resize(static_cast<size_t>(options.trials));
  ParallelFor(options.trials, options.threads, [&](int i) {
    s.results[static_cast<size_t>(i)] =
        RunBatchMonteCarloTrial(options, batch, options.first_trial + i);
  });
  for (const BatchTrialResult& r : s.results) {
    Accumulate(r.batch, &s.batch);
    Accumulate(r.filter, &s.filter);
  }
  Finish(&s.batch);
  Finish(&s.filter);
  return s;
}

namespace {

void Row(std::ostream& os, const char* name, const CalibrationMonteCarloStats& c, int trials) {
  os << "| " << name << " | " << c.ok << "/" << trials << " | " << c.rmse_td_ms << " | "
     << c.nees_td << " | " << c.rmse_q_CI_deg << " | " << c.rmse_p_CI_mm << " | "
     << c.nees_extrinsics << " | " << c.mean_wall_s << " |\n";
}

void WriteStats(JsonWriter* w, const std::string& key, const CalibrationMonteCarloStats& c) {
  w->BeginObject(key);
  w->Integer("ok", c.ok);
  w->Number("rmse_td_ms", c.rmse_td_ms);
  w->Number("nees_td", c.nees_td);
  w->Number("rmse_q_CI_deg", c.rmse_q_CI_deg);
  w->Number("rmse_p_CI_mm", c.rmse_p_CI_mm);
  w->Number("nees_extrinsics", c.nees_extrinsics);
  w->Number("mean_wall_s", c.mean_wall_s);
  w->EndObject();
}

void WriteTrial(JsonWriter* w, const std::string& key, const CalibrationTrialError& r) {
  w->BeginObject(key);
  w->Bool("ok", r.ok);
  if (!r.ok) w->String("failure", r.failure);
  w->Number("td_error_s", r.td_error_s);
  w->Number("td_sigma_s", r.td_sigma_s);
  w->Number("rot_error_rad", r.rot_error_rad);
  w->Number("trans_error_m", r.trans_error_m);
  w->Number("nees_td", r.nees_td);
  w->Number("nees_extrinsics", r.nees_extrinsics);
  w->Number("wall_s", r.wall_s);
  w->EndObject();
}

}  // namespace

void PrintBatchMonteCarloTable(const BatchMonteCarloSummary& s, std::ostream& os) {
  os << std::fixed << std::setprecision(4);
  os << "| estimator | trials ok | td RMSE [ms] | td NEES (1) | q_C_I RMSE [deg] | p_C_I RMSE [mm] "
        "| extrinsics NEES (6) | wall per trial [s] |\n|---|---|---|---|---|---|---|---|\n";
  Row(os, "batch", s.batch, s.trials);
  Row(os, "map filter (final)", s.filter, s.trials);
  os.unsetf(std::ios::fixed);
  for (const BatchTrialResult& r : s.results) {
    if (!r.batch.ok) os << "trial " << r.index << ": batch: " << r.batch.failure << "\n";
    if (!r.filter.ok) os << "trial " << r.index << ": filter: " << r.filter.failure << "\n";
  }
}

void WriteBatchMonteCarloJson(const BatchMonteCarloSummary& s, const MonteCarloOptions& options,
                              std::ostream& os) {
  JsonWriter w(&os);
  w.BeginObject();
  w.String("scenario", options.scenario);
  w.Number("duration_s", options.sim.duration_s);
  w.Integer("trials", s.trials);
  w.Integer("seed", static_cast<long long>(options.seed));
  w.Number("td_sigma_s", options.td_sigma_s);
  w.Number("extrinsic_rotation_sigma_rad", options.extrinsic_rotation_sigma_rad);
  w.Number("extrinsic_translation_sigma_m", options.extrinsic_translation_sigma_m);
  WriteStats(&w, "batch", s.batch);
  WriteStats(&w, "filter", s.filter);
  w.BeginArray("trials");
  for (const BatchTrialResult& r : s.results) {
    w.BeginObject();
    w.Integer("index", r.index);
    w.Number("true_td_s", r.true_td_s);
    WriteTrial(&w, "batch", r.batch);
    WriteTrial(&w, "filter", r.filter);
    w.EndObject();
  }
  w.EndArray();
  w.EndObject();
  os << "\n";
}

}  // namespace tdvio

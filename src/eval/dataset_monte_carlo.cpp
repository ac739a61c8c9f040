// Re-noised replays of one recorded dataset (eval/dataset_monte_carlo.h).
#include "eval/dataset_monte_carlo.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <sstream>
#include <stdexcept>

#include "tdvio/core/constants.h"
#include "tdvio/core/error.h"
#include "tdvio/core/stamped_pose.h"
#include "tdvio/core/time.h"
#include "tdvio/eval/calibration_error.h"
#include "tdvio/eval/trajectory_error.h"
#include "tdvio/filter/estimator.h"
#include "core/parallel_for.h"
#include "io/json_writer.h"
#include "pipeline/replay.h"
#include "sim/random.h"

namespace tdvio {
namespace eval {
namespace {

constexpr double kNan = kNotComputed;

// The per-run scalars summarised over the trials, in table and JSON order.
struct MetricField {
  const char* label;
  const char* json_key;
  double DatasetMonteCarloTrial::*value;
};
constexpr MetricField kMetricFields[] = {
    {"ATE none [m]", "ate_none_m", &DatasetMonteCarloTrial::ate_none_m},
    {"ATE posyaw [m]", "ate_posyaw_m", &DatasetMonteCarloTrial::ate_posyaw_m},
    {"ATE posyaw rot [deg]", "ate_posyaw_rot_deg", &DatasetMonteCarloTrial::ate_posyaw_deg},
    {"final yaw sigma [deg]", "yaw_sigma_deg", &DatasetMonteCarloTrial::yaw_sigma_deg},
    {"R_C_I error [deg]", "extrinsic_rotation_error_deg", &DatasetMonteCarloTrial::ext_rot_deg},
    {"p_C_I error [mm]", "extrinsic_translation_error_mm",
     &DatasetMonteCarloTrial::ext_trans_mm},
};

// Everything a run needs, shared read-only by the worker threads.
struct Setup {
  const DatasetMonteCarloOptions& o;
  const Dataset& recorded;
  TruePixels true_pixels;
  Trajectory groundtruth;
  int64_t end_t_ns = 0;
};

// The estimated trajectory as tdvio_replay writes trajectory_tum.txt (WriteTrajectoryTum):
// the IMU pose after every processed frame, at the state's IMU time.
Trajectory EstimatedTrajectory(const ReplayResult& result) {
  Trajectory t;
  t.reserve(result.records.size());
  for (const ReplayRecord& r : result.records) {
    t.push_back(StampedPose{r.estimate.t_ns, r.estimate.p_G_I, r.estimate.q_G_I});
  }
  return t;
}

// One replay of `ds` (a trial's own copy) with its own Estimator, set up as tdvio_replay does.
void RunOne(const Setup& s, const Dataset& ds, DatasetMonteCarloTrial* row) {
  const auto start = std::chrono::steady_clock::now();
  try {
    Estimator estimator(s.o.estimator, s.o.guess, s.o.noise);
    if (s.o.estimator.mode == FilterMode::kMap) {
      estimator.SetMapLandmarks(ds.landmarks, LandmarkFrame::kWorld);
    }
    if (s.o.estimator.init.mode == InitMode::kGroundTruth) {
      estimator.SetGroundTruthInit(GroundTruthInitSample(ds, s.o.guess.td_s, ds.root));
    }
    ReplayOptions ro;
    ro.end_t_ns = s.end_t_ns;
    const ReplayResult rr = RunReplay(ds, &estimator, ro);
    row->frames_used = rr.counters.frames_used;
    const std::string diagnosis = DiagnoseRun(rr);
    if (!rr.records.empty()) {
      const EstimateSnapshot& e = rr.records.back().estimate;
      CameraImuCalibration est = s.o.guess;
      est.q_C_I = e.q_C_I;
      est.p_C_I = e.p_C_I;
      est.td_s = e.td_s;
      const CalibrationError ce = CompareCalibration(est, s.o.truth);
      row->td_error_ms = 1e3 * ce.td_error_s;
      row->td_sigma_ms = 1e3 * e.sigma_td_s();
      row->ext_rot_deg = kRadToDeg * ce.rotation_error_rad;
      row->ext_trans_mm = 1e3 * ce.translation_error_m.norm();
      row->ext_rot_vec_deg = kRadToDeg * ce.rotation_error_vec_rad;
      row->ext_trans_vec_mm = 1e3 * ce.translation_error_m;
      row->yaw_sigma_deg = kRadToDeg * e.sigma_theta_G_rad().z();
      const Trajectory est_traj = EstimatedTrajectory(rr);
      TrajectoryErrorOptions to;
      to.alignment = AlignmentType::kNone;
      row->ate_none_m = ComputeAte(est_traj, s.groundtruth, to).trans_rmse_m;
      to.alignment = AlignmentType::kPosYaw;
      const AteResult posyaw = ComputeAte(est_traj, s.groundtruth, to);
      row->ate_posyaw_m = posyaw.trans_rmse_m;
      row->ate_posyaw_deg = kRadToDeg * posyaw.rot_rmse_rad;
    }
    if (!diagnosis.empty()) {
      row->failure = diagnosis;
    } else {
      row->ok = true;
    }
  } catch (const std::exception& e) {
    row->ok = false;
    row->failure = e.what();
  }
  row->wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

DatasetMonteCarloTrial RunTrial(const Setup& s, int index) {
  DatasetMonteCarloTrial row;
  row.index = index;
  row.name = std::to_string(index);
  row.noise_seed = sim::SplitMix64(s.o.seed * 0x9E3779B97F4A7C15ULL + static_cast<uint64_t>(index));
  try {
    const Dataset ds = RenoiseFeatures(s.recorded, s.true_pixels, s.o.pixel_sigma_px,
                                       row.noise_seed, &row.counts);
    RunOne(s, ds, &row);
  } catch (const std::exception& e) {
    row.failure = std::string("re-noising failed: ") + e.what();
  }
  return row;
}

// The recorded run and the trials on `threads` joined workers (each run writes its own row).
void RunAll(const Setup& s, DatasetMonteCarloSummary* out) {
  const int trials = s.o.trials;
  out->recorded.name = "recorded";
  out->trials.assign(static_cast<size_t>(trials), DatasetMonteCarloTrial{});
  // Job 0: the recorded data; job i > 0: trial i - 1.
  ParallelFor(trials + 1, s.o.threads, [&](int job) {
    if (job == 0) {
      RunOne(s, s.recorded, &out->recorded);
    } else {
      out->trials[static_cast<size_t>(job - 1)] = RunTrial(s, job - 1);
    }
  });
}

// trials_ok, the metrics' distributions, the td RMSE and the mean error vectors.
void Summarize(DatasetMonteCarloSummary* out) {
  std::vector<const DatasetMonteCarloTrial*> good;
  double td_sq = 0;
  Eigen::Vector3d sum_rot_vec = Eigen::Vector3d::Zero(), sum_trans_vec = Eigen::Vector3d::Zero();
  for (const DatasetMonteCarloTrial& r : out->trials) {
    if (!r.ok) continue;
    good.push_back(&r);
    td_sq += r.td_error_ms * r.td_error_ms;
    sum_rot_vec += r.ext_rot_vec_deg;
    sum_trans_vec += r.ext_trans_vec_mm;
  }
  const int ok = static_cast<int>(good.size());
  out->trials_ok = ok;
  out->mean_ext_rot_vec_deg = sum_rot_vec / std::max(ok, 1);
  out->mean_ext_trans_vec_mm = sum_trans_vec / std::max(ok, 1);
  out->td_error_rmse_ms = ok > 0 ? std::sqrt(td_sq / ok) : kNan;
  out->metrics.clear();
  for (const MetricField& f : kMetricFields) {
    std::vector<double> values;
    for (const DatasetMonteCarloTrial* r : good) values.push_back(r->*f.value);
    MetricSummary m;
    m.label = f.label;
    m.json_key = f.json_key;
    m.trials = Describe(values);
    m.recorded = out->recorded.*f.value;
    m.recorded_fraction_below = FractionBelow(values, m.recorded);
    out->metrics.push_back(m);
  }
}

std::string Cell(double v, int prec) {
  if (!std::isfinite(v)) return "-";
  std::ostringstream os;
  os << std::fixed << std::setprecision(prec) << v;
  return os.str();
}

void PrintRow(std::ostream& os, const DatasetMonteCarloTrial& r) {
  os << std::right << std::setw(9) << r.name << std::setw(10) << Cell(r.ate_none_m, 4)
     << std::setw(10) << Cell(r.ate_posyaw_m, 4) << std::setw(9) << Cell(r.ate_posyaw_deg, 3)
     << std::setw(10) << Cell(r.td_error_ms, 4) << std::setw(9) << Cell(r.td_sigma_ms, 4)
     << std::setw(9) << Cell(r.ext_rot_deg, 4) << std::setw(9) << Cell(r.ext_trans_mm, 2)
     << std::setw(9) << Cell(r.yaw_sigma_deg, 3) << std::setw(8) << r.frames_used
     << std::setw(7) << Cell(r.wall_s, 1) << (r.ok ? "" : "  FAILED: " + r.failure) << "\n";
}

void PrintMetric(std::ostream& os, const MetricSummary& m) {
  const Distribution& d = m.trials;
  os << "  " << std::left << std::setw(24) << m.label << std::right << " mean " << Cell(d.mean, 4)
     << "  median " << Cell(d.median, 4) << "  p10 " << Cell(d.p10, 4) << "  p90 "
     << Cell(d.p90, 4) << "  min " << Cell(d.min, 4) << "  max " << Cell(d.max, 4)
     << "  (recorded " << Cell(m.recorded, 4) << ", above "
     << Cell(100 * m.recorded_fraction_below, 0) << "% of the trials)\n";
}

std::vector<double> Array(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

void WriteRowJson(JsonWriter* w, const DatasetMonteCarloTrial& r, const std::string& key = "") {
  w->BeginObject(key);
  w->String("name", r.name);
  w->Integer("index", r.index);
  w->String("noise_seed", std::to_string(r.noise_seed));
  w->Bool("ok", r.ok);
  if (!r.failure.empty()) w->String("failure", r.failure);
  w->Number("ate_none_m", r.ate_none_m).Number("ate_posyaw_m", r.ate_posyaw_m);
  w->Number("ate_posyaw_rot_deg", r.ate_posyaw_deg);
  w->Number("td_error_ms", r.td_error_ms).Number("td_sigma_ms", r.td_sigma_ms);
  w->Number("extrinsic_rotation_error_deg", r.ext_rot_deg);
  w->Number("extrinsic_translation_error_mm", r.ext_trans_mm);
  w->NumberArray("extrinsic_rotation_error_vec_deg", Array(r.ext_rot_vec_deg));
  w->NumberArray("extrinsic_translation_error_vec_mm", Array(r.ext_trans_vec_mm));
  w->Number("yaw_sigma_deg", r.yaw_sigma_deg);
  w->Integer("frames_used", r.frames_used);
  w->Integer("observations_renoised", r.counts.renoised);
  w->Integer("observations_kept", r.counts.kept());
  w->Number("wall_s", r.wall_s);
  w->EndObject();
}

void WriteDistributionJson(JsonWriter* w, const std::string& key, const Distribution& d) {
  w->BeginObject(key);
  w->Integer("n", d.n);
  w->Number("mean", d.mean).Number("median", d.median).Number("p10", d.p10).Number("p90", d.p90);
  w->Number("min", d.min).Number("max", d.max);
  w->EndObject();
}

}  // namespace

std::string DatasetMonteCarloOptions::validate() const {
  auto str = [](double v) {
    std::ostringstream os;
    os << v;
    return os.str();
  };
  const std::string why_estimator = estimator.validate();
  if (!why_estimator.empty()) return "estimator: " + why_estimator;
  if (trials < 1 || trials > 100000) {
    return "trials: expected 1 to 100000, got " + std::to_string(trials);
  }
  if (threads < 1 || threads > 64) {
    return "threads: expected 1 to 64, got " + std::to_string(threads);
  }
  if (!std::isfinite(pixel_sigma_px) || pixel_sigma_px < 0) {
    return "pixel_sigma_px: expected >= 0, got " + str(pixel_sigma_px);
  }
  if (!std::isfinite(end_s) || end_s < 0) {
    return "end_s: expected >= 0 (0: all), got " + str(end_s);
  }
  const std::string why_intrinsics = truth.intrinsics.validate();
  if (!why_intrinsics.empty()) return "truth.intrinsics: " + why_intrinsics;
  const std::string why_pixels = truth_pixels.validate();
  if (!why_pixels.empty()) return "truth_pixels: " + why_pixels;
  return "";
}

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return kNan;
  std::sort(v.begin(), v.end());
  const double pos = p * static_cast<double>(v.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

Distribution Describe(const std::vector<double>& v) {
  Distribution d;
  d.n = static_cast<int>(v.size());
  if (v.empty()) return d;
  double sum = 0;
  for (double x : v) sum += x;
  d.mean = sum / static_cast<double>(v.size());
  d.median = Percentile(v, 0.5);
  d.p10 = Percentile(v, 0.1);
  d.p90 = Percentile(v, 0.9);
  d.min = *std::min_element(v.begin(), v.end());
  d.max = *std::max_element(v.begin(), v.end());
  return d;
}

double FractionBelow(const std::vector<double>& v, double x) {
  if (v.empty() || !std::isfinite(x)) return kNan;
  return static_cast<double>(std::count_if(v.begin(), v.end(), [&](double y) { return y < x; })) /
         static_cast<double>(v.size());
}

const MetricSummary& DatasetMonteCarloSummary::Metric(const std::string& json_key) const {
  for (const MetricSummary& m : metrics) {
    if (m.json_key == json_key) return m;
  }
  throw std::out_of_range("DatasetMonteCarloSummary: no metric '" + json_key + "'");
}

DatasetMonteCarloSummary RunDatasetMonteCarlo(const Dataset& dataset,
                                              const DatasetMonteCarloOptions& options) {
  const std::string why = options.validate();
  if (!why.empty()) throw InputError("dataset Monte Carlo options: " + why);
  if (!dataset.has_features) {
    throw InputError(dataset.root + "/mav0/cam0/features.csv: missing; the re-noising needs "
                                    "recorded feature tracks");
  }
  Setup s{options, dataset, {}, {}, 0};
  s.true_pixels = ComputeTruePixels(dataset, options.truth, options.truth.intrinsics,
                                    options.truth_pixels);
  for (const GroundTruthSample& g : dataset.groundtruth) {
    s.groundtruth.push_back(StampedPose{g.t_ns, g.p_G_I, g.q_G_I});
  }
  if (options.end_s > 0 && !dataset.imu.empty()) {
    s.end_t_ns = dataset.imu.front().t_ns + SecondsToNs(options.end_s);
  }

  DatasetMonteCarloSummary out;
  out.options = options;
  out.model_check = CheckFeatureModel(dataset, s.true_pixels);
  const auto start = std::chrono::steady_clock::now();
  RunAll(s, &out);
  out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  Summarize(&out);
  return out;
}

void PrintDatasetMonteCarlo(const DatasetMonteCarloSummary& s, std::ostream& os) {
  const std::ios::fmtflags flags = os.flags();
  const std::streamsize precision = os.precision();
  os << "\n=== measurement model check (recorded vs true pixels at t_cam + td) ===\n"
     << s.model_check.Summary() << "\n";
  os << "\n=== per trial ===\n"
     << std::right << std::setw(9) << "trial" << std::setw(10) << "ATE none" << std::setw(10)
     << "ATE 4dof" << std::setw(9) << "rot" << std::setw(10) << "td err" << std::setw(9)
     << "td sig" << std::setw(9) << "R_CI" << std::setw(9) << "p_CI" << std::setw(9)
     << "yaw sig" << std::setw(8) << "frames" << std::setw(7) << "wall" << "\n"
     << std::setw(9) << "" << std::setw(10) << "[m]" << std::setw(10) << "[m]"
     << std::setw(9) << "[deg]" << std::setw(10) << "[ms]" << std::setw(9) << "[ms]"
     << std::setw(9) << "[deg]" << std::setw(9) << "[mm]" << std::setw(9) << "[deg]"
     << std::setw(8) << "" << std::setw(7) << "[s]" << "\n";
  PrintRow(os, s.recorded);
  for (const DatasetMonteCarloTrial& r : s.trials) PrintRow(os, r);

  os << "\n=== summary: " << s.trials_ok << "/" << s.options.trials
     << " re-noised trials ok (sigma " << s.options.pixel_sigma_px << " px, seed "
     << s.options.seed << "), " << Cell(s.wall_s, 1) << " s wall ===\n";
  for (const MetricSummary& m : s.metrics) PrintMetric(os, m);
  os << std::fixed << std::setprecision(4) << "  mean R_C_I error vector [deg] ("
     << s.mean_ext_rot_vec_deg.transpose() << "), recorded ("
     << s.recorded.ext_rot_vec_deg.transpose() << ")\n  mean p_C_I error vector [mm]  ("
     << s.mean_ext_trans_vec_mm.transpose() << "), recorded ("
     << s.recorded.ext_trans_vec_mm.transpose() << ")\n";
  os.flags(flags);
  os.precision(precision);
  os << "  final td error RMSE " << Cell(s.td_error_rmse_ms, 4) << " ms (recorded "
     << Cell(s.recorded.td_error_ms, 4) << " ms)\n";
  for (const DatasetMonteCarloTrial& r : s.trials) {
    if (!r.ok) os << "  trial " << r.name << " failed: " << r.failure << "\n";
  }
  if (!s.recorded.ok) os << "  recorded run failed: " << s.recorded.failure << "\n";
}

void WriteDatasetMonteCarloJson(const DatasetMonteCarloSummary& s, std::ostream& os) {
  const DatasetMonteCarloOptions& o = s.options;
  JsonWriter w(&os);
  w.BeginObject();
  w.BeginObject("inputs");
  w.String("dataset", o.sources.dataset).String("camchain", o.sources.camchain);
  w.String("imu", o.sources.imu).String("config", o.sources.config);
  w.String("mode", FilterModeName(o.estimator.mode));
  w.String("init", InitModeName(o.estimator.init.mode));
  w.String("truth", o.sources.truth);
  w.String("gt_interpolation",
           o.truth_pixels.interpolation == GroundTruthInterpolation::kLinear ? "linear" : "cubic");
  w.Integer("trials", o.trials).Integer("seed", static_cast<long long>(o.seed));
  w.Integer("threads", o.threads);
  w.Number("pixel_sigma_px", o.pixel_sigma_px).Number("end_s", o.end_s);
  w.EndObject();
  const FeatureModelCheck& check = s.model_check;
  w.BeginObject("model_check");
  w.Integer("observations", check.observations).Integer("count", check.count);
  w.NumberArray("mean_px", {check.mean_px.x(), check.mean_px.y()});
  w.NumberArray("std_px", {check.std_px.x(), check.std_px.y()});
  w.Number("rms_px", check.rms_px).Number("max_px", check.max_px);
  w.Integer("no_landmark", check.no_landmark).Integer("no_groundtruth", check.no_groundtruth);
  w.Integer("projection_failed", check.projection_failed);
  w.EndObject();
  w.BeginObject("summary");
  w.Integer("trials_ok", s.trials_ok);
  for (const MetricSummary& m : s.metrics) WriteDistributionJson(&w, m.json_key, m.trials);
  w.Number("td_error_rmse_ms", s.td_error_rmse_ms);
  w.NumberArray("mean_extrinsic_rotation_error_vec_deg", Array(s.mean_ext_rot_vec_deg));
  w.NumberArray("mean_extrinsic_translation_error_vec_mm", Array(s.mean_ext_trans_vec_mm));
  w.Number("wall_s", s.wall_s);
  w.EndObject();
  WriteRowJson(&w, s.recorded, "recorded");
  w.BeginArray("trials");
  for (const DatasetMonteCarloTrial& r : s.trials) WriteRowJson(&w, r);
  w.EndArray();
  w.EndObject();
  os << "\n";
}

}  // namespace eval
}  // namespace tdvio

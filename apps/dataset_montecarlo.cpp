// tdvio_dataset_montecarlo: a Monte Carlo over measurement-noise draws on one recorded
// simulated dataset (features.csv + landmarks.csv + ground truth + the true calibration):
// each trial replaces every feature observation by its true pixel plus N(0, sigma^2) per
// axis (eval/feature_renoise.h) and replays the filter over the same trajectory and IMU
// record. Prints the measurement-model check, one row per trial (and one for the recorded
// data) and the distribution of the position errors; writes them as JSON.
// A thin program: the re-noising, replay and error metrics are library calls.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "tdvio/core/cli_args.h"
#include "tdvio/core/error.h"
#include "tdvio/core/time.h"
#include "tdvio/eval/calibration_error.h"
#include "tdvio/eval/feature_renoise.h"
#include "tdvio/eval/trajectory_error.h"
#include "tdvio/filter/estimator.h"
#include "tdvio/io/dataset.h"
#include "tdvio/io/json_writer.h"
#include "tdvio/io/kalibr.h"
#include "tdvio/io/true_calibration.h"
#include "tdvio/pipeline/replay.h"
#include "tdvio/sim/random.h"

namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;
const double kNan = std::nan("");

// Everything a trial needs, shared read-only by the worker threads.
struct Setup {
  tdvio::EstimatorOptions options;
  tdvio::CameraImuCalibration guess;  // --camchain: the estimator's initial calibration
  tdvio::CameraImuCalibration truth;  // --truth
  tdvio::ImuNoise noise;
  tdvio::Dataset recorded;
  tdvio::eval::TruePixels true_pixels;
  tdvio::Trajectory groundtruth;
  double sigma_px = 1.0;
  uint64_t seed = 1;
  int64_t end_t_ns = 0;
};

struct TrialRow {
  std::string name;  // "recorded" or the trial index
  int index = -1;    // -1: recorded
  uint64_t noise_seed = 0;
  bool ok = false;
  std::string failure;
  tdvio::eval::RenoiseCounts counts;
  double ate_none_m = kNan, ate_posyaw_m = kNan, ate_posyaw_deg = kNan;
  double td_error_ms = kNan, td_sigma_ms = kNan;
  double ext_rot_deg = kNan, ext_trans_mm = kNan;
  // Log(R_C_I_est R_C_I_true^T) [deg] and p_C_I est - truth [mm] (a bias shows in the mean).
  Eigen::Vector3d ext_rot_vec_deg = Eigen::Vector3d::Constant(kNan);
  Eigen::Vector3d ext_trans_vec_mm = Eigen::Vector3d::Constant(kNan);
  double yaw_sigma_deg = kNan;
  int64_t frames_used = 0;
  double wall_s = 0;
};

// The estimated trajectory as tdvio_replay writes trajectory_tum.txt (WriteTrajectoryTum):
// the IMU pose after every processed frame, at the state's IMU time.
tdvio::Trajectory EstimatedTrajectory(const tdvio::ReplayResult& result) {
  tdvio::Trajectory t;
  t.reserve(result.records.size());
  for (const tdvio::ReplayRecord& r : result.records) {
    t.push_back(tdvio::StampedPose{r.estimate.t_ns, r.estimate.p_G_I, r.estimate.q_G_I});
  }
  return t;
}

// One replay of `ds` (a trial's own copy) with its own Estimator, set up as tdvio_replay does.
void RunOne(const Setup& s, const tdvio::Dataset& ds, TrialRow* row) {
  const auto start = std::chrono::steady_clock::now();
  try {
    tdvio::Estimator estimator(s.options, s.guess, s.noise);
    if (s.options.mode == tdvio::FilterMode::kMap) {
      estimator.SetMapLandmarks(ds.landmarks, tdvio::LandmarkFrame::kWorld);
    }
    if (s.options.init.mode == tdvio::InitMode::kGroundTruth) {
      estimator.SetGroundTruthInit(tdvio::GroundTruthInitSample(ds, s.guess.td_s, ds.root));
    }
    tdvio::ReplayOptions ro;
    ro.end_t_ns = s.end_t_ns;
    const tdvio::ReplayResult rr = tdvio::RunReplay(ds, &estimator, ro);
    row->frames_used = rr.counters.frames_used;
    const std::string diagnosis = tdvio::DiagnoseRun(rr);
    if (!rr.records.empty()) {
      const tdvio::EstimateSnapshot& e = rr.records.back().estimate;
      tdvio::CameraImuCalibration est = s.guess;
      est.q_C_I = e.q_C_I;
      est.p_C_I = e.p_C_I;
      est.td_s = e.td_s;
      const tdvio::eval::CalibrationError ce = tdvio::eval::CompareCalibration(est, s.truth);
      row->td_error_ms = 1e3 * ce.td_error_s;
      row->td_sigma_ms = 1e3 * e.sigma_td_s;
      row->ext_rot_deg = kRadToDeg * ce.rotation_error_rad;
      row->ext_trans_mm = 1e3 * ce.translation_error_m.norm();
      row->ext_rot_vec_deg = kRadToDeg * ce.rotation_error_vec_rad;
      row->ext_trans_vec_mm = 1e3 * ce.translation_error_m;
      row->yaw_sigma_deg = kRadToDeg * e.sigma_theta_G_rad.z();
      const tdvio::Trajectory est_traj = EstimatedTrajectory(rr);
      tdvio::eval::TrajectoryErrorOptions to;
      to.alignment = tdvio::eval::AlignmentType::kNone;
      row->ate_none_m = tdvio::eval::ComputeAte(est_traj, s.groundtruth, to).trans_rmse_m;
      to.alignment = tdvio::eval::AlignmentType::kPosYaw;
      const tdvio::eval::AteResult posyaw = tdvio::eval::ComputeAte(est_traj, s.groundtruth, to);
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

TrialRow RunTrial(const Setup& s, int index) {
  TrialRow row;
  row.index = index;
  row.name = std::to_string(index);
  row.noise_seed = tdvio::sim::SplitMix64(s.seed * 0x9E3779B97F4A7C15ULL + static_cast<uint64_t>(index));
  try {
    const tdvio::Dataset ds = tdvio::eval::RenoiseFeatures(s.recorded, s.true_pixels, s.sigma_px,
                                                           row.noise_seed, &row.counts);
    RunOne(s, ds, &row);
  } catch (const std::exception& e) {
    row.failure = std::string("re-noising failed: ") + e.what();
  }
  return row;
}

// Linear interpolation between order statistics (numpy's default), p in [0, 1].
double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return kNan;
  std::sort(v.begin(), v.end());
  const double pos = p * static_cast<double>(v.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

struct Distribution {
  int n = 0;
  double mean = kNan, median = kNan, p10 = kNan, p90 = kNan, min = kNan, max = kNan;
};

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

// Fraction of the trials' values below x (where the recorded draw falls).
double FractionBelow(const std::vector<double>& v, double x) {
  if (v.empty() || !std::isfinite(x)) return kNan;
  return static_cast<double>(std::count_if(v.begin(), v.end(), [&](double y) { return y < x; })) /
         static_cast<double>(v.size());
}

std::string Cell(double v, int prec) {
  if (!std::isfinite(v)) return "-";
  std::ostringstream os;
  os << std::fixed << std::setprecision(prec) << v;
  return os.str();
}

void PrintRow(std::ostream& os, const TrialRow& r) {
  os << std::right << std::setw(9) << r.name << std::setw(10) << Cell(r.ate_none_m, 4)
     << std::setw(10) << Cell(r.ate_posyaw_m, 4) << std::setw(9) << Cell(r.ate_posyaw_deg, 3)
     << std::setw(10) << Cell(r.td_error_ms, 4) << std::setw(9) << Cell(r.td_sigma_ms, 4)
     << std::setw(9) << Cell(r.ext_rot_deg, 4) << std::setw(9) << Cell(r.ext_trans_mm, 2)
     << std::setw(9) << Cell(r.yaw_sigma_deg, 3) << std::setw(8) << r.frames_used
     << std::setw(7) << Cell(r.wall_s, 1) << (r.ok ? "" : "  FAILED: " + r.failure) << "\n";
}

void PrintDistribution(std::ostream& os, const std::string& name, const Distribution& d,
                       double recorded, double recorded_fraction) {
  os << "  " << std::left << std::setw(24) << name << std::right << " mean " << Cell(d.mean, 4)
     << "  median " << Cell(d.median, 4) << "  p10 " << Cell(d.p10, 4) << "  p90 "
     << Cell(d.p90, 4) << "  min " << Cell(d.min, 4) << "  max " << Cell(d.max, 4)
     << "  (recorded " << Cell(recorded, 4) << ", above " << Cell(100 * recorded_fraction, 0)
     << "% of the trials)\n";
}

void WriteRowJson(tdvio::JsonWriter* w, const TrialRow& r, const std::string& key = "") {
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
  w->NumberArray("extrinsic_rotation_error_vec_deg",
                 {r.ext_rot_vec_deg.x(), r.ext_rot_vec_deg.y(), r.ext_rot_vec_deg.z()});
  w->NumberArray("extrinsic_translation_error_vec_mm",
                 {r.ext_trans_vec_mm.x(), r.ext_trans_vec_mm.y(), r.ext_trans_vec_mm.z()});
  w->Number("yaw_sigma_deg", r.yaw_sigma_deg);
  w->Integer("frames_used", r.frames_used);
  w->Integer("observations_renoised", r.counts.renoised);
  w->Integer("observations_kept", r.counts.kept());
  w->Number("wall_s", r.wall_s);
  w->EndObject();
}

void WriteDistributionJson(tdvio::JsonWriter* w, const std::string& key, const Distribution& d) {
  w->BeginObject(key);
  w->Integer("n", d.n);
  w->Number("mean", d.mean).Number("median", d.median).Number("p10", d.p10).Number("p90", d.p90);
  w->Number("min", d.min).Number("max", d.max);
  w->EndObject();
}

int Run(int argc, char** argv) {
  tdvio::CliArgs args("tdvio_dataset_montecarlo");
  args.Option("dataset", "EuRoC-layout dataset with mav0/cam0/features.csv, landmarks.csv (G) "
                         "and ground truth", "", true)
      .Option("camchain", "Kalibr camchain-imucam yaml: intrinsics and the initial T_cam_imu, "
                          "timeshift_cam_imu (the estimator's initial guess)", "", true)
      .Option("imu", "Kalibr imu yaml (noise densities)", "", true)
      .Option("config", "estimator options yaml", "")
      .Option("mode", "map | msckf | slam", "msckf")
      .Option("init", "static | groundtruth", "groundtruth")
      .Option("truth", "true calibration (truth.yaml, or a camchain); default <dataset>/truth.yaml",
              "")
      .Option("trials", "number of re-noised trials", "20")
      .Option("seed", "seed of the noise draws (trial i: SplitMix64(seed * phi + i))", "1")
      .Option("threads", "worker threads (joined; each trial has its own data and estimator)", "2")
      .Option("pixel-sigma-px", "sigma of the new pixel noise per axis [px]", "1")
      .Option("gt-interpolation", "ground-truth pose at t_cam + td for the true pixels: cubic | "
                                  "linear", "cubic")
      .Option("end-s", "stop each replay after this many seconds of data (0: all)", "0")
      .Option("out", "JSON output file (none when empty)", "");
  const std::string why = args.Parse(argc, argv);
  if (args.help_requested()) {
    std::cout << args.Usage();
    return 0;
  }
  if (!why.empty()) {
    std::cerr << "tdvio_dataset_montecarlo: " << why << "\n" << args.Usage();
    return 2;
  }

  Setup s;
  if (!args.Get("config").empty()) s.options = tdvio::LoadEstimatorOptions(args.Get("config"));
  if (!tdvio::ParseFilterMode(args.Get("mode"), &s.options.mode)) {
    throw tdvio::InputError("--mode: expected map, msckf or slam, got '" + args.Get("mode") + "'");
  }
  if (!tdvio::ParseInitMode(args.Get("init"), &s.options.init.mode)) {
    throw tdvio::InputError("--init: expected static or groundtruth, got '" + args.Get("init") +
                            "'");
  }
  const std::string why_opts = s.options.validate();
  if (!why_opts.empty()) throw tdvio::InputError("estimator options: " + why_opts);
  const long long trials = args.GetInt("trials");
  if (trials < 1 || trials > 100000) {
    throw tdvio::InputError("--trials: expected 1 to 100000, got " + args.Get("trials"));
  }
  const long long threads = args.GetInt("threads");
  if (threads < 1 || threads > 64) {
    throw tdvio::InputError("--threads: expected 1 to 64, got " + args.Get("threads"));
  }
  const long long seed = args.GetInt("seed");
  if (seed < 0) throw tdvio::InputError("--seed: expected >= 0, got " + args.Get("seed"));
  s.seed = static_cast<uint64_t>(seed);
  s.sigma_px = args.GetDouble("pixel-sigma-px");
  if (!std::isfinite(s.sigma_px) || s.sigma_px < 0) {
    throw tdvio::InputError("--pixel-sigma-px: expected >= 0, got " + args.Get("pixel-sigma-px"));
  }

  bool has_T = false;
  s.guess = tdvio::LoadKalibrCamchain(args.Get("camchain"), "cam0", &has_T);
  if (!has_T) {
    throw tdvio::InputError(args.Get("camchain") +
                            ": key 'cam0/T_cam_imu': an initial guess of T_cam_imu is needed");
  }
  s.noise = tdvio::LoadKalibrImu(args.Get("imu"));
  const std::string truth_path =
      args.Get("truth").empty() ? args.Get("dataset") + "/truth.yaml" : args.Get("truth");
  s.truth = tdvio::LoadTrueCalibration(truth_path);  // throws naming the file / key
  // The true pixels use the true intrinsics when the truth file has them, else the
  // camchain's (a minimal truth.yaml has only T_cam_imu and td).
  const bool truth_has_intrinsics = s.truth.intrinsics.validate().empty();
  const tdvio::CameraIntrinsics intrinsics =
      truth_has_intrinsics ? s.truth.intrinsics : s.guess.intrinsics;
  if (!truth_has_intrinsics) s.truth.intrinsics = s.guess.intrinsics;

  std::cout << "# tdvio_dataset_montecarlo effective configuration\n";
  s.options.Print(std::cout);
  std::cout << "# dataset: " << args.Get("dataset") << "\n# truth: " << truth_path
            << " (td " << 1e3 * s.truth.td_s << " ms; intrinsics from "
            << (truth_has_intrinsics ? truth_path : args.Get("camchain")) << ")\n"
            << "# trials " << trials << ", seed " << s.seed << ", threads " << threads
            << ", pixel sigma " << s.sigma_px << " px\n";

  s.recorded = tdvio::ReadDataset(args.Get("dataset"));
  for (const std::string& m : s.recorded.report.messages) std::cerr << "warning: " << m << "\n";
  if (!s.recorded.has_features) {
    throw tdvio::InputError(args.Get("dataset") + "/mav0/cam0/features.csv: missing; the "
                                                  "re-noising needs recorded feature tracks");
  }
  std::cout << "read " << s.recorded.imu.size() << " IMU samples, " << s.recorded.frames.size()
            << " frames, " << s.recorded.landmarks.size() << " landmarks, "
            << s.recorded.groundtruth.size() << " ground-truth samples\n";
  tdvio::eval::FeatureTruthOptions fto;
  if (args.Get("gt-interpolation") == "linear") {
    fto.interpolation = tdvio::eval::GroundTruthInterpolation::kLinear;
  } else if (args.Get("gt-interpolation") != "cubic") {
    throw tdvio::InputError("--gt-interpolation: expected cubic or linear, got '" +
                            args.Get("gt-interpolation") + "'");
  }
  s.true_pixels = tdvio::eval::ComputeTruePixels(s.recorded, s.truth, intrinsics, fto);
  for (const tdvio::GroundTruthSample& g : s.recorded.groundtruth) {
    s.groundtruth.push_back(tdvio::StampedPose{g.t_ns, g.p_G_I, g.q_G_I});
  }
  if (args.GetDouble("end-s") > 0 && !s.recorded.imu.empty()) {
    s.end_t_ns = s.recorded.imu.front().t_ns + tdvio::SecondsToNs(args.GetDouble("end-s"));
  }

  const tdvio::eval::FeatureModelCheck check =
      tdvio::eval::CheckFeatureModel(s.recorded, s.true_pixels);
  std::cout << "\n=== measurement model check (recorded vs true pixels at t_cam + td) ===\n"
            << check.Summary() << "\n";

  const auto start = std::chrono::steady_clock::now();
  TrialRow recorded;
  recorded.name = "recorded";
  std::vector<TrialRow> rows(static_cast<size_t>(trials));
  {
    std::mutex mu;
    int next = -1;  // -1: the recorded data
    auto worker = [&]() {
      for (;;) {
        int i;
        {
          std::lock_guard<std::mutex> lock(mu);
          if (next >= trials) return;
          i = next++;
        }
        if (i < 0) {
          RunOne(s, s.recorded, &recorded);
        } else {
          rows[static_cast<size_t>(i)] = RunTrial(s, i);
        }
      }
    };
    std::vector<std::thread> pool;
    for (long long t = 0; t < std::min<long long>(threads, trials + 1); ++t) {
      pool.emplace_back(worker);
    }
    for (std::thread& th : pool) th.join();
  }
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  std::cout << "\n=== per trial ===\n"
            << std::right << std::setw(9) << "trial" << std::setw(10) << "ATE none" << std::setw(10)
            << "ATE 4dof" << std::setw(9) << "rot" << std::setw(10) << "td err" << std::setw(9)
            << "td sig" << std::setw(9) << "R_CI" << std::setw(9) << "p_CI" << std::setw(9)
            << "yaw sig" << std::setw(8) << "frames" << std::setw(7) << "wall" << "\n"
            << std::setw(9) << "" << std::setw(10) << "[m]" << std::setw(10) << "[m]"
            << std::setw(9) << "[deg]" << std::setw(10) << "[ms]" << std::setw(9) << "[ms]"
            << std::setw(9) << "[deg]" << std::setw(9) << "[mm]" << std::setw(9) << "[deg]"
            << std::setw(8) << "" << std::setw(7) << "[s]" << "\n";
  PrintRow(std::cout, recorded);
  std::vector<double> none, posyaw, posyaw_deg, yaw_sig, ext_rot, ext_trans;
  double td_sq = 0;
  Eigen::Vector3d sum_rot_vec = Eigen::Vector3d::Zero(), sum_trans_vec = Eigen::Vector3d::Zero();
  int ok = 0;
  for (const TrialRow& r : rows) {
    PrintRow(std::cout, r);
    if (!r.ok) continue;
    ++ok;
    none.push_back(r.ate_none_m);
    posyaw.push_back(r.ate_posyaw_m);
    posyaw_deg.push_back(r.ate_posyaw_deg);
    yaw_sig.push_back(r.yaw_sigma_deg);
    ext_rot.push_back(r.ext_rot_deg);
    ext_trans.push_back(r.ext_trans_mm);
    td_sq += r.td_error_ms * r.td_error_ms;
    sum_rot_vec += r.ext_rot_vec_deg;
    sum_trans_vec += r.ext_trans_vec_mm;
  }
  const Eigen::Vector3d mean_rot_vec = sum_rot_vec / std::max(ok, 1);
  const Eigen::Vector3d mean_trans_vec = sum_trans_vec / std::max(ok, 1);
  const double td_rmse_ms = ok > 0 ? std::sqrt(td_sq / ok) : kNan;
  const Distribution d_none = Describe(none), d_posyaw = Describe(posyaw),
                     d_posyaw_deg = Describe(posyaw_deg), d_yaw_sig = Describe(yaw_sig),
                     d_ext_rot = Describe(ext_rot), d_ext_trans = Describe(ext_trans);

  std::cout << "\n=== summary: " << ok << "/" << trials << " re-noised trials ok (sigma "
            << s.sigma_px << " px, seed " << s.seed << "), " << Cell(wall_s, 1) << " s wall ===\n";
  PrintDistribution(std::cout, "ATE none [m]", d_none, recorded.ate_none_m,
                    FractionBelow(none, recorded.ate_none_m));
  PrintDistribution(std::cout, "ATE posyaw [m]", d_posyaw, recorded.ate_posyaw_m,
                    FractionBelow(posyaw, recorded.ate_posyaw_m));
  PrintDistribution(std::cout, "ATE posyaw rot [deg]", d_posyaw_deg, recorded.ate_posyaw_deg,
                    FractionBelow(posyaw_deg, recorded.ate_posyaw_deg));
  PrintDistribution(std::cout, "final yaw sigma [deg]", d_yaw_sig, recorded.yaw_sigma_deg,
                    FractionBelow(yaw_sig, recorded.yaw_sigma_deg));
  PrintDistribution(std::cout, "R_C_I error [deg]", d_ext_rot, recorded.ext_rot_deg,
                    FractionBelow(ext_rot, recorded.ext_rot_deg));
  PrintDistribution(std::cout, "p_C_I error [mm]", d_ext_trans, recorded.ext_trans_mm,
                    FractionBelow(ext_trans, recorded.ext_trans_mm));
  std::cout << std::fixed << std::setprecision(4) << "  mean R_C_I error vector [deg] ("
            << mean_rot_vec.transpose() << "), recorded (" << recorded.ext_rot_vec_deg.transpose()
            << ")\n  mean p_C_I error vector [mm]  (" << mean_trans_vec.transpose()
            << "), recorded (" << recorded.ext_trans_vec_mm.transpose() << ")\n";
  std::cout.unsetf(std::ios::floatfield);
  std::cout << "  final td error RMSE " << Cell(td_rmse_ms, 4) << " ms (recorded "
            << Cell(recorded.td_error_ms, 4) << " ms)\n";
  for (const TrialRow& r : rows) {
    if (!r.ok) std::cout << "  trial " << r.name << " failed: " << r.failure << "\n";
  }
  if (!recorded.ok) std::cout << "  recorded run failed: " << recorded.failure << "\n";

  if (!args.Get("out").empty()) {
    std::ofstream f(args.Get("out"));
    if (!f) throw tdvio::InputError(args.Get("out") + ": cannot open for writing");
    tdvio::JsonWriter w(&f);
    w.BeginObject();
    w.BeginObject("inputs");
    w.String("dataset", args.Get("dataset")).String("camchain", args.Get("camchain"));
    w.String("imu", args.Get("imu")).String("config", args.Get("config"));
    w.String("mode", args.Get("mode")).String("init", args.Get("init"));
    w.String("truth", truth_path).String("gt_interpolation", args.Get("gt-interpolation"));
    w.Integer("trials", trials).Integer("seed", seed).Integer("threads", threads);
    w.Number("pixel_sigma_px", s.sigma_px).Number("end_s", args.GetDouble("end-s"));
    w.EndObject();
    w.BeginObject("model_check");
    w.Integer("observations", check.observations).Integer("count", check.count);
    w.NumberArray("mean_px", {check.mean_px.x(), check.mean_px.y()});
    w.NumberArray("std_px", {check.std_px.x(), check.std_px.y()});
    w.Number("rms_px", check.rms_px).Number("max_px", check.max_px);
    w.Integer("no_landmark", check.no_landmark).Integer("no_groundtruth", check.no_groundtruth);
    w.Integer("projection_failed", check.projection_failed);
    w.EndObject();
    w.BeginObject("summary");
    w.Integer("trials_ok", ok);
    WriteDistributionJson(&w, "ate_none_m", d_none);
    WriteDistributionJson(&w, "ate_posyaw_m", d_posyaw);
    WriteDistributionJson(&w, "ate_posyaw_rot_deg", d_posyaw_deg);
    WriteDistributionJson(&w, "yaw_sigma_deg", d_yaw_sig);
    WriteDistributionJson(&w, "extrinsic_rotation_error_deg", d_ext_rot);
    WriteDistributionJson(&w, "extrinsic_translation_error_mm", d_ext_trans);
    w.Number("td_error_rmse_ms", td_rmse_ms);
    w.NumberArray("mean_extrinsic_rotation_error_vec_deg",
                  {mean_rot_vec.x(), mean_rot_vec.y(), mean_rot_vec.z()});
    w.NumberArray("mean_extrinsic_translation_error_vec_mm",
                  {mean_trans_vec.x(), mean_trans_vec.y(), mean_trans_vec.z()});
    w.Number("wall_s", wall_s);
    w.EndObject();
    WriteRowJson(&w, recorded, "recorded");
    w.BeginArray("trials");
    for (const TrialRow& r : rows) WriteRowJson(&w, r);
    w.EndArray();
    w.EndObject();
    f << "\n";
    if (!f) throw tdvio::InputError(args.Get("out") + ": write failed");
    std::cout << "wrote " << args.Get("out") << "\n";
  }
  return ok == trials && recorded.ok ? 0 : 3;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return Run(argc, argv);
  } catch (const tdvio::InputError& e) {
    std::cerr << "tdvio_dataset_montecarlo: input error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "tdvio_dataset_montecarlo: error: " << e.what() << "\n";
    return 1;
  }
}

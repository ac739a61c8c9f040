// tdvio_batch_montecarlo: the batch calibration beside the map filter on the same simulated
// board trials (eval/batch_monte_carlo.h): td and extrinsic RMSE and NEES, a table and JSON.
#include <fstream>
#include <iostream>

#include <algorithm>

#include "tdvio/core/constants.h"
#include "tdvio/core/error.h"
#include "core/cli_args.h"
#include "io/csv.h"
#include "eval/batch_monte_carlo.h"

namespace {

int Run(int argc, char** argv) {
  tdvio::CliArgs args("tdvio_batch_montecarlo");
  args.Option("scenario", "simulation scenario (ks-board1..3)", "ks-board1")
      .Option("trials", "number of trials", "20")
      .Option("seed", "base seed", "1")
      .Option("duration-s", "length of each simulated recording [s] (0: the scenario's)", "0")
      .Option("threads", "worker threads", "2")
      .Option("td-sigma-ms", "true td of a trial ~ N(0, sigma^2) [ms]; both start at 0", "30")
      .Option("ext-rot-deg", "initial rotation error per axis [deg] (also the filter's prior)", "1")
      .Option("ext-trans-m", "initial translation error per axis [m] (also the filter's prior)", "0.02")
      .Option("out", "JSON file to write", "", true);
  if (const std::optional<int> code = args.ParseForMain(argc, argv)) return *code;
  tdvio::MonteCarloOptions options = tdvio::MonteCarloDefaults(args.Get("scenario"));
  options.trials = static_cast<int>(args.GetInt("trials"));
  options.seed = static_cast<uint64_t>(args.GetInt("seed"));
  options.threads = static_cast<int>(args.GetInt("threads"));
  options.td_sigma_s = args.GetDouble("td-sigma-ms") * 1e-3;
  options.estimator.prior.td_sigma_s = std::max(options.td_sigma_s, 1e-3);
  options.extrinsic_rotation_sigma_rad = args.GetDouble("ext-rot-deg") * tdvio::kDegToRad;
  options.extrinsic_translation_sigma_m = args.GetDouble("ext-trans-m");
  if (args.GetDouble("duration-s") > 0) options.sim.duration_s = args.GetDouble("duration-s");
  const std::string why = options.validate();
  if (!why.empty()) throw tdvio::InputError("options: " + why);
  tdvio::BatchCalibrationOptions batch;
  batch.threads = 1;  // the trials run in parallel
  tdvio::csv::MakeParentDirectories(args.Get("out"));  // before the trials
  const tdvio::BatchMonteCarloSummary s = tdvio::RunBatchMonteCarlo(options, batch);
  std::cout << options.scenario << ", " << options.sim.duration_s << " s, " << options.trials
            << " trials, seed " << options.seed << ", td ~ N(0, " << options.td_sigma_s * 1e3
            << " ms), initial extrinsic error " << args.Get("ext-rot-deg") << " deg / "
            << args.Get("ext-trans-m") << " m per axis\n";
  tdvio::PrintBatchMonteCarloTable(s, std::cout);
  std::ofstream f(args.Get("out"));
  if (!f) throw tdvio::InputError(args.Get("out") + ": cannot be written");
  tdvio::WriteBatchMonteCarloJson(s, options, f);
  std::cout << "wrote " << args.Get("out") << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return tdvio::GuardedMain("tdvio_batch_montecarlo", [&] { return Run(argc, argv); });
}

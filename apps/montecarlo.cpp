// tdvio_montecarlo: simulates and estimates N trials of a named scenario and prints RMSE
// and NEES beside the paper's table; writes the same as JSON. Thin: library calls only.
#include <fstream>
#include <iostream>
#include <optional>

#include "tdvio/core/constants.h"
#include "tdvio/core/error.h"
#include "core/cli_args.h"
#include "io/csv.h"
#include "eval/monte_carlo.h"
#include "sim/sim_config_yaml.h"

namespace {


int Run(int argc, char** argv) {
  tdvio::CliArgs args("tdvio_montecarlo");
  args.Option("scenario", "lm-map | lm-room | lm-loop | lm-drift | ks-board1..3 | qs-vio", "", true)
      .Option("mode", "map | msckf | slam (default: the scenario's)", "")
      .Option("trials", "number of trials", "50")
      .Option("first-trial", "index of the first trial (replays trials K.. of a run)", "0")
      .Option("trace-dir", "write each trial's per-frame trace to DIR/trial_<i>.csv", "")
      .Option("seed", "seed of trial 0 (trial i uses a seed derived from it)", "1")
      .Option("threads", "worker threads (joined)", "1")
      .Option("out", "JSON output file", "")
      .Option("config", "estimator options yaml (overrides the protocol defaults)", "")
      .Option("sim-config", "simulation yaml applied over the scenario's (tdvio_sim --config "
                            "keys, e.g. camera.pixel_noise_px)", "")
      .Option("td-ms", "fixed true td of every trial [ms] (else drawn per trial)", "")
      .Option("td-sigma-ms", "sigma of the per-trial true td [ms]", "")
      .Option("ext-rot-deg", "sigma of the initial extrinsic rotation error per axis [deg]", "")
      .Option("ext-trans-m", "sigma of the initial extrinsic translation error per axis [m]", "")
      .Option("estimate-td", "1 | 0 (0: td held at its initial value 0)", "1")
      .Option("perturb-init", "1 | 0 (1: initial IMU state drawn from the init prior around "
                              "the truth; 0: exactly the truth)", "1")
      .Option("perturb-extrinsics", "1 | 0 (0: the initial extrinsic guess is the truth; the "
                                    "priors keep their sigmas)", "1")
      .Option("estimate-extrinsics", "1 | 0 (0: extrinsics held at their initial guess)", "1")
      .Option("duration-s", "override the scenario duration [s]", "")
      .Option("initial-td-ms", "the estimator's initial td guess [ms]", "0")
      .Option("bootstrap", "none | tdicp: each trial starts from TD-ICP on its recording "
                           "(as tdvio_replay --bootstrap tdicp)", "none");
  if (const std::optional<int> exit_code = args.ParseForMain(argc, argv)) return *exit_code;
  tdvio::MonteCarloOptions o = tdvio::MonteCarloDefaults(args.Get("scenario"));
  if (!args.Get("sim-config").empty()) {
    tdvio::sim::ApplySimulationConfigYaml(args.Get("sim-config"), &o.sim);
  }
  if (!args.Get("config").empty()) {
    const tdvio::InitOptions init = o.estimator.init;
    o.estimator = tdvio::LoadEstimatorOptions(args.Get("config"), o.estimator);
    o.estimator.init.mode = init.mode;
  }
  if (!args.Get("mode").empty() && !tdvio::ParseFilterMode(args.Get("mode"), &o.estimator.mode)) {
    throw tdvio::InputError("--mode: expected map, msckf or slam, got '" + args.Get("mode") + "'");
  }
  o.trials = static_cast<int>(args.GetInt("trials"));
  o.first_trial = static_cast<int>(args.GetInt("first-trial"));
  o.trace_dir = args.Get("trace-dir");
  o.seed = static_cast<uint64_t>(args.GetInt("seed"));
  o.threads = static_cast<int>(args.GetInt("threads"));
  if (args.Has("td-ms")) {
    o.fixed_td = true;
    o.fixed_td_s = args.GetDouble("td-ms") * 1e-3;
  }
  if (args.Has("td-sigma-ms")) o.td_sigma_s = args.GetDouble("td-sigma-ms") * 1e-3;
  if (args.Has("ext-rot-deg")) o.extrinsic_rotation_sigma_rad = args.GetDouble("ext-rot-deg") * tdvio::kDegToRad;
  if (args.Has("ext-trans-m")) o.extrinsic_translation_sigma_m = args.GetDouble("ext-trans-m");
  if (args.Has("duration-s")) o.sim.duration_s = args.GetDouble("duration-s");
  o.estimator.estimate_td = args.GetInt("estimate-td") != 0;
  o.perturb_initial_state = args.GetInt("perturb-init") != 0;
  o.perturb_extrinsics = args.GetInt("perturb-extrinsics") != 0;
  if (args.Get("bootstrap") != "none" && args.Get("bootstrap") != "tdicp") {
    throw tdvio::InputError("--bootstrap: expected none or tdicp, got '" + args.Get("bootstrap") + "'");
  }
  o.bootstrap_tdicp = args.Get("bootstrap") == "tdicp";
  o.initial_td_s = 1e-3 * args.GetDouble("initial-td-ms");
  o.estimator.estimate_extrinsics = args.GetInt("estimate-extrinsics") != 0;
  const std::string v = o.validate();
  if (!v.empty()) throw tdvio::InputError("Monte Carlo options: " + v);

  // The output folders before the trials.
  if (!args.Get("out").empty()) tdvio::csv::MakeParentDirectories(args.Get("out"));
  if (!o.trace_dir.empty()) tdvio::csv::MakeDirectories(o.trace_dir);
  const tdvio::MonteCarloSummary s = tdvio::RunMonteCarlo(o);
  tdvio::PrintMonteCarloTable(s, std::cout);
  if (!args.Get("out").empty()) {
    std::ofstream f(args.Get("out"));
    if (!f) throw tdvio::InputError(args.Get("out") + ": cannot open for writing");
    tdvio::WriteMonteCarloJson(s, f);
    std::cout << "wrote " << args.Get("out") << "\n";
  }
  return s.trials_ok == o.trials ? 0 : 4;
}

}  // namespace

int main(int argc, char** argv) {
  return tdvio::GuardedMain("tdvio_montecarlo", [&] { return Run(argc, argv); });
}

// tdvio_tdicp_montecarlo: TD-ICP in the conditions of Kelly & Sukhatme 2010, Table 1
// (ks-board1..3, both variants and the cross-correlation baseline on the same trials).
//   tdvio_tdicp_montecarlo [--sensor imu|wheel|pantilt] [--encoder-sigma-mrad S] [--trials N] [--seed S] [--threads T] [--boards 1,2,3]
//                          [--td-sigma-ms 25] [--rotation-sigma-deg 5] [--max-delay-s D]
//                          [--json FILE]
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>

#include "tdvio/core/constants.h"
#include "tdvio/core/error.h"
#include "core/cli_args.h"
#include "io/csv.h"
#include "eval/tdicp_monte_carlo.h"

int main(int argc, char** argv) {
  tdvio::CliArgs args("tdvio_tdicp_montecarlo");
  args.Option("sensor", "target sensor: imu | wheel (yaw odometry) | pantilt", "imu")
      .Option("encoder-sigma-mrad", "wheel / pan-tilt angle noise [mrad]", "1")
      .Option("trials", "trials per set", "100")
      .Option("seed", "random seed", "1")
      .Option("threads", "worker threads", "1")
      .Option("boards", "comma-separated ks-board numbers", "1,2,3")
      .Option("td-sigma-ms", "sigma of the true delay [ms]", "25")
      .Option("rotation-sigma-deg", "sigma of the initial rotation error per axis [deg]", "5")
      .Option("max-delay-s", "TD-ICP max delay (first search half-window) [s]", "0.2")
      .Option("json", "write the results as JSON to this file", "");
  if (const std::optional<int> exit_code = args.ParseForMain(argc, argv)) return *exit_code;
  return tdvio::GuardedMain(args.program(), [&] {
    tdvio::TdIcpMonteCarloOptions o;
    o.sensor = args.GetChoice("sensor", tdvio::kTdIcpSensorChoices);
    o.encoder_sigma_rad = 1e-3 * args.GetDouble("encoder-sigma-mrad");
    o.trials = static_cast<int>(args.GetInt("trials"));
    o.seed = static_cast<uint64_t>(args.GetInt("seed"));
    o.threads = static_cast<int>(args.GetInt("threads"));
    o.td_sigma_s = 1e-3 * args.GetDouble("td-sigma-ms");
    o.rotation_sigma_rad = args.GetDouble("rotation-sigma-deg") * tdvio::kDegToRad;
    o.calibration.tdicp.max_delay_s = args.GetDouble("max-delay-s");
    o.boards.clear();
    std::stringstream ss(args.Get("boards"));
    std::string item;
    while (std::getline(ss, item, ',')) {
      try {
        o.boards.push_back(std::stoi(item));
      } catch (const std::exception&) {
        throw tdvio::InputError("--boards: expected numbers 1..3 separated by commas, got '" +
                                args.Get("boards") + "'");
      }
    }
    if (!args.Get("json").empty()) tdvio::csv::MakeParentDirectories(args.Get("json"));  // before the trials
    const tdvio::TdIcpMonteCarloSummary s = tdvio::RunTdIcpMonteCarlo(o);
    tdvio::PrintTdIcpMonteCarloTable(s, std::cout);
    if (!args.Get("json").empty()) {
      std::ofstream f(args.Get("json"));
      if (!f) throw tdvio::InputError("cannot write " + args.Get("json"));
      tdvio::WriteTdIcpMonteCarloJson(s, f);
    }
    return 0;
  });
}

// tdvio_lcmlog_summary: what a tdvio_lcm_node published, from an LCM log that lcm-logger
// recorded (src/lcm/recorded_run.h): the live td, estimates and drops, the IMU-rate gaps,
// the last status. A thin program: everything it does is a library call.
#include <iostream>
#include <optional>
#include <string>

#include "tdvio/core/error.h"
#include "core/cli_args.h"
#include "lcm/node_options.h"
#include "lcm/recorded_run.h"

namespace {

int Run(int argc, char** argv) {
  tdvio::CliArgs args("tdvio_lcmlog_summary");
  args.Option("log", "LCM log recorded by lcm-logger", "", true)
      .Option("config", "node config: the channel names under lcm_node.channels", "")
      .Option("json", "also write the summary as JSON here", "");
  if (const std::optional<int> exit_code = args.ParseForMain(argc, argv)) return *exit_code;
  tdvio::LcmChannels channels;
  if (!args.Get("config").empty()) channels = tdvio::LoadLcmNodeConfig(args.Get("config")).node.channels;
  const tdvio::RecordedRun run = tdvio::ReadRecordedRun(args.Get("log"), channels);
  tdvio::PrintRecordedRun(std::cout, run);
  if (!args.Get("json").empty()) tdvio::WriteRecordedRunJson(args.Get("json"), run);
  return run.last ? 0 : 3;
}

}  // namespace

int main(int argc, char** argv) {
  return tdvio::GuardedMain("tdvio_lcmlog_summary", [&] { return Run(argc, argv); });
}

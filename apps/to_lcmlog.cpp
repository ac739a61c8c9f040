// tdvio_to_lcmlog: an EuRoC-layout dataset into an LCM log file (LCM's own log API), so that
// lcm-logplayer plays it to tdvio_lcm_node (src/lcm/log_writer.h): IMU samples and either
// the images (--images) or the pre-tracked features (--features, cam0/features.csv). The
// --corrupt, --imu-burst-* and --imu-gap-* options damage the log on purpose (robustness
// tests). A thin program: everything it does is a library call.
#include <iostream>
#include <optional>
#include <string>

#include "tdvio/core/error.h"
#include "tdvio/io/dataset.h"
#include "core/cli_args.h"
#include "lcm/log_writer.h"
#include "lcm/node_options.h"

namespace {

int Run(int argc, char** argv) {
  tdvio::CliArgs args("tdvio_to_lcmlog");
  args.Option("dataset", "EuRoC-layout dataset folder", "", true)
      .Option("out", "LCM log file to write", "", true)
      .Flag("images", "frames as images (image_t, mono8, from the PNGs)")
      .Flag("features", "frames as pre-tracked features (features_t, cam0/features.csv)")
      .Option("config", "node config: the channel names under lcm_node.channels", "")
      .Option("corrupt", "fraction of messages corrupted (truncated, wrong type, wrong size, "
                         "NaN / bad encoding, in turn)", "0")
      .Option("seed", "seed of the corruption", "1")
      .Option("imu-burst-period-s", "every this many seconds IMU samples arrive in a burst (0: none)", "0")
      .Option("imu-burst-samples", "IMU samples per burst", "20")
      .Option("imu-gap-period-s", "every this many seconds an IMU gap (0: none)", "0")
      .Option("imu-gap-s", "length of each IMU gap [s]", "0.1");
  if (const std::optional<int> exit_code = args.ParseForMain(argc, argv)) return *exit_code;
  if (args.FlagSet("images") == args.FlagSet("features")) {
    throw tdvio::InputError("give exactly one of --images and --features");
  }
  tdvio::LcmLogOptions options;
  options.frames = args.FlagSet("images") ? tdvio::LcmLogOptions::Frames::kImages
                                          : tdvio::LcmLogOptions::Frames::kFeatures;
  if (!args.Get("config").empty()) {
    options.channels = tdvio::LoadLcmNodeConfig(args.Get("config")).node.channels;
  }
  options.damage.corrupt_fraction = args.GetDouble("corrupt");
  const long long seed = args.GetInt("seed");
  if (seed < 0) throw tdvio::InputError("--seed: expected >= 0");
  options.damage.seed = static_cast<uint64_t>(seed);
  options.damage.burst_period_s = args.GetDouble("imu-burst-period-s");
  options.damage.burst_samples = static_cast<int>(args.GetInt("imu-burst-samples"));
  options.damage.gap_period_s = args.GetDouble("imu-gap-period-s");
  options.damage.gap_s = args.GetDouble("imu-gap-s");

  tdvio::DatasetReadOptions read;
  read.read_features = !args.FlagSet("images");
  const tdvio::Dataset dataset = tdvio::ReadDataset(args.Get("dataset"), read);
  for (const std::string& m : dataset.report.messages) std::cerr << "warning: " << m << "\n";
  const tdvio::LcmLogStats s = tdvio::WriteDatasetLcmLog(dataset, args.Get("out"), options);
  std::cout << "wrote " << args.Get("out") << ": " << s.imu_events << " IMU and "
            << s.frame_events << (args.FlagSet("images") ? " image" : " features")
            << " events (" << s.bytes << " bytes), read back " << s.events_read_back
            << " events";
  if (s.frames_without_image > 0) std::cout << "; " << s.frames_without_image << " frames without a readable image left out";
  if (s.corrupted > 0) std::cout << "; " << s.corrupted << " corrupted on purpose";
  if (s.imu_cut > 0) std::cout << "; " << s.imu_cut << " IMU samples cut (gaps)";
  std::cout << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return tdvio::GuardedMain("tdvio_to_lcmlog", [&] { return Run(argc, argv); });
}

// tdvio_sim: simulate one run of a named scenario (optionally overridden by a YAML file)
// and write it in the dataset layout, with its truth and Kalibr files.
//   tdvio_sim --scenario NAME [--config FILE] --seed S --out DIR [--td-ms X]
//             [--render [--image-noise G] [--image-blur-px S] [--supersample N]
//                       [--exposure-ms E [--exposure-samples M]]
//                       [--board-black-gray B] [--board-white-gray W] [--background-gray G]
//                       [--backdrop-m D]]
// Prints the effective config (YAML) first; writes it to DIR/sim_config.yaml too.
// --render (or camera.render: true in the config) also writes mav0/cam0/data/<t_ns>.png
// for every frame, rendered at its true capture time (walls or board layouts only).
#include <chrono>
#include <cstdint>
#include <exception>
#include <iostream>
#include <optional>
#include <string>

#include "tdvio/core/error.h"
#include "tdvio/io/kalibr.h"
#include "core/cli_args.h"
#include "io/csv.h"
#include "sim/landmark_layout.h"
#include "sim/render_scene.h"
#include "sim/scenarios.h"
#include "sim/sim_config_yaml.h"
#include "sim/sim_io.h"
#include "sim/simulator.h"

int main(int argc, char** argv) {
  std::string names;
  for (const std::string& n : tdvio::sim::ScenarioNames()) names += (names.empty() ? "" : ", ") + n;
  tdvio::CliArgs args("tdvio_sim");
  args.Option("scenario", "scenario name (" + names + "); default: 'scenario' key of --config")
      .Option("config", "YAML file overriding the scenario's fields")
      .Option("seed", "random seed (uint64)", "", true)
      .Option("out", "output dataset folder", "", true)
      .Option("td-ms", "true time offset td0 [ms] (t_imu = t_cam + td); overrides the config")
      .Flag("print-only", "print the effective config and exit")
      .Flag("render", "also render mav0/cam0/data/<t_ns>.png (sets camera.render)")
      .Option("image-noise", "rendered images: noise sigma [gray levels]", "2")
      .Option("image-blur-px", "rendered images: Gaussian blur sigma [px]", "0")
      .Option("supersample", "rendered images: samples per pixel and axis", "2")
      .Option("exposure-ms", "rendered images: motion blur over this exposure [ms]", "0")
      .Option("exposure-samples", "rendered images: poses averaged over the exposure", "5")
      .Option("board-black-gray", "rendered board: gray level of its black", "20")
      .Option("board-white-gray", "rendered board: gray level of its white paper", "235")
      .Option("background-gray", "rendered images: gray level where nothing is seen", "100")
      .Option("backdrop-m", "rendered board: a textured wall this far behind it [m]; 0: none",
              "0");
  if (const std::optional<int> exit_code = args.ParseForMain(argc, argv)) return *exit_code;
  return tdvio::GuardedMain(args.program(), [&] {
    tdvio::sim::SimulationConfig config;
    if (args.Has("scenario")) {
      config = tdvio::sim::ScenarioConfig(args.Get("scenario"));
      if (args.Has("config")) tdvio::sim::ApplySimulationConfigYaml(args.Get("config"), &config);
    } else if (args.Has("config")) {
      config = tdvio::sim::LoadSimulationConfig(args.Get("config"));
    } else {
      throw tdvio::InputError("give --scenario NAME or --config FILE (known scenarios: " + names + ")");
    }
    if (args.Has("td-ms")) config.time_offset.td0_s = 1e-3 * args.GetDouble("td-ms");
    if (args.FlagSet("render")) config.camera.render = true;
    tdvio::sim::SceneRenderOptions render_options;
    render_options.image.noise_sigma_gray = args.GetDouble("image-noise");
    render_options.image.blur_sigma_px = args.GetDouble("image-blur-px");
    const long long supersample = args.GetInt("supersample");
    if (supersample < 1 || supersample > 8) throw tdvio::InputError("--supersample: expected 1..8");
    render_options.image.supersample = static_cast<int>(supersample);
    render_options.exposure_s = 1e-3 * args.GetDouble("exposure-ms");
    const long long exposure_samples = args.GetInt("exposure-samples");
    if (exposure_samples < 1 || exposure_samples > 64) {
      throw tdvio::InputError("--exposure-samples: expected 1..64");
    }
    render_options.exposure_samples = static_cast<int>(exposure_samples);
    render_options.board_texture.black_gray = args.GetDouble("board-black-gray");
    render_options.board_texture.white_gray = args.GetDouble("board-white-gray");
    render_options.image.background_gray = args.GetDouble("background-gray");
    render_options.board_backdrop_m = args.GetDouble("backdrop-m");
    if (config.camera.render) {
      const std::string bad = render_options.validate();
      if (!bad.empty()) throw tdvio::InputError("rendering options: " + bad);
      if (config.landmarks.layout == tdvio::sim::LandmarkConfig::Layout::kNone) {
        throw tdvio::InputError("camera.render: scenario '" + config.name +
                                "' has landmarks.layout none; rendering needs walls or board");
      }
    }
    const std::string invalid = config.validate();
    if (!invalid.empty()) throw tdvio::InputError("invalid simulation config: " + invalid);
    const long long seed_ll = args.GetInt("seed");
    if (seed_ll < 0) throw tdvio::InputError("--seed: expected a non-negative integer");
    const std::string yaml = tdvio::sim::SimulationConfigToYaml(config);
    std::cout << "# effective simulation config\n" << yaml;
    if (args.FlagSet("print-only")) return 0;

    const auto t_start = std::chrono::steady_clock::now();
    const tdvio::sim::SimulatedRun run =
        tdvio::sim::Simulate(config, static_cast<uint64_t>(seed_ll));
    const double sim_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
    const std::string out = args.Get("out");
    tdvio::sim::WriteSimulatedRun(out, run);
    if (config.landmarks.layout == tdvio::sim::LandmarkConfig::Layout::kBoard) {
      // The board as a Kalibr target: tdvio_replay --target <out>/aprilgrid.yaml.
      tdvio::WriteKalibrAprilGrid(out + "/aprilgrid.yaml",
                                  tdvio::sim::BoardTarget(config.landmarks));
    }
    tdvio::csv::WriteStringToFile(out + "/sim_config.yaml",
                                  "# seed: " + std::to_string(seed_ll) + "\n" + yaml);
    size_t n_obs = 0;
    for (const auto& f : run.dataset.frames) n_obs += f.features.size();
    std::cout << "# wrote " << out << ": " << run.dataset.imu.size() << " IMU samples, "
              << run.dataset.frames.size() << " frames, " << n_obs << " observations, "
              << run.dataset.landmarks.size() << " landmarks (" << run.truth.landmark_frame
              << " frame); simulated in " << sim_s << " s\n";
    if (config.camera.render) {
      const tdvio::sim::RenderSummary r = tdvio::sim::WriteRenderedImages(
          out, config, run, static_cast<uint64_t>(seed_ll), render_options);
      std::cout << "# rendered " << r.frames << " images (" << config.camera.intrinsics.width_px
                << "x" << config.camera.intrinsics.height_px << ") to " << out
                << "/mav0/cam0/data in " << r.seconds << " s ("
                << (r.seconds > 0 ? r.frames / r.seconds : 0.0) << " frames/s), PNG writing "
                << r.write_seconds << " s\n";
    }
    return 0;
  });
}

// Rendered images of a simulated run (docs/math/simulator.md, "Rendered images"): the scene
// of a scenario's fixed landmark layout (walls: the room's four walls, floor and ceiling with
// seeded procedural textures; board: the AprilGrid), the camera pose of each frame at its
// true capture time, and writing mav0/cam0/data/<t_ns>.png.
#pragma once

#include <cstdint>
#include <string>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "sim/image_renderer.h"
#include "sim/render_textures.h"
#include "sim/sim_config.h"
#include "sim/simulator.h"
#include "sim/trajectory.h"

namespace tdvio {
namespace sim {

struct SceneRenderOptions {
  ImageRenderOptions image;
  ProceduralTextureOptions wall_texture;
  AprilGridTextureOptions board_texture;
  bool floor_and_ceiling = true;  ///< walls layout: also texture the floor and the ceiling
  /// Board layout: a textured wall (wall_texture) parallel to the board, this far behind it
  /// [m], 4 m x 3 m, as clutter around the board; 0 = none (a uniform background).
  double board_backdrop_m = 0.0;
  /// Motion blur: exposure time centred on the capture time [s] (0 = instantaneous), and
  /// the number of poses averaged over it (at the midpoints of equal sub-intervals).
  double exposure_s = 0.0;
  int exposure_samples = 5;

  /// "" when valid, else the reason (names the field).
  std::string validate() const;
};

/// The renderer of config's scene: layout walls -> 4 walls (+ floor and ceiling), textures
/// seeded by `seed` (the same walls as MakeFixedLandmarks: x = room_min/max.x, ...; fronts
/// inward); layout board -> the AprilGrid at BoardPose(config.landmarks). Throws
/// InputError for layout none (nothing to render) or invalid options.
ImageRenderer MakeScenarioRenderer(const SimulationConfig& config, uint64_t seed,
                                   const SceneRenderOptions& options = {});

/// True capture time of frame k in trajectory time [s]: camera.margin_s + k / rate_hz,
/// computed exactly as SimulateCamera does (so stamp + td equals it up to the jitter and
/// the 1 ns rounding of the stamp).
double FrameCaptureTimeS(const SimulationConfig& config, size_t k);

/// T_G_C of frame k at its capture time, with the true T_C_I of the config.
Eigen::Isometry3d FrameCameraPose(const Trajectory& trajectory, const SimulationConfig& config,
                                  size_t k);

/// Noise seed of frame k's image (independent per frame and of the other streams).
uint64_t FrameNoiseSeed(uint64_t seed, size_t k);

/// Renders frame k of a run simulated from (config, seed); of `options` only the exposure
/// fields are used (the renderer holds the rest). Throws InputError when the exposure is
/// invalid or longer than the frame period.
cv::Mat RenderFrame(const ImageRenderer& renderer, const Trajectory& trajectory,
                    const SimulationConfig& config, uint64_t seed, size_t k,
                    const SceneRenderOptions& options = {});

struct RenderSummary {
  size_t frames = 0;
  double seconds = 0.0;  ///< wall time of rendering (PNG writing excluded)
  double write_seconds = 0.0;
};

/// Renders every frame of `run` (simulated from config and seed) and writes
/// DIR/mav0/cam0/data/<t_ns>.png (the names cam0/data.csv gives). Creates the folder.
/// Throws InputError when a file cannot be written or the run does not match the config
/// (frame count).
RenderSummary WriteRenderedImages(const std::string& dir, const SimulationConfig& config,
                                  const SimulatedRun& run, uint64_t seed,
                                  const SceneRenderOptions& options = {});

}  // namespace sim
}  // namespace tdvio

#include "sim/render_scene.h"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <system_error>

#include <opencv2/imgcodecs.hpp>

#include "tdvio/core/error.h"
#include "tdvio/frontend/aprilgrid_target.h"
#include "sim/landmark_layout.h"
#include "sim/random.h"

namespace tdvio {
namespace sim {

namespace {

// Plane frame of a room face: z_P = inward normal n, y_P = up, x_P = y_P x z_P; origin at
// the face's corner of smallest (x_P, y_P).
Eigen::Isometry3d FacePose(const Eigen::Vector3d& center, const Eigen::Vector3d& n,
                           const Eigen::Vector3d& up, const Eigen::Vector2d& size) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d x = up.cross(n);
  T.linear().col(0) = x;
  T.linear().col(1) = up;
  T.linear().col(2) = n;
  T.translation() = center - 0.5 * size.x() * x - 0.5 * size.y() * up;
  return T;
}

}  // namespace

std::string SceneRenderOptions::validate() const {
  std::string why = image.validate();
  if (!why.empty()) return "image: " + why;
  why = wall_texture.validate();
  if (!why.empty()) return "wall_texture: " + why;
  why = board_texture.validate();
  if (!why.empty()) return "board_texture: " + why;
  if (!(std::isfinite(exposure_s) && exposure_s >= 0)) return "exposure_s must be >= 0";
  if (exposure_samples < 1 || exposure_samples > 64) return "exposure_samples must be in 1..64";
  if (!(std::isfinite(board_backdrop_m) && board_backdrop_m >= 0))
    return "board_backdrop_m must be >= 0";
  return "";
}

ImageRenderer MakeScenarioRenderer(const SimulationConfig& config, uint64_t seed,
                                   const SceneRenderOptions& options) {
  const std::string why = options.validate();
  if (!why.empty()) throw InputError("SceneRenderOptions: " + why);
  const LandmarkConfig& lm = config.landmarks;
  ImageRenderer renderer(config.camera.intrinsics, options.image);
  if (lm.layout == LandmarkConfig::Layout::kBoard) {
    const Eigen::Isometry3d T_G_B = BoardPose(lm);
    renderer.AddPlane(MakeAprilGridPlane(BoardTarget(lm), T_G_B, options.board_texture));
    if (options.board_backdrop_m > 0) {
      // The board faces +z_B (the camera's side, landmark_layout.h): the wall behind it
      // faces the same way.
      const Eigen::Vector2d size(4.0, 3.0);
      const Eigen::Vector3d z_B = T_G_B.linear().col(2);
      const Eigen::Vector3d center = lm.board_center_G_m - options.board_backdrop_m * z_B;
      renderer.AddPlane(MakeProceduralPlane(
          FacePose(center, z_B, T_G_B.linear().col(1), size), size,
          options.wall_texture, SplitMix64(seed ^ SplitMix64(2000))));
    }
  } else if (lm.layout == LandmarkConfig::Layout::kWalls) {
    const Eigen::Vector3d lo = lm.room_min_m, hi = lm.room_max_m, c = 0.5 * (lo + hi);
    const Eigen::Vector3d size = hi - lo;
    const Eigen::Vector3d ex = Eigen::Vector3d::UnitX(), ey = Eigen::Vector3d::UnitY(),
                          ez = Eigen::Vector3d::UnitZ();
    struct Face {
      Eigen::Vector3d center, normal, up;
      Eigen::Vector2d size;
    };
    std::vector<Face> faces = {
        {Eigen::Vector3d(lo.x(), c.y(), c.z()), ex, ez, {size.y(), size.z()}},
        {Eigen::Vector3d(hi.x(), c.y(), c.z()), -ex, ez, {size.y(), size.z()}},
        {Eigen::Vector3d(c.x(), lo.y(), c.z()), ey, ez, {size.x(), size.z()}},
        {Eigen::Vector3d(c.x(), hi.y(), c.z()), -ey, ez, {size.x(), size.z()}},
    };
    if (options.floor_and_ceiling) {
      faces.push_back({Eigen::Vector3d(c.x(), c.y(), lo.z()), ez, ey, {size.x(), size.y()}});
      faces.push_back({Eigen::Vector3d(c.x(), c.y(), hi.z()), -ez, ey, {size.x(), size.y()}});
    }
    for (size_t i = 0; i < faces.size(); ++i) {
      const Face& f = faces[i];
      renderer.AddPlane(MakeProceduralPlane(FacePose(f.center, f.normal, f.up, f.size), f.size,
                                            options.wall_texture,
                                            SplitMix64(seed ^ SplitMix64(1000 + i))));
    }
  } else {
    throw InputError("rendering scenario '" + config.name +
                     "': landmarks.layout is 'none'; images can be rendered for the 'walls' "
                     "and 'board' layouts only");
  }
  return renderer;
}

double FrameCaptureTimeS(const SimulationConfig& config, size_t k) {
  // Same expression as SimulateCamera (camera_sim.cpp), bit for bit.
  const double period_s = 1.0 / config.camera.rate_hz;
  return config.camera.margin_s + static_cast<double>(k) * period_s;
}

Eigen::Isometry3d FrameCameraPose(const Trajectory& trajectory, const SimulationConfig& config,
                                  size_t k) {
  Eigen::Isometry3d T_C_I = Eigen::Isometry3d::Identity();
  T_C_I.linear() = config.camera.q_C_I.normalized().toRotationMatrix();
  T_C_I.translation() = config.camera.p_C_I;
  return trajectory.Evaluate(FrameCaptureTimeS(config, k)).T_G_I() * T_C_I.inverse();
}

uint64_t FrameNoiseSeed(uint64_t seed, size_t k) {
  return SplitMix64(seed ^ SplitMix64(0x1000000ULL + static_cast<uint64_t>(k)));
}

cv::Mat RenderFrame(const ImageRenderer& renderer, const Trajectory& trajectory,
                    const SimulationConfig& config, uint64_t seed, size_t k,
                    const SceneRenderOptions& options) {
  const std::string why = options.validate();
  if (!why.empty()) throw InputError("SceneRenderOptions: " + why);
  if (options.exposure_s <= 0 || options.exposure_samples == 1) {
    return renderer.Render(FrameCameraPose(trajectory, config, k), FrameNoiseSeed(seed, k));
  }
  if (options.exposure_s * config.camera.rate_hz > 1.0) {
    throw InputError("SceneRenderOptions: exposure_s (" + std::to_string(options.exposure_s) +
                     " s) is longer than the frame period of '" + config.name + "'");
  }
  Eigen::Isometry3d T_C_I = Eigen::Isometry3d::Identity();
  T_C_I.linear() = config.camera.q_C_I.normalized().toRotationMatrix();
  T_C_I.translation() = config.camera.p_C_I;
  const Eigen::Isometry3d T_I_C = T_C_I.inverse();
  const double c_s = FrameCaptureTimeS(config, k);
  std::vector<Eigen::Isometry3d> poses;
  for (int i = 0; i < options.exposure_samples; ++i) {
    const double t_s =
        c_s + options.exposure_s * ((i + 0.5) / options.exposure_samples - 0.5);
    poses.push_back(trajectory.Evaluate(t_s).T_G_I() * T_I_C);
  }
  return renderer.RenderExposure(poses, FrameNoiseSeed(seed, k));
}

RenderSummary WriteRenderedImages(const std::string& dir, const SimulationConfig& config,
                                  const SimulatedRun& run, uint64_t seed,
                                  const SceneRenderOptions& options) {
  const ImageRenderer renderer = MakeScenarioRenderer(config, seed, options);
  const Trajectory trajectory(config.trajectory);
  if (options.exposure_s * config.camera.rate_hz > 1.0) {
    throw InputError("SceneRenderOptions: exposure_s (" + std::to_string(options.exposure_s) +
                     " s) is longer than the frame period of '" + config.name + "'");
  }
  const std::filesystem::path image_dir = std::filesystem::path(dir) / "mav0" / "cam0" / "data";
  std::error_code ec;
  std::filesystem::create_directories(image_dir, ec);
  if (ec) throw InputError(image_dir.string() + ": cannot create the folder: " + ec.message());
  // Check that the run belongs to the config: the frame count and the first stamp.
  const size_t n = run.dataset.frames.size();
  if (n > 0) {
    const double last_s = FrameCaptureTimeS(config, n - 1);
    if (last_s > config.duration_s - config.camera.margin_s + 1e-6 ||
        FrameCaptureTimeS(config, n) <= config.duration_s - config.camera.margin_s - 1e-6) {
      throw InputError("WriteRenderedImages: the run has " + std::to_string(n) +
                       " frames, which does not match the config '" + config.name + "'");
    }
  }
  RenderSummary summary;
  for (size_t k = 0; k < n; ++k) {
    const CameraFrame& frame = run.dataset.frames[k];
    const auto t0 = std::chrono::steady_clock::now();
    const cv::Mat image = RenderFrame(renderer, trajectory, config, seed, k, options);
    const auto t1 = std::chrono::steady_clock::now();
    const std::string name =
        frame.image_path.empty() ? std::to_string(frame.t_ns) + ".png"
                                 : std::filesystem::path(frame.image_path).filename().string();
    const std::string path = (image_dir / name).string();
    bool ok = false;
    try {
      ok = cv::imwrite(path, image);
    } catch (const cv::Exception& e) {
      throw InputError(path + ": cannot write the image: " + e.what());
    }
    if (!ok) throw InputError(path + ": cannot write the image");
    const auto t2 = std::chrono::steady_clock::now();
    summary.seconds += std::chrono::duration<double>(t1 - t0).count();
    summary.write_seconds += std::chrono::duration<double>(t2 - t1).count();
    ++summary.frames;
  }
  return summary;
}

}  // namespace sim
}  // namespace tdvio

// Textures for the image renderer (image_renderer.h): a seeded procedural texture rich in
// corners (random gray polygons at several scales) for walls and floors, and a Kalibr
// AprilGrid (tag36h11 codes from libapriltag, 2-bit black border, black squares at the tag
// corners) rasterised by exact area coverage. docs/math/simulator.md, "Rendered images".
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "tdvio/frontend/aprilgrid_target.h"
#include "sim/image_renderer.h"

namespace tdvio {
namespace sim {

struct ProceduralTextureOptions {
  double px_per_m = 250.0;
  /// Polygon sizes [m], drawn largest first; each scale s gets coverage * area / s^2 polygons.
  std::vector<double> scales_m = {0.6, 0.25, 0.1, 0.04};
  double coverage = 1.0;
  double min_gray = 15.0, max_gray = 240.0;
  /// Low-amplitude smooth noise added on top [gray levels] and its blur [texels].
  double noise_gray = 4.0;
  double noise_blur_texels = 1.5;

  /// "" when valid, else the reason (names the field).
  std::string validate() const;
};

/// A plane of size_m with a procedural texture, deterministic in `seed`. Throws InputError
/// for invalid options or a plane whose texture would exceed 2^28 texels.
TexturedPlane MakeProceduralPlane(const Eigen::Isometry3d& T_G_P, const Eigen::Vector2d& size_m,
                                  const ProceduralTextureOptions& options, uint64_t seed);

struct AprilGridTextureOptions {
  int texels_per_bit = 12;        ///< texture resolution: texels per code bit
  int black_border_bits = 2;      ///< Kalibr prints 2 (blackTagBorder)
  double margin_ratio = 0.5;      ///< white border beyond the outer squares, x tag size
  bool corner_squares = true;     ///< the small black squares at the tag corners
  double black_gray = 20.0, white_gray = 235.0;

  /// "" when valid, else the reason (names the field).
  std::string validate() const;
};

/// The board as a plane: corners of tag t at AprilGridTarget::Corner(t, k) in B, the tag
/// printed upright (its top row at larger y_B) as libapriltag's tag36h11 code with the given
/// black border; squares of side tag_spacing_ratio * tag_size_m at every tag corner (gaps
/// and outer border); white margin around. T_G_P = T_G_B * T_B_P (P is B shifted to the
/// lower-left corner of the white margin). Throws InputError for an invalid grid or options,
/// or more than 587 tags (the size of tag36h11).
TexturedPlane MakeAprilGridPlane(const AprilGridTarget& grid, const Eigen::Isometry3d& T_G_B,
                                 const AprilGridTextureOptions& options = {});

}  // namespace sim
}  // namespace tdvio

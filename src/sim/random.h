// Seeded random numbers for the simulator, identical on every platform: std::mt19937_64
// (fully specified by the standard) with our own uniform and normal transforms, because
// std::normal_distribution is implementation-defined. Independent streams are derived from
// one seed with SplitMix64, so that changing one noise source leaves the others unchanged.
#pragma once

#include <cstdint>
#include <random>

#include <Eigen/Core>

namespace tdvio {
namespace sim {

/// Stream identifiers; each component of the simulator draws from its own stream.
enum class RngStream : uint64_t {
  kImuNoise = 1,
  kBiasWalk = 2,
  kBiasInit = 3,
  kPixelNoise = 4,
  kJitter = 5,
  kLandmarks = 6,
  kTimeOffset = 7,
};

class SimRng {
 public:
  /// Stream `stream` of seed `seed` (SplitMix64 of seed and stream).
  SimRng(uint64_t seed, RngStream stream);

  /// Uniform in [0, 1) with 53 random bits.
  double Uniform();
  /// Uniform in [lo, hi).
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  /// Standard normal (Marsaglia polar method; the spare value is kept).
  double Normal();
  /// Three independent standard normals.
  Eigen::Vector3d Normal3();
  /// Uniform integer in [0, n), n > 0.
  uint64_t Index(uint64_t n);

 private:
  std::mt19937_64 engine_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

/// SplitMix64 finaliser (Steele, Lea, Flood 2014), used to derive stream seeds.
uint64_t SplitMix64(uint64_t x);

}  // namespace sim
}  // namespace tdvio

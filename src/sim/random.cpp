#include "sim/random.h"

#include <cmath>

namespace tdvio {
namespace sim {

uint64_t SplitMix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

SimRng::SimRng(uint64_t seed, RngStream stream)
    : engine_(SplitMix64(SplitMix64(seed) ^ (static_cast<uint64_t>(stream) * 0xD1B54A32D192ED03ULL))) {}

double SimRng::Uniform() {
  return static_cast<double>(engine_() >> 11) * (1.0 / 9007199254740992.0);  // 2^-53
}

double SimRng::Normal() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  double u, v, s;
  do {
    u = 2.0 * Uniform() - 1.0;
    v = 2.0 * Uniform() - 1.0;
    s = u * u + v * v;
  } while (s >= 1.0 || s == 0.0);
  const double f = std::sqrt(-2.0 * std::log(s) / s);
  spare_ = v * f;
  has_spare_ = true;
  return u * f;
}

Eigen::Vector3d SimRng::Normal3() {
  const double x = Normal();
  const double y = Normal();
  const double z = Normal();
  return Eigen::Vector3d(x, y, z);
}

uint64_t SimRng::Index(uint64_t n) {
  // Rejection to avoid modulo bias.
  const uint64_t limit = (~uint64_t{0}) - (~uint64_t{0}) % n;
  uint64_t r;
  do {
    r = engine_();
  } while (r >= limit);
  return r % n;
}

}  // namespace sim
}  // namespace tdvio

// Random numbers for the tests: tdvio::sim::SimRng, whose output is the same with every
// standard library (std::mt19937_64 and its own uniform / normal transforms), unlike the
// <random> distributions (std::normal_distribution, uniform_*_distribution, std::shuffle),
// whose algorithms are implementation-defined. A statistical assertion therefore sees the same
// draws on every platform. Do not use the <random> distributions in tests.
//
// Draw one value per statement, or through the helpers below: the order in which function
// arguments are evaluated is unspecified, so `Eigen::Vector3d(rng.Normal(), rng.Normal(), ...)`
// is itself platform-dependent.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sim/random.h"

namespace tdvio {
namespace testing {

/// The stream of the tests' generators, apart from the simulator's own streams (RngStream has
/// a fixed underlying type, so this value is valid), so that a test drawing with seed s is not
/// correlated with a simulation it runs with the same seed.
constexpr sim::RngStream kTestStream = static_cast<sim::RngStream>(0x7e57);

/// The tests' generator for `seed`.
inline sim::SimRng TestRng(uint64_t seed) { return sim::SimRng(seed, kTestStream); }

/// N (or n) independent standard normals, drawn in index order.
template <int N>
Eigen::Matrix<double, N, 1> NormalVector(sim::SimRng* rng) {
  Eigen::Matrix<double, N, 1> v;
  for (int i = 0; i < N; ++i) v(i) = rng->Normal();
  return v;
}
inline Eigen::VectorXd NormalVector(sim::SimRng* rng, int n) {
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v(i) = rng->Normal();
  return v;
}

/// A direction uniform on the unit sphere.
inline Eigen::Vector3d RandomUnitVector(sim::SimRng* rng) { return rng->Normal3().normalized(); }

/// A rotation uniform on SO(3) (a normalised 4-vector of standard normals, w x y z).
inline Eigen::Quaterniond RandomQuaternion(sim::SimRng* rng) {
  const Eigen::Vector4d v = NormalVector<4>(rng);
  return Eigen::Quaterniond(v(0), v(1), v(2), v(3)).normalized();
}

/// Uniform integer in [lo, hi] (hi >= lo).
inline int64_t UniformInt(sim::SimRng* rng, int64_t lo, int64_t hi) {
  return lo + static_cast<int64_t>(rng->Index(static_cast<uint64_t>(hi - lo) + 1));
}

/// Fisher-Yates shuffle (std::shuffle's use of the generator is unspecified).
template <typename T>
void Shuffle(std::vector<T>* v, sim::SimRng* rng) {
  for (size_t i = v->size(); i > 1; --i) std::swap((*v)[i - 1], (*v)[rng->Index(i)]);
}

}  // namespace testing
}  // namespace tdvio

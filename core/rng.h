// Seeded random numbers. No global generator: whoever needs randomness (init, dropout, data
// order) is handed an Rng, so two runs with the same seed give the same numbers.
#pragma once

#include <cstdint>
#include <random>

namespace transteleop {

class Rng {
 public:
  explicit Rng(uint64_t seed) : engine_(seed) {}
  // N(mean, stddev).
  double normal(double mean, double stddev) {
    return mean + stddev * std::normal_distribution<double>(0.0, 1.0)(engine_);
  }
  // U[lo, hi).
  double uniform(double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(engine_);
  }
  // Integer in [0, n).
  uint64_t index(uint64_t n) { return std::uniform_int_distribution<uint64_t>(0, n - 1)(engine_); }
  bool bernoulli(double p) { return uniform(0.0, 1.0) < p; }
  uint64_t next_u64() { return engine_(); }
  // The engine, for saving and restoring its state (operator<< / >>, as text).
  std::mt19937_64& engine() { return engine_; }
  const std::mt19937_64& engine() const { return engine_; }

 private:
  std::mt19937_64 engine_;
};

}  // namespace transteleop

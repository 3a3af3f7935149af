// Deterministic random numbers for the Env: std::mt19937_64 (its output sequence is fixed by
// the C++ standard) and a hand-written Box–Muller normal, because std::normal_distribution's
// algorithm differs between standard libraries. Same seed ⇒ same numbers on every platform.
#pragma once

#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>

namespace atom::env {

class Rng {
 public:
  explicit Rng(std::uint64_t seed = 0) : engine_(seed) {}

  void Seed(std::uint64_t seed) {
    engine_.seed(seed);
    has_spare_ = false;
  }

  // Uniform in (0, 1): 53 random bits, never 0 (safe for log).
  double Uniform() { return (static_cast<double>(engine_() >> 11) + 0.5) * 0x1.0p-53; }

  // Standard normal N(0, 1) by Box–Muller; the second value of each pair is kept.
  double Normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double r = std::sqrt(-2.0 * std::log(Uniform()));
    const double phi = 2.0 * std::numbers::pi * Uniform();
    spare_ = r * std::sin(phi);
    has_spare_ = true;
    return r * std::cos(phi);
  }

 private:
  std::mt19937_64 engine_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace atom::env

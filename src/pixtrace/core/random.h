// Deterministic random numbers: counter-based hashing and the Halton sequence.
#pragma once

#include <cstdint>

#include "pixtrace/core/math.h"

namespace pixtrace {

/// A strong 64-bit mix (splitmix64 finaliser).
inline uint64_t mix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

/// Hash of several integers, used to seed per-pixel, per-sample streams independently of threads.
inline uint64_t hashCombine(uint64_t seed, uint64_t a, uint64_t b = 0, uint64_t c = 0, uint64_t d = 0) {
  uint64_t h = mix64(seed);
  h = mix64(h ^ a);
  h = mix64(h ^ b);
  h = mix64(h ^ c);
  return mix64(h ^ d);
}

/// A uniform float in [0,1) from 64 random bits.
inline float toUnitFloat(uint64_t bits) { return static_cast<float>(bits >> 40) * (1.0f / 16777216.0f); }

/// A small counter-based generator: deterministic given its seed.
class Rng {
 public:
  explicit Rng(uint64_t seed) : state_(seed) {}
  float uniform() { return toUnitFloat(mix64(state_++)); }
  uint64_t bits() { return mix64(state_++); }

 private:
  uint64_t state_;
};

/// Radical inverse of i in the given prime base (Halton coordinate).
inline float radicalInverse(uint32_t i, uint32_t base) {
  double inv = 1.0 / base, f = inv, r = 0;
  while (i > 0) {
    r += f * (i % base);
    i /= base;
    f *= inv;
  }
  return static_cast<float>(r);
}

}  // namespace pixtrace

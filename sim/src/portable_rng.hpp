// The random numbers of limbwave (not installed): splitmix64 with hand-written distributions, so
// that a seeded draw or a seeded noisy trial gives the same numbers with every standard library
// (std::normal_distribution and std::uniform_real_distribution are implementation-defined: the
// same engine gives other numbers under libc++ than under libstdc++).
#pragma once

#include <cmath>
#include <cstdint>

namespace limbwave::sim {

/// One step of splitmix64 (Steele, Lea and Flood 2014): advances `state`, returns the next number.
inline uint64_t splitmix_step(uint64_t& state) {
  uint64_t z = (state += 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

struct Rng {
  uint64_t state;
  uint64_t next() { return splitmix_step(state); }
  double uniform01() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }  // [0, 1)
  double normal() {  // Box–Muller; always consumes two numbers
    const double u1 = static_cast<double>((next() >> 11) + 1) * 0x1.0p-53;  // (0, 1]
    const double u2 = uniform01();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
  }
};

}  // namespace limbwave::sim

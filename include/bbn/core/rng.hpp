#pragma once
// Seeded, splittable random numbers. Every random draw in bbn comes from one of these, so the same
// seed gives the same output; per-cell streams (stream()) make parallel runs independent of the
// number of threads.
#include <cstdint>

namespace bbn {

/// SplitMix64 finaliser: a good 64-bit mix, used to derive independent stream seeds.
constexpr std::uint64_t mix64(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

/// xoshiro256** (Blackman and Vigna): fast, small state, excellent statistical quality.
class Rng {
 public:
  explicit Rng(std::uint64_t seed = 1) {
    std::uint64_t z = seed;
    for (auto& w : s_) w = z = mix64(z);
  }
  /// An independent stream for (seed, a, b, c): used per cell and per round.
  static Rng stream(std::uint64_t seed, std::uint64_t a, std::uint64_t b = 0, std::uint64_t c = 0) {
    return Rng(mix64(mix64(mix64(seed ^ 0x5bd1e995ULL) ^ a) ^ (b * 0x9e3779b97f4a7c15ULL)) ^ c);
  }

  std::uint64_t next() {
    const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }
  /// Uniform in [0, 1).
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  /// Uniform integer in [0, n).
  std::uint64_t below(std::uint64_t n) {
    __extension__ using u128 = unsigned __int128;
    return static_cast<std::uint64_t>((static_cast<u128>(next()) * n) >> 64);
  }

  // UniformRandomBitGenerator, for std::shuffle.
  using result_type = std::uint64_t;
  static constexpr result_type min() { return 0; }
  static constexpr result_type max() { return ~result_type{0}; }
  result_type operator()() { return next(); }

 private:
  static constexpr std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::uint64_t s_[4];
};

/// wyrand (Wang Yi): a one-word state and one 64×64→128 multiply per draw, so a fresh stream per
/// grid tile and round costs nothing. Passes BigCrush and PractRand; used in the hot loops, where
/// streams are short and seeded through mix64.
class SplitMix {
 public:
  explicit SplitMix(std::uint64_t seed) : s_(seed) {}
  static SplitMix stream(std::uint64_t seed, std::uint64_t a, std::uint64_t b = 0) {
    return SplitMix(mix64(seed ^ mix64(a * 0x9e3779b97f4a7c15ULL + b)));
  }
  std::uint64_t next() {
    __extension__ using u128 = unsigned __int128;
    s_ += 0xa0761d6478bd642fULL;
    const u128 m = static_cast<u128>(s_) * (s_ ^ 0xe7037ed1a0b428dbULL);
    return static_cast<std::uint64_t>(m >> 64) ^ static_cast<std::uint64_t>(m);
  }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  std::uint64_t below(std::uint64_t n) {
    __extension__ using u128 = unsigned __int128;
    return static_cast<std::uint64_t>((static_cast<u128>(next()) * n) >> 64);
  }

 private:
  std::uint64_t s_;
};

}  // namespace bbn

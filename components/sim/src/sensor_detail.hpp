// Internal helpers of the simulator's libraries: parameter checks and portable random variates.
// Not installed; not part of the public API.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace cornfusion::sim::detail {

[[noreturn]] inline void throw_bad_param(const char* owner, const char* name, const std::string& must, double value) {
  std::ostringstream os;
  os << owner << "." << name << " " << must << ", got " << value;
  throw std::invalid_argument(os.str());
}

inline void require_finite(const char* owner, const char* name, double v) {
  if (!std::isfinite(v)) throw_bad_param(owner, name, "must be finite", v);
}
inline void require_positive(const char* owner, const char* name, double v) {
  if (!(std::isfinite(v) && v > 0.0)) throw_bad_param(owner, name, "must be > 0", v);
}
inline void require_non_negative(const char* owner, const char* name, double v) {
  if (!(std::isfinite(v) && v >= 0.0)) throw_bad_param(owner, name, "must be >= 0", v);
}
inline void require_probability(const char* owner, const char* name, double v) {
  if (!(std::isfinite(v) && v >= 0.0 && v <= 1.0)) throw_bad_param(owner, name, "must be in [0, 1]", v);
}
inline void require_open_range(const char* owner, const char* name, double v, double lo, double hi) {
  if (!(std::isfinite(v) && v > lo && v < hi)) {
    std::ostringstream must;
    must << "must be in (" << lo << ", " << hi << ")";
    throw_bad_param(owner, name, must.str(), v);
  }
}

// The standard distributions' algorithms are implementation-defined; these are not, so a seed gives
// the same numbers with any standard library (std::mt19937_64 itself is fully specified).

/// Uniform in [0, 1) with 53 random bits, from any 64-bit engine.
template <class Engine>
double uniform01(Engine& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

/// xoshiro256** (Blackman & Vigna): a small, fast 64-bit engine for per-pixel draws, seeded from
/// one draw of the caller's engine through splitmix64, so the caller's rng still fixes everything.
class FastRng {
 public:
  explicit FastRng(uint64_t seed) {
    for (uint64_t& w : s_) {
      seed += 0x9E3779B97F4A7C15ULL;
      uint64_t z = seed;
      z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
      z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
      w = z ^ (z >> 31);
    }
  }
  uint64_t operator()() {
    const uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }

 private:
  static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  uint64_t s_[4]{};
};

/// Standard normal variates by Marsaglia's polar method, caching the second of each pair.
template <class Engine>
class NormalSampler {
 public:
  explicit NormalSampler(Engine& rng) : rng_(rng) {}
  double operator()() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double x = 0.0, y = 0.0, r2 = 0.0;
    do {
      x = 2.0 * uniform01(rng_) - 1.0;
      y = 2.0 * uniform01(rng_) - 1.0;
      r2 = x * x + y * y;
    } while (r2 >= 1.0 || r2 == 0.0);
    const double f = std::sqrt(-2.0 * std::log(r2) / r2);
    spare_ = y * f;
    has_spare_ = true;
    return x * f;
  }

 private:
  Engine& rng_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

/// A cheap approximately normal variate (Irwin-Hall sum of four 16-bit uniforms from one draw),
/// zero mean and unit variance, bounded by +-2*sqrt(3). For image noise where tails do not matter.
template <class Engine>
float approx_normal(Engine& rng) {
  const uint64_t r = rng();
  const uint32_t s = static_cast<uint32_t>(r & 0xFFFFu) + static_cast<uint32_t>((r >> 16) & 0xFFFFu) +
                     static_cast<uint32_t>((r >> 32) & 0xFFFFu) + static_cast<uint32_t>(r >> 48);
  // mean 4 * 32767.5, variance 4 * (65536^2 - 1) / 12
  constexpr float kMean = 131070.0f;
  constexpr float kInvStd = 1.0f / 37837.23f;
  return (static_cast<float>(s) - kMean) * kInvStd;
}

/// A fast standard normal variate for per-pixel noise: the 4096 quantiles Phi^-1((i + 0.5) / 4096),
/// rescaled to unit variance, picked by 12 random bits (tails cut at 3.7 sigma; mean 0, variance 1).
const float* normal_quantile_table();
template <class Engine>
float table_normal(Engine& rng) {
  return normal_quantile_table()[rng() >> 52];
}

/// splitmix64 (Steele, Lea, Flood 2014): a 64-bit mix, for well-spread seeds of independent streams.
inline uint64_t splitmix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

/// A 32-bit integer hash (for deterministic textures, no RNG state).
inline uint32_t hash_u32(uint32_t x) {
  x ^= x >> 16;
  x *= 0x7feb352dU;
  x ^= x >> 15;
  x *= 0x846ca68bU;
  x ^= x >> 16;
  return x;
}

constexpr double kPi = 3.14159265358979323846;

inline const float* normal_quantile_table() {
  static const std::vector<float> table = [] {
    constexpr int kN = 4096;
    std::vector<double> q(kN);
    for (int i = 0; i < kN; ++i) {
      const double p = (i + 0.5) / kN;
      double lo = -10.0, hi = 10.0;  // bisection on Phi(x) = erfc(-x / sqrt 2) / 2
      for (int it = 0; it < 80; ++it) {
        const double mid = 0.5 * (lo + hi);
        (0.5 * std::erfc(-mid / std::sqrt(2.0)) < p ? lo : hi) = mid;
      }
      q[static_cast<std::size_t>(i)] = 0.5 * (lo + hi);
    }
    double var = 0.0;
    for (double x : q) var += x * x;
    var /= kN;
    std::vector<float> t(kN);
    for (std::size_t i = 0; i < t.size(); ++i) t[i] = static_cast<float>(q[i] / std::sqrt(var));
    return t;
  }();
  return table.data();
}
constexpr double deg_to_rad(double deg) { return deg * kPi / 180.0; }

}  // namespace cornfusion::sim::detail

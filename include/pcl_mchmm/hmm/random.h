#pragma once

/** \file random.h
 * \brief Platform-independent random transforms on top of std::mt19937_64.
 *
 * std::mt19937_64 itself is fully specified by the standard, but
 * std::uniform_real_distribution and std::normal_distribution are not (their outputs
 * differ between libstdc++, libc++ and MSVC). These helpers derive uniforms and normals
 * from the raw 64-bit output with fixed formulas, so seeded results are identical on
 * every platform.
 */

#include <cmath>
#include <cstdint>
#include <random>

namespace pcl_mchmm {
namespace hmm {

/** \brief SplitMix64 finaliser: a bijective 64-bit mix, used to derive independent
 * seeds. */
inline std::uint64_t
mixSeed (std::uint64_t x)
{
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

/** \brief Seed derived from a base seed and a stream index (e.g. restart number). */
inline std::uint64_t
deriveSeed (std::uint64_t base, std::uint64_t stream)
{
  return mixSeed (mixSeed (base) ^ (stream * 0xD1B54A32D192ED03ULL + 1ULL));
}

/** \brief Uniform in [0, 1) with 53 random bits: (x >> 11) * 2^-53. */
inline double
uniform01 (std::mt19937_64& rng)
{
  return static_cast<double> (rng() >> 11) * 0x1.0p-53;
}

/** \brief Uniform integer in [0, n) (n >= 1), by rejection so that it is exactly
 * uniform. */
inline std::uint64_t
uniformIndex (std::mt19937_64& rng, std::uint64_t n)
{
  // Reject the top partial block of 2^64 mod n values.
  const std::uint64_t limit = (~std::uint64_t{0}) - ((~std::uint64_t{0}) % n + 1) % n;
  std::uint64_t x = rng();
  while (x > limit)
    x = rng();
  return x % n;
}

/** \brief Standard normal by the Box-Muller transform of two uniform01 draws (one
 * normal per call; the second Box-Muller output is discarded so that the stream
 * position never depends on state). */
inline double
standardNormal (std::mt19937_64& rng)
{
  const double u1 = 1.0 - uniform01 (rng); // (0, 1]: log is finite
  const double u2 = uniform01 (rng);
  return std::sqrt (-2.0 * std::log (u1)) * std::cos (6.283185307179586476925 * u2);
}

} // namespace hmm
} // namespace pcl_mchmm

// Randomness comes from one seeded generator handed down (architecture.md, "Randomness").
// std::mt19937_64 is specified bit-exactly by the standard; the distributions of <random> are not
// (libstdc++ and libc++ differ), so the few distributions we need are written here: the same seed
// gives the same result on every platform.
#pragma once

#include <cstdint>
#include <random>

namespace dc3dcd {

using Rng = std::mt19937_64;

// Default seed of every command (logged with every output).
constexpr std::uint64_t kDefaultSeed = 20230101;

// A well-mixed seed for an independent stream (splitmix64), e.g. per worker, per epoch, per tile.
std::uint64_t deriveSeed(std::uint64_t seed, std::uint64_t stream);

// Uniform in [0, 1).
double uniform01(Rng& rng);
// Uniform integer in [0, n), n > 0, without modulo bias.
std::uint64_t uniformIndex(Rng& rng, std::uint64_t n);
// Standard normal (Box–Muller; consumes two draws).
double standardNormal(Rng& rng);

}  // namespace dc3dcd

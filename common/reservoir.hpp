#pragma once
// Uniform reservoir sampling of one item from a stream, with the SplitMix64 generator (integer
// arithmetic only: the same draws on every platform). The calibration of the plausible sets and
// of the tubes draws one window or plan per episode and cell this way.
#include <cstdint>

namespace dtmr {

// The next output of SplitMix64; advances `state`.
inline std::uint64_t SplitMix64(std::uint64_t* state) {
  std::uint64_t z = (*state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// Whether the `seen`-th item of a stream (1-based) replaces the one kept so far: with probability
// 1 / seen, so that the item kept at the end is uniform over the stream.
inline bool ReservoirKeeps(std::uint64_t* state, std::uint64_t seen) {
  return SplitMix64(state) % seen == 0;
}

}  // namespace dtmr

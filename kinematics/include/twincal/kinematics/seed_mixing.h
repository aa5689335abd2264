// SPDX-License-Identifier: MIT
// Seed derivation shared by every module: the SplitMix64 finaliser (Steele, Lea and Flood
// 2014) maps a seed (or a seed combined with a stream tag) to a well-mixed 64-bit value, so
// that streams derived from one user seed are independent and the same on every platform.
#pragma once

#include <cstdint>

namespace twincal::kinematics {

/// SplitMix64 of x: a bijection on 64-bit integers with full avalanche.
constexpr std::uint64_t MixSeed(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

}  // namespace twincal::kinematics

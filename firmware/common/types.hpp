// Small value types shared across the firmware: six-axis wrench and Cartesian pose.
#pragma once

#include <array>
#include <cstdint>

#include "firmware/fixed/fixed.hpp"

namespace bf {

using fx::q16;
using fx::q30;

// Force (N) and torque (N*m), Q15.16: [Fx, Fy, Fz, Tx, Ty, Tz].
struct Wrench6 {
  std::array<q16, 6> v{};
  constexpr q16& operator[](std::size_t i) { return v[i]; }
  constexpr const q16& operator[](std::size_t i) const { return v[i]; }
  friend constexpr bool operator==(const Wrench6&, const Wrench6&) = default;
};

// KUKA Cartesian pose: X, Y, Z in mm; A, B, C in degrees (A about Z, then B about Y, then C about X).
struct Pose6 {
  q16 x{}, y{}, z{}, a{}, b{}, c{};
  friend constexpr bool operator==(const Pose6&, const Pose6&) = default;
};

// 3x3 rotation matrix, Q1.30 entries (|r| <= 1).
struct Rot3 {
  std::array<std::array<q30, 3>, 3> m{};
};

}  // namespace bf

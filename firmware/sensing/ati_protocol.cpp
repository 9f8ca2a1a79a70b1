#include "firmware/sensing/ati_protocol.hpp"

namespace bf::sensing::ati {

// Factors from the exact definitions (1 lbf = 4.4482216152605 N, 1 kgf = 9.80665 N, 1 in =
// 0.0254 m), truncated to 10 significant digits: the relative error (< 1e-9) is far below the
// 24-bit float32 matrix entries these scale.
UnitFactor force_unit_to_newton(std::uint8_t code) {
  switch (code) {
    case 1: return {4'448'221'615u, 1'000'000'000u};  // lbf
    case 2: return {1u, 1u};                          // N
    case 3: return {4'448'221'615u, 1'000'000u};      // klbf
    case 4: return {1000u, 1u};                       // kN
    case 5: return {980'665u, 100'000u};              // kgf
    case 6: return {980'665u, 100'000'000u};          // gf
    default: return {0u, 0u};
  }
}

UnitFactor torque_unit_to_newton_metre(std::uint8_t code) {
  switch (code) {
    case 1: return {112'984'829u, 1'000'000'000u};    // lbf-in = 4.4482216152605 * 0.0254
    case 2: return {1'355'817'948u, 1'000'000'000u};  // lbf-ft = 4.4482216152605 * 0.3048
    case 3: return {1u, 1u};                          // N-m
    case 4: return {1u, 1000u};                       // N-mm
    case 5: return {980'665u, 10'000'000u};           // kgf-cm
    case 6: return {1000u, 1u};                       // kN-m
    default: return {0u, 0u};
  }
}

}  // namespace bf::sensing::ati

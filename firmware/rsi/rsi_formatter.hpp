// Writes the sensor's reply: <Sen Type="ImFree"><RKorr X=".." Y=".." Z=".." A=".." B=".." C=".."/>
// [<AK A1=".." .. A6=".."/>][<Stop>1</Stop>]<IPOC>token</IPOC></Sen>, no whitespace (as RSI 3
// peers write it). Values are fixed-point decimals with 4 places (rsi_number.hpp: rounded to
// nearest, no exponent, never "-0.0000"). The IPOC token is echoed verbatim.
// Bounded: returns the length written, or 0 (nothing usable) when the buffer is too small or the
// Type string is not a safe XML attribute value.
#pragma once

#include <array>
#include <cstddef>
#include <span>
#include <string_view>

#include "firmware/rsi/rsi_packet.hpp"

namespace bf::rsi {

// The <Sen Type> string; it must equal SENTYPE in the robot's ethernet config.
inline constexpr std::size_t kMaxSenType = 31;
struct SenType {
  std::array<char, kMaxSenType> text{'I', 'm', 'F', 'r', 'e', 'e'};
  std::uint8_t len = 6;
  constexpr std::string_view view() const { return {text.data(), len}; }
  // Letters, digits, '_' and '-' only, 1..31 characters; false (unchanged) otherwise.
  constexpr bool set(std::string_view s) {
    if (s.empty() || s.size() > kMaxSenType) return false;
    for (char c : s)
      if (!((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-'))
        return false;
    for (std::size_t i = 0; i < s.size(); ++i) text[i] = s[i];
    len = static_cast<std::uint8_t>(s.size());
    return true;
  }
};

struct SenReply {
  Pose6 rkorr{};         // RELATIVE mode: this cycle's increment (mm, deg)
  bool rkorr_enabled = true;
  bool ak_enabled = false;
  Axes6 ak{};            // joint correction (deg), when configured on the robot
  bool stop = false;     // <Stop>1</Stop>: ends the RSI motion
};

// Worst case: type 31 + 12 values of 11 chars + names + IPOC 24 < 400 bytes.
inline constexpr std::size_t kMaxReply = 512;

std::size_t format_sen(const SenType& type, const SenReply& r, const Ipoc& ipoc, std::span<char> out);

}  // namespace bf::rsi

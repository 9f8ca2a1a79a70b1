// Packets written by hand from docs/rsi.md (the robot's side, RSI 3 style: no whitespace), shared
// by the firmware and host RSI tests.
#pragma once

#include <string_view>

namespace bf::rsi::test_packets {

// Everything a SEND section can hold, in the order KUKA's templates list it.
inline constexpr std::string_view kFull =
    "<Rob Type=\"KUKA\"><RIst X=\"445.5000\" Y=\"-12.3456\" Z=\"850.0000\" A=\"-179.9990\" B=\"0.0010\" "
    "C=\"179.5000\"/><RSol X=\"445.5000\" Y=\"-12.3400\" Z=\"850.0100\" A=\"-179.9990\" B=\"0.0010\" "
    "C=\"179.5000\"/><AIPos A1=\"0.0000\" A2=\"-90.0000\" A3=\"90.0000\" A4=\"0.0000\" A5=\"90.0000\" "
    "A6=\"-345.1234\"/><ASPos A1=\"0.0000\" A2=\"-90.0000\" A3=\"90.0000\" A4=\"0.0000\" A5=\"90.0000\" "
    "A6=\"-345.1234\"/><EIPos E1=\"1500.5\" E2=\"0.0\" E3=\"0.0\" E4=\"0.0\" E5=\"0.0\" E6=\"0.0\"/>"
    "<Delay D=\"3\"/><IPOC>4208862</IPOC></Rob>";

// The smallest useful packet: actual pose and IPOC.
inline constexpr std::string_view kMinimal =
    "<Rob Type=\"KUKA\"><RIst X=\"0.00000\" Y=\"0.00000\" Z=\"6.4\" A=\"0.0\" B=\"90.0\" C=\"0.0\"/>"
    "<IPOC>123</IPOC></Rob>";

// Old RSI spelling (TYPE) and extra elements a KR C2/KR C4 config may send (Tech, digital I/O).
inline constexpr std::string_view kOldStyle =
    "<Rob TYPE=\"KUKA\"><RIst X=\"1.0\" Y=\"2.0\" Z=\"3.0\" A=\"4.0\" B=\"5.0\" C=\"6.0\"/>"
    "<Tech C11=\"0\" C12=\"0\" T21=\"1.5\"/><DiL>0</DiL><Digout o1=\"0\" o2=\"1\"/>"
    "<IPOC>99</IPOC></Rob>";

// Old RSI (<= 2.3) opens with a short, nearly empty packet.
inline constexpr std::string_view kOldFirst = "<Rob TYPE=\"KUKA\"></Rob>";

}  // namespace bf::rsi::test_packets

// What the kernel knows about a CAN interface, over rtnetlink (RTM_GETLINK), as `ip -details
// link show` prints it: up/down, link kind ("can" for a controller, "vcan"), and for real
// controllers the bus state, TEC/REC and bit rate. Error frames only report transitions, so
// SocketCanPort::open() seeds its CanStatus from here: a bus already off or error-passive when the
// daemon starts is reported, not missed. vcan has no controller: has_controller stays false.
#pragma once

#include <cstdint>
#include <string>

#include "hal/can.hpp"

namespace bf::hal {

struct CanLinkInfo {
  bool found = false;           // the interface exists
  bool up = false;              // IFF_UP
  std::string kind;             // IFLA_INFO_KIND: "can", "vcan", ... ("" when none)
  bool has_controller = false;  // IFLA_CAN_STATE present
  CanBusState state = CanBusState::ErrorActive;
  bool stopped = false;         // CAN_STATE_STOPPED / SLEEPING (interface down)
  bool has_counters = false;    // IFLA_CAN_BERR_COUNTER present
  std::uint16_t tec = 0, rec = 0;
  std::uint32_t bitrate = 0;    // IFLA_CAN_BITTIMING, 0 when unknown
};

// False with `error` set when the query itself failed (no netlink socket, no such interface).
bool query_can_link(const std::string& ifname, CanLinkInfo& out, std::string& error);

}  // namespace bf::hal

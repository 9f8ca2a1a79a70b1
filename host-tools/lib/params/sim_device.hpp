// The coprocessor's CANopen node in-process, for `beltforce param --sim` and the host tests:
// the real firmware ParamNode on a hal/virtual CAN bus, driven by a virtual clock that advances
// while the client waits. The cell behind it is the real state machine (firmware/app) without a
// plant: commands are accepted or refused exactly as on the device, but no contact ever happens
// and the telemetry forces stay 0. Saves go to a file (hal/linux FileParamStore) when a path is
// given, so `--sim --store FILE` keeps its parameters between invocations; else to memory.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "firmware/app/cell_state_machine.hpp"
#include "firmware/params/param_node.hpp"
#include "hal/linux/file_param_store.hpp"
#include "hal/virtual/virtual_can.hpp"
#include "hal/virtual/virtual_clock.hpp"
#include "hal/virtual/virtual_param_store.hpp"
#include "host-tools/lib/params/can_link.hpp"

namespace bf::params::host {

// Either store, behind one type the node's template accepts.
struct SimStore {
  std::optional<hal::FileParamStore> file;
  hal::VirtualParamStore memory;
  std::int32_t load(std::span<std::uint8_t> out) const { return file ? file->load(out) : memory.load(out); }
  hal::IoResult save(std::span<const std::uint8_t> rec) { return file ? file->save(rec) : memory.save(rec); }
};

struct SimCell {
  app::StateMachine sm;
  FaultLog log;
  bool command(const app::Command& c);
  CellStatus status();
};

class SimDevice : public CanLink {
 public:
  explicit SimDevice(const std::string& store_path = "");

  void send(const hal::CanFrame& f) override;
  bool receive(hal::CanFrame& f, int timeout_ms) override;  // advances the virtual clock 1 ms per step
  std::uint64_t now_ms() const override { return clock_.now_ns() / 1000000u; }

  using Node = ParamNode<hal::VirtualCanPort, SimStore, SimCell>;
  Node& node() { return *node_; }
  SimCell& cell() { return cell_; }
  SimStore& store() { return store_; }
  hal::VirtualClock& clock() { return clock_; }
  // Runs the node for `ms` milliseconds of virtual time (frames it sends queue for receive()).
  void run_ms(int ms);
  // Pace the virtual clock to the wall clock (for `watch`): each virtual millisecond takes a real one.
  void set_realtime(bool on) { realtime_ = on; }

 private:
  void poll();

  hal::VirtualCanBus bus_;
  hal::VirtualCanPort* dev_port_ = nullptr;
  hal::VirtualCanPort* client_port_ = nullptr;
  hal::VirtualClock clock_;
  SimStore store_;
  SimCell cell_;
  std::unique_ptr<Node> node_;
  bool realtime_ = false;
};

}  // namespace bf::params::host

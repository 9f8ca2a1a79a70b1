#include "host-tools/lib/params/sim_device.hpp"

#include <chrono>
#include <thread>

namespace bf::params::host {

bool SimCell::command(const app::Command& c) {
  app::CellEvent ev{};
  switch (c.kind) {
    case app::CommandKind::Enable: ev = c.value.raw() != 0 ? app::CellEvent::EnableOn : app::CellEvent::EnableOff; break;
    case app::CommandKind::Approach: ev = app::CellEvent::Approach; break;
    case app::CommandKind::Retract: ev = app::CellEvent::Retract; break;
    case app::CommandKind::Reset: ev = app::CellEvent::Reset; break;
    case app::CommandKind::Tare: ev = app::CellEvent::Tare; break;
    case app::CommandKind::ForgetPath: return true;  // nothing learnt on a parameter-only device
    default: return false;
  }
  return app::dispatch(sm, ev).accepted;
}

CellStatus SimCell::status() {
  CellStatus s;
  s.state = sm.state;
  s.correcting = app::correcting(sm);
  s.latched = log.latched();
  s.faults = &log;
  return s;
}

SimDevice::SimDevice(const std::string& store_path) {
  dev_port_ = bus_.attach();
  client_port_ = bus_.attach();
  if (!store_path.empty()) store_.file.emplace(store_path);
  node_ = std::make_unique<Node>(*dev_port_, store_, cell_);
  node_->boot(clock_.now_ns());
  poll();
}

void SimDevice::send(const hal::CanFrame& f) {
  (void)client_port_->send(f);
  poll();
}

void SimDevice::poll() {
  node_->poll(clock_.now_ns());
  (void)dev_port_->set_filters(node_->filters());  // as a board does after a (re)boot: the node ID may change
}

bool SimDevice::receive(hal::CanFrame& f, int timeout_ms) {
  for (int t = 0; t <= timeout_ms; ++t) {
    if (client_port_->receive(f) == hal::IoResult::Ok) return true;
    if (realtime_) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    clock_.advance_us(1000);
    poll();
  }
  return false;
}

void SimDevice::run_ms(int ms) {
  for (int t = 0; t < ms; ++t) {
    clock_.advance_us(1000);
    poll();
  }
}

}  // namespace bf::params::host

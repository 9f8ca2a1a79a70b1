// Error-frame decoding needs no socket: these run everywhere (the vcan suite checks the same
// decoding end to end with frames injected on a real vcan).
#include <linux/can.h>
#include <linux/can/error.h>

#include "hal/linux/socketcan_port.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf::hal;

namespace {
can_frame err(canid_t cls, std::uint8_t ctrl = 0, std::uint8_t tec = 0, std::uint8_t rec = 0) {
  can_frame f{};
  f.can_id = CAN_ERR_FLAG | cls;
  f.can_dlc = CAN_ERR_DLC;
  f.data[1] = ctrl;
  f.data[6] = tec;
  f.data[7] = rec;
  return f;
}
}  // namespace

TEST_GROUP(SocketCanDecode) {
  CanStatus st{};
};

TEST(SocketCanDecode, WarningPassiveAndCounters) {
  SocketCanPort::decode_error_frame(err(CAN_ERR_CRTL | CAN_ERR_CNT, CAN_ERR_CRTL_TX_WARNING, 97, 3), st);
  CHECK(st.state == CanBusState::ErrorWarning);
  UNSIGNED_LONGS_EQUAL(97, st.tx_errors);
  UNSIGNED_LONGS_EQUAL(3, st.rx_errors);
  SocketCanPort::decode_error_frame(err(CAN_ERR_CRTL | CAN_ERR_CNT, CAN_ERR_CRTL_RX_PASSIVE, 97, 130), st);
  CHECK(st.state == CanBusState::ErrorPassive);
  UNSIGNED_LONGS_EQUAL(130, st.rx_errors);
  // a later warning-only frame does not downgrade passive
  SocketCanPort::decode_error_frame(err(CAN_ERR_CRTL, CAN_ERR_CRTL_RX_WARNING), st);
  CHECK(st.state == CanBusState::ErrorPassive);
  UNSIGNED_LONGS_EQUAL(3, st.error_frames);
}

TEST(SocketCanDecode, CountersIgnoredWithoutCntFlag) {
  SocketCanPort::decode_error_frame(err(CAN_ERR_PROT, 0, 200, 200), st);
  UNSIGNED_LONGS_EQUAL(0, st.tx_errors);
  CHECK(st.state == CanBusState::ErrorActive);
}

TEST(SocketCanDecode, BusOffThenRestart) {
  SocketCanPort::decode_error_frame(err(CAN_ERR_BUSOFF), st);
  CHECK(st.state == CanBusState::BusOff);
  UNSIGNED_LONGS_EQUAL(1, st.bus_off_count);
  CHECK(st.tx_errors >= 256);
  SocketCanPort::decode_error_frame(err(CAN_ERR_BUSOFF), st);  // repeated report: one event
  UNSIGNED_LONGS_EQUAL(1, st.bus_off_count);
  SocketCanPort::decode_error_frame(err(CAN_ERR_CRTL, CAN_ERR_CRTL_TX_PASSIVE), st);  // stays off
  CHECK(st.state == CanBusState::BusOff);
  SocketCanPort::decode_error_frame(err(CAN_ERR_RESTARTED), st);
  CHECK(st.state == CanBusState::ErrorActive);
  UNSIGNED_LONGS_EQUAL(0, st.tx_errors);
}

TEST(SocketCanDecode, RecoveryToActiveAndOverflow) {
  SocketCanPort::decode_error_frame(err(CAN_ERR_CRTL, CAN_ERR_CRTL_TX_PASSIVE), st);
  SocketCanPort::decode_error_frame(err(CAN_ERR_CRTL | CAN_ERR_CNT, CAN_ERR_CRTL_ACTIVE | CAN_ERR_CRTL_RX_OVERFLOW, 5, 0), st);
  CHECK(st.state == CanBusState::ErrorActive);
  UNSIGNED_LONGS_EQUAL(1, st.rx_overflows);
  UNSIGNED_LONGS_EQUAL(5, st.tx_errors);
}

TEST(SocketCanDecode, OpenWithoutInterfaceFailsClearly) {
  SocketCanPort p;
  CHECK_FALSE(p.open("bfnocan9"));
  CHECK(p.error().find("bfnocan9") != std::string::npos);
  CHECK_FALSE(p.open(""));
  CanFrame f;
  CHECK(p.send(f) == IoResult::Error);
  CHECK(p.receive(f) == IoResult::Error);
}

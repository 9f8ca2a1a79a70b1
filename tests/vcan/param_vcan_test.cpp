// The CANopen parameter service of beltforced on a real vcan, driven from outside the way a
// technician would: raw frames written with can-utils' cansend, replies read with candump, and
// the `beltforce param` tool over SocketCAN. Checks: SDO reads through the tool, the device's
// answers to malformed/unknown requests (abort codes on the wire, byte for byte), the write lock
// after NMT start, and a saved value surviving a daemon restart (the parameter file).
#include <unistd.h>

#include <cstdio>
#include <memory>
#include <string>
#include <thread>

#include "hal/linux/udp_link.hpp"
#include "tests/vcan/vcan_env.hpp"

#include <CppUTest/TestHarness.h>

using bf::vcan_test::Child;

namespace {

std::uint16_t free_udp_port() {
  bf::hal::UdpLink probe;
  probe.open(bf::hal::Endpoint{0x7F000001, 0});
  return probe.local().port;
}

// Runs the tool to completion; returns its exit status, output in `out`.
int tool(const std::string& ifname, const std::vector<std::string>& args, std::string& out) {
  // SDO timeout 5 s, not the tool's 1 s: the emulated guest on a loaded host stalls for a second
  // now and then (a node that never answers still fails).
  std::vector<std::string> argv{std::string(BF_BIN_DIR) + "/beltforce", "param", "--can", ifname, "--timeout", "5000"};
  argv.insert(argv.end(), args.begin(), args.end());
  Child c(argv);
  std::string line;
  out.clear();
  while (c.read_line(line, 10000)) out += line + "\n";
  return c.wait();
}

struct Daemon {
  std::unique_ptr<Child> child;
  std::string log;
  Daemon(const std::string& ifname, const std::string& param_file) {
    const std::uint16_t port = free_udp_port();
    child = std::make_unique<Child>(std::vector<std::string>{
        std::string(BF_BIN_DIR) + "/beltforced", "--can", ifname, "--robot", "127.0.0.1", "--rsi-bind",
        "127.0.0.1:" + std::to_string(port), "--no-realtime", "--watchdog", "none", "--param-file", param_file});
    std::string line;
    CHECK_TEXT(child->wait_for("CANopen node 0x10", 5000, line, log), log.c_str());
  }
  void stop() {
    CHECK(child->signal(SIGTERM));
    LONGS_EQUAL(0, child->wait());
  }
};

// candump of some COB-IDs (default: the node's SDO responses); waits until candump is bound (it
// shows a probe frame on 0x7F0).
struct CanDump {
  Child dump;
  explicit CanDump(const std::string& ifname, const std::string& filters = "590:7FF")
      : dump({"candump", "-L", ifname + "," + filters + ",7F0:7FF"}) {
    std::string line, log;
    for (int tries = 0; tries < 50; ++tries) {
      LONGS_EQUAL(0, bf::vcan_test::run("cansend " + ifname + " 7F0#01"));
      if (dump.read_line(line, 100) && line.find("7F0#01") != std::string::npos) return;
    }
    FAIL("candump never showed the probe frame");
  }
  // The next frame on COB-ID `cob` as candump prints it ("590#..."; default the SDO response).
  std::string next(const std::string& cob = "590") {
    std::string line;
    // 10 s: under TCG emulation (PREEMPT_RT guest) an answer once took longer than 3 s to reach
    // candump's pipe; a missing answer still fails, only later.
    while (dump.read_line(line, 10000))
      if (line.find(" " + cob + "#") != std::string::npos) return line.substr(line.find(cob + "#"));
    return "<none>";
  }
};

}  // namespace

TEST_GROUP(ParamOverVcan) {
  std::string ifname, file;
  void setup() override {
    ifname = bf::vcan_test::interface_or_fail();
    file = "/tmp/bf_param_vcan_" + std::to_string(getpid()) + ".rec";
    std::remove(file.c_str());
  }
  void teardown() override { std::remove(file.c_str()); }
};

TEST(ParamOverVcan, RawFramesAndTheTool) {
  Daemon d(ifname, file);
  std::string out;
  // The tool over SocketCAN.
  LONGS_EQUAL(0, tool(ifname, {"get", "control.kp0", "device_name", "fc1.e.points"}, out));
  CHECK_TEXT(out.find("control.kp0 = 0.125 u/N") != std::string::npos, out.c_str());
  CHECK_TEXT(out.find("device_name = beltforce") != std::string::npos, out.c_str());
  CHECK_TEXT(out.find("fc1.e.points = -2.34375, -1.5625, -0.78125, 0, 0.78125, 1.5625, 2.34375 N") != std::string::npos, out.c_str());
  // Raw requests with cansend, answers with candump (CiA 301 frames, written out here). candump
  // starts after the tool's run so it sees only these answers.
  CanDump dump(ifname);
  // expedited upload of 0x1017:00 -> 4B 17 10 00 E8 03 00 00 (1000 ms)
  LONGS_EQUAL(0, bf::vcan_test::run("cansend " + ifname + " 610#4017100000000000"));
  STRCMP_EQUAL("590#4B171000E8030000", dump.next().c_str());
  // DLC 3 -> abort 0x05040001 (bad command specifier), index/sub unknown -> 0
  LONGS_EQUAL(0, bf::vcan_test::run("cansend " + ifname + " 610#2B0021"));
  STRCMP_EQUAL("590#8000000001000405", dump.next().c_str());
  // unknown object 0x7000 -> abort 0x06020000
  LONGS_EQUAL(0, bf::vcan_test::run("cansend " + ifname + " 610#4000700000000000"));
  STRCMP_EQUAL("590#8000700000000206", dump.next().c_str());
  // a value above the range: control.kp0 = 11 (raw 0x000B0000) -> abort 0x06090031
  LONGS_EQUAL(0, bf::vcan_test::run("cansend " + ifname + " 610#230021000000" "0B00"));
  STRCMP_EQUAL("590#8000210031000906", dump.next().c_str());
  // block download initiate (ccs 6, CRC, size 4) -> A4, blksize 1 (one segment holds the 4 bytes);
  // then the client's abort (no answer), so the next request is not taken for a block segment
  LONGS_EQUAL(0, bf::vcan_test::run("cansend " + ifname + " 610#C600210004000000"));
  STRCMP_EQUAL("590#A400210001000000", dump.next().c_str());
  LONGS_EQUAL(0, bf::vcan_test::run("cansend " + ifname + " 610#8000210000000405"));
  // block upload of the 4-byte 0x1017:00 with pst 4 -> the server switches to expedited: 4B ... E8 03
  LONGS_EQUAL(0, bf::vcan_test::run("cansend " + ifname + " 610#A4171000" "7F040000"));
  STRCMP_EQUAL("590#4B171000E8030000", dump.next().c_str());
  // Write + save while pre-operational (the state after boot).
  LONGS_EQUAL(0, tool(ifname, {"set", "cell.f_ref_n", "18.5", "then", "save"}, out));
  CHECK_TEXT(out.find("cell.f_ref_n = 18.5 N") != std::string::npos, out.c_str());
  // NMT start (cansend 000#0110): writes are now locked, and the tool says why.
  LONGS_EQUAL(0, bf::vcan_test::run("cansend " + ifname + " 000#0110"));
  LONGS_EQUAL(1, tool(ifname, {"set", "cell.f_ref_n", "19"}, out));
  CHECK_TEXT(out.find("data cannot be transferred or stored to the application") != std::string::npos, out.c_str());
  LONGS_EQUAL(0, tool(ifname, {"unlock", "then", "set", "cell.f_ref_n", "19"}, out));
  d.stop();
  // Restart: the saved 18.5 N comes back (the unsaved 19 N does not).
  Daemon d2(ifname, file);
  const int rc_get = tool(ifname, {"get", "cell.f_ref_n"}, out);  // first: the message below shows its output
  if (rc_get != 0) {
    std::string line;
    while (d2.child->read_line(line, 500)) d2.log += line + "\n";  // what the daemon said since
  }
  LONGS_EQUAL_TEXT(0, rc_get, (out + "daemon:\n" + d2.log).c_str());
  CHECK_TEXT(out.find("cell.f_ref_n = 18.5 N") != std::string::npos, out.c_str());
  d2.stop();
}

// Issue 16's first defect, as the third-party master found it: 0x2F00 = 0x11 and NMT reset
// communication gave a boot-up on 0x711 while SDO requests to 0x611 timed out (the kernel CAN
// filter was set once at start-up). Raw frames with cansend, answers with candump, then the tool
// on the new ID; the old ID no longer answers.
TEST(ParamOverVcan, NodeIdWrittenThenResetCommunicationAnswersSdoOnTheNewId) {
  Daemon d(ifname, file);
  CanDump dump(ifname, "711:7FF");
  std::string line;
  // 0x2F00:00 = 0x11 (expedited, 1 byte), answered on the present ID; then reset communication.
  LONGS_EQUAL(0, bf::vcan_test::run("cansend " + ifname + " 610#2F002F0011000000"));
  std::string out;
  LONGS_EQUAL(0, tool(ifname, {"get", "canopen.node_id"}, out));  // the value written, ID still 0x10
  CHECK_TEXT(out.find("canopen.node_id = 17") != std::string::npos, out.c_str());
  LONGS_EQUAL(0, bf::vcan_test::run("cansend " + ifname + " 000#8210"));
  STRCMP_EQUAL("711#00", dump.next("711").c_str());  // the boot-up on the new ID
  // SDO on 0x611 answers (what timed out before the fix); 0x610 has nobody behind it now.
  const int rc = tool(ifname, {"--node", "0x11", "get", "device_name"}, out);
  LONGS_EQUAL_TEXT(0, rc, out.c_str());
  CHECK_TEXT(out.find("device_name = beltforce") != std::string::npos, out.c_str());
  std::vector<std::string> old_id{std::string(BF_BIN_DIR) + "/beltforce", "param", "--can", ifname, "--node", "0x10",
                                  "--timeout", "1000", "get", "device_name"};
  Child silent(old_id);
  out.clear();
  while (silent.read_line(line, 10000)) out += line + "\n";
  CHECK_TEXT(silent.wait() != 0, out.c_str());
  d.stop();
}

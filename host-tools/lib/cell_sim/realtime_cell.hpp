// The real-time mode of `beltforce sim cell`: the coprocessor is beltforced, a separate process,
// and this process plays the cell around it in wall-clock time:
//   * the KUKA robot emulator of the CellWorld sends <Rob> over real UDP (127.0.0.1) every 4 or
//     12 ms and integrates the RKorr beltforced returns (robot thread, SCHED_FIFO below the kernel's
//     interrupt threads where permitted: emu::kEmulatorFifoPriority);
//   * the ATI NETCANOEM emulator answers beltforced's driver on a SocketCAN interface (vcan0, or a
//     real bus with a loop-back adapter), its wrench from the same world (sensor thread);
//   * a PLC on the same bus: NMT start, the program's commands as SDO writes (0x2010 enable,
//     0x2011 approach, 0x2012 retract), and beltforced's CAN telemetry read back (TPDO1 force and
//     correction, TPDO2 state and latched fault, EMCY per new fault).
// The robot program and the metrics are the lockstep mode's (PassProgram), so the same CSV,
// plots and summary come out, plus the real-time facts below. beltforced gets its cell
// configuration (controller choice, scenario, the tool's identified gravity parameters) as a
// parameter record file (--param-file), exactly what a commissioned cell loads at boot.
#pragma once

#include <array>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "host-tools/lib/cell_sim/cell_run.hpp"
#include "host-tools/lib/emulators/robot_emulator.hpp"

namespace bf::cellsim {

struct RealtimeOptions {
  std::string can_interface = "vcan0";
  std::string beltforced;    // path of the beltforced executable
  std::string work_dir;      // parameter records and beltforced logs go here
  // Emulated machines (the TCG VM): a cycle can stall for tens of ms there. Widens beltforced's
  // time limits (sample age 200 ms, sensor timeout 500 ms, RSI missing 100 cycles, step budget
  // 100 ms, robot Delay rise 1000, 50 ms per sensor request) and the robot's RSI Timeout (100 late
  // cycles -> practically none); the summary says so.
  bool relaxed_limits = false;
  // Scheduling on one shared CPU (the VM has one): interrupt threads (50 on PREEMPT_RT) above
  // the emulators above beltforced. The sensor and the robot are separate hardware in a cell: they
  // answer whatever the coprocessor does, so here they must not wait for beltforced; and nothing
  // may starve the interrupt threads all of them wait for. With beltforced at its shipped 80 the
  // emulators starved whenever the emulated CPU saturated and the sensor "stopped answering"
  // (fault 101, a correct reaction to a wrong emulator); above the interrupt threads the guest
  // locked up. The product's own default (beltforced --rt-priority 80) is for its own core.
  int rt_priority = emu::kDeviceUnderTestFifoPriority;  // beltforced's SCHED_FIFO priority (--rt-priority; 0: --no-realtime)
  int emulator_priority = emu::kEmulatorFifoPriority;  // robot and sensor threads (0: no SCHED_FIFO)
  int startup_timeout_ms = 30000;
  // A device that runs already (the emulated MCU behind `beltforce can-bridge`): nothing is
  // started; can_interface may be udp:HOST:PORT (the bridge), the robot emulator sends to
  // target_rsi (IPV4:PORT), and the cell configuration goes to the device over SDO (every
  // differing Config row written, as a commissioning PLC would) instead of a parameter file.
  bool no_spawn = false;
  std::string target_rsi;
  // The fault tests: fault_after_s after the PLC first saw FORCE (< 0: never) the cell injects
  //   sensor-silent  the ATI emulator stops answering
  //   saturate       the ATI emulator holds gage 2 at +32767
  //   rsi-loss       the robot stops sending RSI (the PLC keeps watching the telemetry for 3 s)
  //   can-bus-off    the cell's CAN controller reports bus-off (SocketCAN's CAN_ERR_BUSOFF error
  //                  frame, as a controller driver sends it; on the tunnel the bridge's bus state)
  //   refused-write  the PLC writes a row that is not live (0x2204 contact threshold, 3 N)
  // and reports the step as a row of docs/fault-sequence.md (RealtimeFacts::fault_*).
  double fault_after_s = -1;
  std::string fault_kind = "sensor-silent";
};

// What the real-time run adds to the lockstep metrics.
struct RealtimeFacts {
  bool reached_force = false;
  int beltforced_exit = -1;        // -1: had to be killed
  std::string log_path;
  // the robot's view (as the KUKA controller counts)
  std::uint64_t robot_cycles = 0, robot_replies_ok = 0, robot_late = 0, robot_stale = 0, robot_malformed = 0,
                robot_wrong_type = 0, robot_slips = 0;
  std::string robot_stop;
  double rtt_p50_us = 0, rtt_p99_us = 0, rtt_p999_us = 0, rtt_max_us = 0;
  // beltforced's own statistics (its final report)
  unsigned loop_cycles = 0, loop_late = 0, loop_budget_us = 0, loop_gaps = 0, loop_missed = 0, loop_max_us = 0;
  std::string loop_p50, loop_p99;  // upper bin edges, us
  unsigned rsi_missing_ipoc = 0, rsi_malformed = 0, robot_delay_total = 0;
  unsigned latched_fault = 0;
  std::string latched_name = "?";
  // the PLC's view over CAN
  unsigned tpdo1 = 0, tpdo2 = 0, emcy_faults = 0, sdo_ok = 0, sdo_aborts = 0;
  unsigned sensor_requests = 0, sensor_answers = 0;
  std::vector<unsigned> prepass_faults;  // latched in IDLE before the pass, reset by the PLC
  // This machine's stalls during the pass (a 1 ms sleeper at the top priority woke this much late):
  // an emulated machine's, not the product's.
  double max_stall_ms = 0;
  unsigned stalls_over_20ms = 0;
  bool relaxed_limits = false;
  // --no-spawn: what configuring the device over SDO took, and the PLC's last telemetry.
  unsigned sdo_config_read = 0, sdo_config_written = 0;
  unsigned telemetry_latched = 0, telemetry_state = 0;
  // The fault test's row of docs/fault-sequence.md as the PLC and the robot saw it (empty without
  // one): the step's name, "101 sensor_timeout" / "none: SDO abort 0x08000022", "retract" / "hold" / ...
  std::string fault_step, fault_seen, fault_reaction;
};

// The fault kinds of RealtimeOptions::fault_kind and their rows in docs/fault-sequence.md.
inline constexpr std::array<std::pair<std::string_view, std::string_view>, 5> kFaultSteps{{
    {"sensor-silent", "sensor silent"},
    {"can-bus-off", "CAN bus-off"},
    {"saturate", "ATI saturation"},
    {"rsi-loss", "RSI loss"},
    {"refused-write", "refused write"},
}};

struct RealtimeError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Runs one controller in real time; throws RealtimeError when the cell cannot be set up (no CAN
// interface, beltforced does not start, ...).
RunResult run_cell_realtime(const Scenario& sc, const BladeProfile& profile, const ControllerChoice& c,
                            const RealtimeOptions& o, RealtimeFacts& facts);

// Markdown section for summary.md and key=value lines (realtime.txt, for tests and scripts).
std::string realtime_section(const std::vector<RunResult>& runs, const std::vector<RealtimeFacts>& facts);
std::string realtime_keyvalues(const std::vector<RunResult>& runs, const std::vector<RealtimeFacts>& facts);

}  // namespace bf::cellsim

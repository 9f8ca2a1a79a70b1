// `beltforce sim <what>`: one command, several simulators, each in its own file. A file adds a
// sub-subcommand with
//   static const bf::cli::SimRegistration reg{"sensor", "ATI NETCANOEM emulator on CAN", &run_sim_sensor};
// The handler receives the arguments after `sim <what>`. Exit codes as in command.hpp
// (0 ok, 1 failure, 2 usage error); exceptions are reported by main.cpp.
#pragma once

#include "host-tools/beltforce/command.hpp"

namespace bf::cli {

struct SimRegistration {
  SimRegistration(const char* name, const char* summary, Handler handler);
};

}  // namespace bf::cli

// Registers `sim` with the top-level registry and dispatches to the SimRegistration table.
// The table is a function-local static so registrations from other translation units are safe
// regardless of static-initialisation order.
#include "host-tools/beltforce/sim_dispatch.hpp"

#include <cstdio>
#include <map>
#include <string>

namespace bf::cli {
namespace {

struct SimEntry {
  const char* summary;
  Handler handler;
};

std::map<std::string, SimEntry>& sim_registry() {
  static std::map<std::string, SimEntry> r;
  return r;
}

void sim_usage(FILE* out) {
  std::fprintf(out, "usage: beltforce sim <simulator> [args...]\n\nsimulators:\n");
  for (const auto& [name, e] : sim_registry()) std::fprintf(out, "  %-10s %s\n", name.c_str(), e.summary);
  std::fprintf(out, "\n'beltforce sim <simulator> --help' describes a simulator.\n");
}

int run_sim(const Args& args) {
  if (args.empty()) {
    sim_usage(stderr);
    return 2;
  }
  if (args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
    sim_usage(stdout);
    return 0;
  }
  const auto it = sim_registry().find(args[0]);
  if (it == sim_registry().end()) {
    std::fprintf(stderr, "beltforce sim: unknown simulator '%s'\n", args[0].c_str());
    sim_usage(stderr);
    return 2;
  }
  const Args rest(args.begin() + 1, args.end());
  return it->second.handler(rest);
}

const Registration reg{"sim", "simulators and emulators: sensor, robot, cell (see 'sim --help')", &run_sim};

}  // namespace

SimRegistration::SimRegistration(const char* name, const char* summary, Handler handler) {
  sim_registry()[name] = SimEntry{summary, handler};
}

}  // namespace bf::cli

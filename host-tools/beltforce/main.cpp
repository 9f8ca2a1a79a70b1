// beltforce: the desk tool (simulation, parameters, calibration, plots). Dispatches to the
// subcommands that registered themselves (command.hpp).
#include <cstdio>
#include <cstring>
#include <map>
#include <string>

#include "bf_build_id.hpp"
#include "host-tools/beltforce/command.hpp"

namespace bf::cli {
namespace {
struct Entry {
  const char* summary;
  Handler handler;
};
std::map<std::string, Entry>& registry() {
  static std::map<std::string, Entry> r;
  return r;
}
void usage(FILE* out) {
  std::fprintf(out, "usage: beltforce <command> [args...]   (beltforce --version: the version)\n\ncommands:\n");
  for (const auto& [name, e] : registry()) std::fprintf(out, "  %-10s %s\n", name.c_str(), e.summary);
  std::fprintf(out, "\n'beltforce <command> --help' describes a command.\n");
}
}  // namespace

Registration::Registration(const char* name, const char* summary, Handler handler) {
  registry()[name] = Entry{summary, handler};
}
}  // namespace bf::cli

int main(int argc, char** argv) {
  using namespace bf::cli;
  if (argc == 2 && !std::strcmp(argv[1], "--version")) {
    std::printf("beltforce %s%s%s\n", BF_VERSION, BF_BUILD_COMMIT[0] != '\0' ? " " : "", BF_BUILD_COMMIT);
    return 0;
  }
  if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h") || !std::strcmp(argv[1], "help")) {
    usage(argc < 2 ? stderr : stdout);
    return argc < 2 ? 2 : 0;
  }
  auto it = registry().find(argv[1]);
  if (it == registry().end()) {
    std::fprintf(stderr, "beltforce: unknown command '%s'\n", argv[1]);
    usage(stderr);
    return 2;
  }
  Args args(argv + 2, argv + argc);
  try {
    return it->second.handler(args);
  } catch (const std::exception& ex) {
    std::fprintf(stderr, "beltforce %s: %s\n", argv[1], ex.what());
    return 1;
  }
}

// Subcommand registry of the `beltforce` tool. A subcommand file defines
//   static const bf::cli::Registration reg{"fuzzy", "fuzzy rule bases: export-fll, eval", &run_fuzzy};
// where run receives the arguments after its name. Exit codes: 0 ok, 1 failure, 2 usage error.
#pragma once

#include <string>
#include <vector>

namespace bf::cli {

using Args = std::vector<std::string>;
using Handler = int (*)(const Args& args);

struct Registration {
  Registration(const char* name, const char* summary, Handler handler);
};

}  // namespace bf::cli

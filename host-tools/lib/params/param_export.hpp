// Generated documents from the parameter table: the CiA 306 electronic data sheet
// (docs/beltforce.eds) and the parameter reference (docs/parameters.md). Deterministic (no
// dates, no host names) so scripts/check-generated.sh can diff them against the committed files.
#pragma once

#include <string>

namespace bf::params::host {

std::string export_eds();
std::string export_markdown();

}  // namespace bf::params::host

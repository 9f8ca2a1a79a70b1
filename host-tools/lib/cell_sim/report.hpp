// Outputs of a cell simulation: CSV traces, PNG plots (gnuplot) and a Markdown summary that sets
// our figures beside the paper's.
#pragma once

#include <string>
#include <vector>

#include "host-tools/lib/cell_sim/cell_run.hpp"

namespace bf::cellsim {

// Writes <dir>/trace-<key>.csv, removal-<key>.csv for every run, the plots and summary.md.
// Returns the summary text (also printed by the caller).
std::string write_report(const Scenario& sc, const std::vector<RunResult>& runs, const std::string& dir);

// File-name-safe key of a run ("dual-sg", "traditional").
std::string run_key(const ControllerChoice& c);

}  // namespace bf::cellsim

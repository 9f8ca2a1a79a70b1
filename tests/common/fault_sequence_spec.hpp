// The specification table of docs/fault-sequence.md (its first table: step | what is done |
// fault | reaction), read from the file by every test that runs the scripted fault sequence
// (lockstep runtime, beltforced in the vcan VM), so the docs cannot drift from what is tested.
#pragma once

#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace bf::testspec {

struct FaultRow {
  std::string fault, reaction;
};

// step -> (fault, reaction), from the first table only (headed "| step |").
inline std::map<std::string, FaultRow> fault_sequence_spec(const std::string& path) {
  std::map<std::string, FaultRow> m;
  std::ifstream f(path);
  std::string line;
  bool in_table = false;
  while (std::getline(f, line)) {
    if (line.rfind("| step |", 0) == 0 && m.empty()) {
      in_table = true;
      continue;
    }
    if (!in_table) continue;
    if (line.rfind("|", 0) != 0) break;  // the table ended
    if (line.find("---") != std::string::npos) continue;
    std::vector<std::string> cols;
    std::stringstream ss(line.substr(1));
    std::string c;
    while (std::getline(ss, c, '|')) {
      const auto b = c.find_first_not_of(' '), e = c.find_last_not_of(' ');
      cols.push_back(b == std::string::npos ? "" : c.substr(b, e - b + 1));
    }
    if (cols.size() >= 4) m.emplace(cols[0], FaultRow{cols[2], cols[3]});
  }
  return m;
}

}  // namespace bf::testspec

#include "host-tools/lib/text/key_value.hpp"

namespace bf::text {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

LineKind split_key_value(std::string& line, std::string& key, std::string& value) {
  const auto hash = line.find('#');
  if (hash != std::string::npos) line.resize(hash);
  line = trim(line);
  if (line.empty()) return LineKind::Blank;
  const auto eq = line.find('=');
  if (eq == std::string::npos) return LineKind::Malformed;
  key = trim(line.substr(0, eq));
  value = trim(line.substr(eq + 1));
  return LineKind::Pair;
}

}  // namespace bf::text

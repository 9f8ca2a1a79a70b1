// The `key = value` text the host tools read (cell-simulation scenarios; the calibration parameter
// file uses trim()): '#' starts a comment anywhere on a line, blank lines are skipped, key and
// value are trimmed. Callers own the keys and the error messages (they name file and line).
// beltforced keeps its own reader: the daemon does not depend on host-tools.
#pragma once

#include <string>

namespace bf::text {

// s without leading and trailing spaces, tabs and carriage returns.
std::string trim(const std::string& s);

enum class LineKind { Blank, Pair, Malformed };

// Splits one line. Pair: key and value are set (value may be empty). Malformed: no '=';
// `line` then holds the trimmed, comment-free text for the message.
LineKind split_key_value(std::string& line, std::string& key, std::string& value);

}  // namespace bf::text

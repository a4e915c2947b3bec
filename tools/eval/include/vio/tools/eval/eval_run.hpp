#pragma once
// vio-eval's whole behaviour behind main(), so tests can run it in-process.

#include <iosfwd>
#include <string>
#include <vector>

namespace vio::tools {

// Exit codes of vio-eval.
inline constexpr int kExitOk = 0;
inline constexpr int kExitOutputFailed = 1;  // --json / --plot file could not be written
inline constexpr int kExitBadArguments = 2;
inline constexpr int kExitBadInput = 3;      // unreadable or invalid trajectory file
inline constexpr int kExitTooFewMatches = 4; // too few associated poses (or degenerate for the alignment)

// args excludes the program name. The table goes to `out`, diagnostics to `err`.
int run_eval(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);

}  // namespace vio::tools

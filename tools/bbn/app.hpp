#pragma once
// The bbn command line as a function, for main() and for the command-line fuzz target.

namespace bbn::cli {

/// Parses a bbn command line and runs it. With validate_only (or --dry-run on the command line)
/// every option is checked (values, combinations, outputs' names) but nothing is read, computed
/// or written. Returns the exit code: 0, 1 (bad input or a failed run) or 2 (a bad command line);
/// errors are one line on stderr.
int run_command_line(int argc, const char* const* argv, bool validate_only);

}  // namespace bbn::cli

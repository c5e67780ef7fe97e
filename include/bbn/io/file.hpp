#pragma once
// Reading input files, and path helpers. Writing goes through the output layer (output.hpp).
#include <cstdint>
#include <string>

namespace bbn::io {

/// Reads a whole input file (`what` names it in messages: "image", "points file"). Throws
/// InputError for a missing file, a folder, an unreadable file or one larger than `max_bytes`.
/// "-" is standard input, read to its end (the first time; a later read of "-" in the same
/// process returns the same bytes), under the same limit.
std::string read_input(const std::string& path, const std::string& what,
                       std::uint64_t max_bytes = std::uint64_t(1) << 32);

/// How messages name an input: "standard input" for "-", the path otherwise.
std::string input_name(const std::string& path);

/// The path without its extension ("a/b.png" → "a/b").
std::string stem_path(const std::string& path);

}  // namespace bbn::io

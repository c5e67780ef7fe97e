#pragma once
// Writing outputs safely: to a temporary file beside the target, then renamed, so that a failed
// run never leaves a half-written result.
#include <functional>
#include <iosfwd>
#include <string>

namespace bbn::io {

/// Calls write(stream) on a temporary file and renames it to `path` when it succeeded. Throws
/// InputError (naming the path) if the file cannot be created or written.
void write_atomically(const std::string& path, const std::function<void(std::ostream&)>& write);
void write_atomically(const std::string& path, const std::string& bytes);

/// The path without its extension ("a/b.png" → "a/b").
std::string stem_path(const std::string& path);

}  // namespace bbn::io

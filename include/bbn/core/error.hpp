#pragma once
// Typed errors. The CLI turns each into one line on stderr and a non-zero exit code.
#include <stdexcept>
#include <string>

namespace bbn {

/// Base of every error bbn throws on purpose.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Bad user input: a missing or corrupt file, a value out of range. The message names the file or
/// value and, where there is one, the fix.
class InputError : public Error {
 public:
  using Error::Error;
};

/// Standard output was closed by its reader before everything was written (`bbn ... -o - | head`):
/// the CLI exits quietly with 141, as a program killed by SIGPIPE would.
class OutputClosed : public Error {
 public:
  using Error::Error;
};

}  // namespace bbn

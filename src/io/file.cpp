#include "bbn/io/file.hpp"

#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "bbn/core/error.hpp"

namespace bbn::io {

namespace {
// Standard input, read to its end once: a second read of "-" in the same run gets the same bytes.
struct StdinBytes {
  bool read = false;
  std::string bytes;
};
StdinBytes& stdin_bytes() {
  static StdinBytes s;
  return s;
}

std::string read_stdin(const std::string& what, std::uint64_t max_bytes) {
  StdinBytes& s = stdin_bytes();
  if (!s.read) {
    std::string bytes;
    char buf[1 << 16];
    for (;;) {
      const ssize_t got = ::read(STDIN_FILENO, buf, sizeof buf);
      if (got < 0 && errno == EINTR) continue;
      if (got < 0)
        throw InputError(
            fmt::format("cannot read {} from standard input: {}", what, std::strerror(errno)));
      if (got == 0) break;
      bytes.append(buf, std::size_t(got));
      if (bytes.size() > max_bytes)
        throw InputError(fmt::format("{} on standard input is larger than the {:.1f} GB bbn reads",
                                     what, double(max_bytes) / 1e9));
    }
    s.bytes = std::move(bytes);
    s.read = true;
  }
  if (s.bytes.size() > max_bytes)
    throw InputError(fmt::format("{} on standard input is larger than the {:.1f} GB bbn reads",
                                 what, double(max_bytes) / 1e9));
  return s.bytes;
}
}  // namespace

std::string input_name(const std::string& path) {
  return path == "-" ? "standard input" : path;
}

std::string read_input(const std::string& path, const std::string& what, std::uint64_t max_bytes) {
  if (path == "-") return read_stdin(what, max_bytes);
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    if (errno == ENOENT)
      throw InputError(fmt::format("cannot open {} '{}': no such file", what, path));
    throw InputError(fmt::format("cannot open {} '{}': {}", what, path, std::strerror(errno)));
  }
  if (S_ISDIR(st.st_mode))
    throw InputError(
        fmt::format("'{}' is a folder, not {} {}", path, what[0] == 'i' ? "an" : "a", what));
  if (S_ISREG(st.st_mode) && std::uint64_t(st.st_size) > max_bytes)
    throw InputError(fmt::format("{} '{}' is {:.1f} GB: larger than the {:.1f} GB bbn reads", what,
                                 path, double(st.st_size) / 1e9, double(max_bytes) / 1e9));
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw InputError(fmt::format("cannot open {} '{}': {}", what, path, std::strerror(errno)));
  std::string bytes;
  if (S_ISREG(st.st_mode)) {
    bytes.resize(std::size_t(st.st_size));
    in.read(bytes.data(), std::streamsize(bytes.size()));
    bytes.resize(std::size_t(in.gcount()));
  } else {  // a pipe or a device: read to the end, within the limit
    char buf[1 << 16];
    while (in.read(buf, sizeof buf) || in.gcount() > 0) {
      bytes.append(buf, std::size_t(in.gcount()));
      if (bytes.size() > max_bytes)
        throw InputError(fmt::format("{} '{}' is larger than the {:.1f} GB bbn reads", what, path,
                                     double(max_bytes) / 1e9));
    }
  }
  if (in.bad())
    throw InputError(fmt::format("cannot read {} '{}': {}", what, path, std::strerror(errno)));
  return bytes;
}

std::string stem_path(const std::string& path) {
  const std::filesystem::path p(path);
  return (p.parent_path() / p.stem()).string();
}

}  // namespace bbn::io

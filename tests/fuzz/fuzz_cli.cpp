// libFuzzer target: the bbn command line (bbn::cli::run_command_line with validate_only = true).
//
// The input is split into argv words on '\n' and NUL bytes (argv[0] = "bbn"). Validation checks
// every option without reading, computing or writing anything, so any input is safe to run.
// Contract checked: it returns 0, 1 or 2; a crash, a sanitizer report, an escaping exception
// (libFuzzer reports it as a deadly signal) or another exit code is a finding.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "app.hpp"

namespace {
constexpr std::size_t kMaxWords = 256;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::vector<std::string> words{"bbn"};
  std::string word;
  for (std::size_t i = 0; i < size; ++i) {
    const char c = char(data[i]);
    if (c == '\n' || c == '\0') {
      words.push_back(word), word.clear();
      if (words.size() > kMaxWords) return 0;
    } else {
      word.push_back(c);
    }
  }
  if (!word.empty()) words.push_back(word);
  std::vector<const char*> argv;
  for (const std::string& w : words) argv.push_back(w.c_str());
  argv.push_back(nullptr);
  const int code = bbn::cli::run_command_line(int(words.size()), argv.data(), true);
  if (code != 0 && code != 1 && code != 2) {
    std::fprintf(stderr, "fuzz_cli: exit code %d (0, 1 or 2 expected)\n", code);
    __builtin_trap();
  }
  return 0;
}

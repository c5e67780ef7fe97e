#include "app.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "bbn/core/error.hpp"
#include "common.hpp"

namespace bbn::cli {

namespace {

constexpr std::array<const char*, 8> kCommands = {"sample",  "stipple", "mesh",    "analyze",
                                                  "compare", "video",   "animate", "render"};

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] != b[j - 1])});
      diag = up;
    }
  }
  return row[b.size()];
}

// CLI11 names neither an unknown command nor the near miss the user meant; this does.
bool check_command_word(int argc, const char* const* argv) {
  for (int i = 1; i < argc; ++i) {
    const std::string w = argv[i];
    if (w == "-h" || w == "--help" || w == "--version") return true;
    if (!w.empty() && w[0] == '-') continue;
    if (std::find(kCommands.begin(), kCommands.end(), w) != kCommands.end()) return true;
    std::string near;
    for (const char* c : kCommands)
      if (edit_distance(w, c) <= 2) near = c;
    std::fprintf(stderr,
                 "bbn: error: unknown command '%s'%s; the commands are sample, stipple, "
                 "mesh, analyze, compare, video, animate and render (see --help)\n",
                 w.c_str(), near.empty() ? "" : fmt::format(" (did you mean '{}'?)", near).c_str());
    return false;
  }
  std::fprintf(stderr,
               "bbn: error: a command is needed: sample, stipple, mesh, analyze, compare, video, "
               "animate or render (see --help)\n");
  return false;
}

}  // namespace

int run_command_line(int argc, const char* const* argv, bool validate) {
  set_validate_only(validate);
  CLI::App app{
      "bbn: bilateral blue noise sampling (Chen et al., SIGGRAPH Asia 2013).\n"
      "Samples are blue noise under d(s,s')² = |Δp|²/σp² + |Δv|²/σv²: uniform in smooth regions,\n"
      "gathered along features. σv = inf is ordinary blue noise.",
      "bbn"};
  app.require_subcommand(1);
  app.fallthrough();  // --dry-run may follow the command
  app.footer(
      "Every command computes all of its outputs first and writes them together only when all "
      "are\nready; '-' as a file name is standard output. Bad input gives one line on stderr, a "
      "non-zero\nexit code (1; 2 for a bad command line) and no output. Ctrl-C (exit 130) or "
      "SIGTERM (143)\nleave previous files untouched.");
  // A bad command line is bad input too: one line on stderr, exit code 2.
  app.failure_message([](const CLI::App*, const CLI::Error& e) {
    return std::string("bbn: error: ") + e.what() + " (see --help)\n";
  });
  app.set_version_flag("--version", "bbn 0.1.0");
  bool dry_run = false;
  app.add_flag("--dry-run", dry_run,
               "check the command line and the outputs' names, then stop: read, compute and "
               "write nothing")
      ->each([](const std::string&) { set_validate_only(true); });
  register_sample(app);
  register_stipple(app);
  register_mesh(app);
  register_analyze(app);
  register_compare(app);
  register_video(app);
  register_animate(app);
  register_render(app);
  if (!check_command_word(argc, argv)) return 2;
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);  // prints help/version on success codes, the one line otherwise
    return code == 0 ? 0 : 2;
  } catch (const bbn::OutputClosed&) {
    return 141;  // like a program killed by SIGPIPE, and as quiet
  } catch (const bbn::Error& e) {
    end_progress();
    std::fprintf(stderr, "bbn: error: %s\n", e.what());
    return 1;
  } catch (const std::bad_alloc&) {
    end_progress();
    std::fprintf(stderr, "bbn: error: out of memory\n");
    return 1;
  } catch (const std::exception& e) {
    end_progress();
    std::fprintf(stderr, "bbn: error: %s\n", e.what());
    return 1;
  }
  return 0;
}

}  // namespace bbn::cli

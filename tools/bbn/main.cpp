// bbn: bilateral blue noise sampling from the command line. One file per subcommand.
#include <fmt/format.h>

#include <cstdio>
#include <exception>

#include "bbn/core/error.hpp"
#include "common.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "bbn: bilateral blue noise sampling (Chen et al., SIGGRAPH Asia 2013).\n"
      "Samples are blue noise under d(s,s')² = |Δp|²/σp² + |Δv|²/σv²: uniform in smooth regions,\n"
      "gathered along features. σv = inf is ordinary blue noise.",
      "bbn"};
  app.require_subcommand(1);
  // A bad command line is bad input too: one line on stderr, exit code 2.
  app.failure_message([](const CLI::App*, const CLI::Error& e) {
    return std::string("bbn: error: ") + e.what() + " (see --help)\n";
  });
  app.set_version_flag("--version", "bbn 0.1.0");
  bbn::cli::register_sample(app);
  bbn::cli::register_stipple(app);
  bbn::cli::register_analyze(app);
  bbn::cli::register_compare(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);  // prints help/version on success codes, the one line otherwise
    return code == 0 ? 0 : 2;
  } catch (const bbn::Error& e) {
    bbn::cli::end_progress();
    std::fprintf(stderr, "bbn: error: %s\n", e.what());
    return 1;
  } catch (const std::bad_alloc&) {
    bbn::cli::end_progress();
    std::fprintf(stderr, "bbn: error: out of memory\n");
    return 1;
  } catch (const std::exception& e) {
    bbn::cli::end_progress();
    std::fprintf(stderr, "bbn: error: %s\n", e.what());
    return 1;
  }
  return 0;
}

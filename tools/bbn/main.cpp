// bbn: bilateral blue noise sampling from the command line. One file per subcommand; the command
// line itself is in app.cpp.
#include "app.hpp"
#include "bbn/io/output.hpp"

int main(int argc, char** argv) {
  bbn::io::install_interrupt_handlers();
  return bbn::cli::run_command_line(argc, argv, false);
}

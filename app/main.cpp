// The mrfluid command. Every subcommand registers itself here (command.hpp); errors are
// reported once, here, on stderr as "mrfluid: error: ...", with exit status 2 for a bad
// command line or case file (io::ConfigError) and 1 for anything else.
#include <CLI/CLI.hpp>
#include <exception>
#include <iostream>
#include <mrfluid/engine/memory.hpp>
#include <mrfluid/io/config_error.hpp>
#include <vector>

#include "command.hpp"

namespace {

constexpr int kConfigError = 2;
constexpr int kOtherError = 1;

int report(const char* what, int status) {
  std::cerr << "mrfluid: error: " << what << '\n';
  return status;
}

}  // namespace

int main(int argc, char** argv) {
  mrf::engine::keep_freed_memory();  // engine/memory.hpp
  CLI::App app{"mrfluid: simulation of a 2D magnetorheological fluid", "mrfluid"};
  app.set_version_flag("--version", MRFLUID_VERSION);
  app.require_subcommand(1);
  const std::vector<mrf::app::Command> commands = {
      mrf::app::add_solve_command(app),   mrf::app::add_run_command(app),
      mrf::app::add_analyze_command(app), mrf::app::add_plot_command(app),
      mrf::app::add_study_command(app),
  };

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) return app.exit(e);
    report(e.what(), kConfigError);
    std::cerr << "run 'mrfluid --help' for usage\n";
    return kConfigError;
  }

  try {
    for (const auto& command : commands)
      if (command.cli->parsed()) return command.run();
  } catch (const mrf::io::ConfigError& e) {
    return report(e.what(), kConfigError);
  } catch (const std::exception& e) {
    return report(e.what(), kOtherError);
  }
  return report("no command given", kConfigError);  // unreachable: require_subcommand(1)
}

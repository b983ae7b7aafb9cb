#include "case_options.hpp"

#include <CLI/CLI.hpp>
#include <iostream>

namespace mrf::app {

void CaseOptions::add_to(CLI::App& command) {
  // No ExistingFile check: load_case reports an unreadable file as a config error (exit 2).
  command.add_option("case", file, "case file (TOML; keys in docs/config.md)")->required();
  command
      .add_option("--set", overrides,
                  "override a key of the case file: section.key=value, value in TOML "
                  "(repeatable; e.g. --set solver.accuracy=1e-4)")
      ->allow_extra_args(false);
  command.add_option("--threads", threads, "worker threads (0: all cores)")
      ->check(CLI::NonNegativeNumber);
}

io::Case CaseOptions::load(io::Purpose purpose) const {
  io::Case c = io::load_case(file, overrides, purpose);
  for (const std::string& warning : c.warnings)
    std::cerr << "mrfluid: warning: " << warning << '\n';
  return c;
}

}  // namespace mrf::app

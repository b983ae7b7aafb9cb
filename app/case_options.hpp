#pragma once
// The options every command that works on a case file takes (the case file, --set
// overrides, --threads) and loading that case, so run, study, ... will spell them the same.
#include <mrfluid/io/config.hpp>
#include <string>
#include <vector>

namespace CLI {
class App;
}

namespace mrf::app {

struct CaseOptions {
  std::string file;
  std::vector<std::string> overrides;  ///< --set section.key=value, in order
  int threads = 0;                     ///< 0: all cores

  /// Adds the positional CASE, --set and --threads to `command`; they write into *this,
  /// which must outlive the parse.
  void add_to(CLI::App& command);

  /// Loads the case for `purpose` (throws io::ConfigError) and reports its warnings on
  /// stderr.
  io::Case load(io::Purpose purpose = io::Purpose::solve) const;
};

}  // namespace mrf::app

#pragma once
// The one exception the config layer throws: anything wrong with a case file or a --set
// override. Its message is complete and meant for the user as is, in the compilers' form
//
//   case.toml:7:8: particles.mu_r = -3.0: expected a number > 0
//
// (file, TOML line:column where known, the dotted key, the value found, what was
// expected), so the mrfluid command only prefixes "mrfluid: error: " and exits with 2.
#include <stdexcept>
#include <string>

namespace mrf::io {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace mrf::io

#pragma once
// --set section.key=value: one key of the case replaced or added from the command line
// before the case is checked, so an override meets the same checks as the file.
#include <toml++/toml.h>

#include <string_view>

namespace mrf::io::detail {

/// Applies `text` ("solver.accuracy=1e-4", "domain.size=[10, 10]", "units=\"si\"") to
/// `root`. The value is TOML; a bare word that is not TOML (si, panel) is taken as a
/// string. The value's source path is "--set <text>", so later messages about it say
/// where it came from. Throws ConfigError for a malformed text or an unknown key.
void apply_override(toml::table& root, std::string_view text, std::string_view file);

}  // namespace mrf::io::detail

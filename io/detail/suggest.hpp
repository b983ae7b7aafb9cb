#pragma once
// "did you mean ...?" for unknown keys: the closest known key by edit distance.
#include <string>
#include <string_view>

namespace mrf::io::detail {

/// " (did you mean solver.accuracy?)" when a schema key or section is close to `path`
/// (a typo in the name, or the right name in the wrong section); "" otherwise.
std::string did_you_mean(std::string_view path);

}  // namespace mrf::io::detail

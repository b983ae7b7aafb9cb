#pragma once
// Small string helpers shared by the io parsers.
#include <string_view>

namespace mrf::io::detail {

/// `s` without leading and trailing blanks (\r included: files with CRLF line ends).
inline std::string_view trim(std::string_view s) {
  constexpr std::string_view blanks = " \t\r";
  const auto first = s.find_first_not_of(blanks);
  if (first == std::string_view::npos) return {};
  return s.substr(first, s.find_last_not_of(blanks) - first + 1);
}

}  // namespace mrf::io::detail

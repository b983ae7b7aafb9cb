#pragma once
// Helpers the case-file tests share: the message of the ConfigError a call throws, the
// same for parsing a text, and tables of broken cases with the errors they must give.
#include <doctest/doctest.h>

#include <initializer_list>
#include <mrfluid/io/config.hpp>
#include <string>
#include <string_view>
#include <vector>

namespace mrf::io::testing {

// The message of the ConfigError that `load` throws.
template <class Load>
std::string error_from(Load load) {
  try {
    load();
  } catch (const ConfigError& e) {
    return e.what();
  }
  FAIL("no ConfigError");
  return {};
}

// The message of the ConfigError that parsing `text` (as "case.toml") throws.
inline std::string error_of(std::string_view text, const std::vector<std::string>& sets = {},
                            Purpose purpose = Purpose::solve) {
  INFO(text);
  return error_from([&] { parse_case(text, "case.toml", sets, purpose); });
}

inline bool contains(const std::string& text, std::string_view part) {
  return text.find(part) != std::string::npos;
}

// `text` with `from` (which must occur) replaced by `to`.
inline std::string replaced(std::string_view text, std::string_view from, std::string_view to) {
  std::string out(text);
  const auto at = out.find(from);
  REQUIRE(at != std::string::npos);
  return out.replace(at, from.size(), to);
}

// A case that breaks a good one: `from` replaced by `to` must fail with `message`.
struct Broken {
  std::string_view from, to, message;
};

// Each of `cases`, applied to `good`, fails with its message, naming case.toml.
inline void check_errors(std::string_view good, std::initializer_list<Broken> cases,
                         Purpose purpose = Purpose::solve) {
  for (const Broken& c : cases) {
    CAPTURE(c.to);
    const std::string e = error_of(replaced(good, c.from, c.to), {}, purpose);
    INFO(e);
    CHECK(contains(e, c.message));
    CHECK(contains(e, "case.toml:"));
  }
}

}  // namespace mrf::io::testing

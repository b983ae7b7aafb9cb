#include <cctype>
#include <mrfluid/io/detail/case_table.hpp>
#include <mrfluid/io/detail/overrides.hpp>
#include <mrfluid/io/detail/suggest.hpp>
#include <mrfluid/io/detail/text.hpp>
#include <mrfluid/io/schema.hpp>

namespace mrf::io::detail {

namespace {

bool is_bare_word(std::string_view s) {
  if (s.empty()) return false;
  for (char c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-')) return false;
  return true;
}

}  // namespace

void apply_override(toml::table& root, std::string_view text, std::string_view file) {
  const std::string origin = "--set " + std::string(text);
  const std::string location = std::string(file) + " (" + origin + ")";
  auto bad = [&](const std::string& problem) { fail(location, problem); };

  const auto eq = text.find('=');
  if (eq == std::string_view::npos) bad("expected key=value");
  const std::string path(trim(text.substr(0, eq)));
  const std::string_view value = trim(text.substr(eq + 1));
  if (is_section(path))
    bad(path + " is a section: set one of its keys, as " + path + ".<key>=value");
  const KeySpec* key = find_key(path);
  if (!key) fail(location, "unknown key " + path + did_you_mean(path));  // noreturn: key is set
  if (value.empty()) bad(path + ": no value after '='");

  toml::table parsed;
  try {
    parsed = toml::parse("v = " + std::string(value), origin);
  } catch (const toml::parse_error& e) {
    if (!is_bare_word(value))
      bad(path + " = " + std::string(value) + ": not a TOML value (" +
          std::string(e.description()) + ")");
    parsed = toml::parse("v = \"" + std::string(value) + "\"", origin);
  }

  toml::table* target = &root;
  const auto dot = path.find('.');
  std::string name = path;
  if (dot != std::string::npos) {
    const std::string section = path.substr(0, dot);
    name = path.substr(dot + 1);
    if (!root.contains(section)) root.insert(section, toml::table{});
    target = root.get_as<toml::table>(section);
    if (!target) bad("cannot set " + path + ": " + section + " in the file is not a section");
  }
  target->insert_or_assign(name, std::move(*parsed.get("v")));
  // --set particles.positions=... on a case that reads a positions file replaces the file.
  for (std::string_view other : key->excludes) target->erase(other.substr(other.find('.') + 1));
}

}  // namespace mrf::io::detail

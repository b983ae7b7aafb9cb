#pragma once
// The merged case (file plus --set overrides) as a TOML table checked against the schema,
// with typed reads that fall back to the schema's defaults. Internal to io: the one place
// where toml++ types meet the schema, so no public header carries them.
#include <toml++/toml.h>

#include <array>
#include <mrfluid/io/config.hpp>
#include <string>
#include <string_view>
#include <vector>

namespace mrf::io::detail {

using Pair = std::array<double, 2>;

class CaseTable {
 public:
  /// Checks `root` against schema(): unknown sections and keys (with a suggestion), types,
  /// finiteness, ranges, required keys (those of `purpose` included). `file` names the
  /// case file in messages. Throws ConfigError.
  CaseTable(toml::table root, std::string file, Purpose purpose = Purpose::solve);

  /// True if the file or an override gives the key.
  bool has(std::string_view path) const;
  /// The value given, else the schema's default (a key without one must be present).
  std::string text(std::string_view path) const;
  double number(std::string_view path) const;
  int integer(std::string_view path) const;
  Pair pair(std::string_view path) const;
  std::vector<Pair> pairs(std::string_view path) const;

  /// Where to point a message about the key: its value's "file:line:column", else its
  /// section's, else the file.
  std::string where(std::string_view path) const;
  /// Throws ConfigError("<where>: <path> = <value>: <problem>") for a given key.
  [[noreturn]] void bad(std::string_view path, const std::string& problem) const;

  const toml::table& root() const { return root_; }
  const std::string& file() const { return file_; }
  /// Keys that were given but do not apply (domain.size for a free domain).
  const std::vector<std::string>& warnings() const { return warnings_; }

 private:
  void check_value(const toml::node& value, std::string_view path) const;
  void check_required(Purpose purpose);
  void check_below_radius() const;
  const toml::node* given(std::string_view path) const;
  const toml::node& value(std::string_view path) const;

  toml::table root_;
  std::string file_;
  std::vector<std::string> warnings_;
};

/// "case.toml:3:7" for a node parsed from the file; "case.toml (--set k=v)" for one from
/// an override (its source path is the override's text); `file` if it has no position.
std::string where(const toml::node& node, std::string_view file);
std::string where(const toml::source_region& source, std::string_view file);
/// The node as TOML text, shortened to a readable length.
std::string show(const toml::node& node);
/// Throws ConfigError("<location>: <message>").
[[noreturn]] void fail(const std::string& location, const std::string& message);

}  // namespace mrf::io::detail

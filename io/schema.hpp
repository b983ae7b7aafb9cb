#pragma once
// Every key a case file may hold, in one table: its type, allowed range, physical
// dimension and default. The parser validates against it (unknown keys, types, ranges,
// required keys), reads defaults from it and converts SI values with it, and
// docs/config.md carries the table that schema_markdown() prints (a test compares them),
// so code, checks and documentation cannot drift apart. A new section is a few more rows
// here plus the code that reads them.
//
//   for (const auto& key : mrf::io::schema()) std::cout << key.path << '\n';
//   const mrf::io::KeySpec* k = mrf::io::find_key("solver.accuracy");
#include <span>
#include <string>
#include <string_view>

namespace mrf::io {

/// What a key's value must be in the TOML file.
enum class ValueType {
  string,     ///< one of KeySpec::choices
  number,     ///< a finite float (an integer is accepted)
  integer,    ///< a TOML integer that fits an int
  pair,       ///< [a, b], two numbers
  pair_list,  ///< [[x, y], ...], any number of pairs of numbers
  path,       ///< a file name, relative to the case file's directory
};

/// What a number is measured in. Sets the SI -> reduced conversion (SPEC §4.2): with
/// units = "si", lengths are divided by the particle radius R and fields by H0.
/// A value given in si is divided by its unit (lengths by R, times by tau, ...); a default
/// is always in reduced units, so it stands for the same quantity in both systems
/// (dynamics.gap_min = 0.04 R is 0.04 * particles.radius metres in si).
enum class Dimension {
  none,            ///< dimensionless, or not a quantity
  length,          ///< R (reduced) or m (si)
  inverse_length,  ///< 1/R (reduced) or 1/m (si)
  field,           ///< H0 (reduced) or A/m (si)
  time,            ///< tau (reduced, SPEC §4.2) or s (si)
  force,           ///< force per unit length: mu0 H0^2 R (reduced) or N/m (si)
  // Material constants that only give reduced results an SI scale: read in si only, where
  // they are in SI units as written (no reduced unit exists for them).
  viscosity,  ///< Pa s
  density,    ///< kg/m^3
};

/// Allowed values of a number (every element of a pair); finiteness is always required.
enum class Range {
  any,
  positive,      ///< > 0
  non_negative,  ///< >= 0
  open_unit,     ///< in (0, 1)
  at_least_one,  ///< >= 1
  reynolds,      ///< in (0, 7.4): Lamb's drag 4 pi eta / log(7.4/Re) needs log(7.4/Re) > 0
  below_radius,  ///< in (0, R): a length (in the file's units) below the length unit
};

/// When a key must be present.
enum class Required {
  no,
  yes,
  in_si,    ///< when units = "si" (reduced units fall back to the default)
  in_box,   ///< when domain.kind = "box"; ignored, with a warning, otherwise
  either,   ///< exactly one of this key and its `excludes` partners
  in_run,   ///< by `mrfluid run` (a solve does without)
  si_only,  ///< never; read with units = "si", ignored with a warning otherwise
};

struct KeySpec {
  std::string_view path;  ///< dotted, "section.key"; top-level keys have no dot
  ValueType type;
  Dimension dimension = Dimension::none;
  Range range = Range::any;
  /// The default as TOML text, parsed where the key is absent; empty: no default (the
  /// key is required, or its absence means something that `meaning` says).
  std::string_view default_value = {};
  std::string_view meaning = {};
  std::span<const std::string_view> choices = {};  ///< string keys only
  Required required = Required::no;
  /// Keys of the same section that must not be given with this one (positions, file and
  /// count of [particles]); a --set of this key removes them, so an override can switch
  /// between them.
  std::span<const std::string_view> excludes = {};

  std::string_view section() const;  ///< "particles" for "particles.mu_r"; "" at top level
  std::string_view name() const;     ///< "mu_r" for "particles.mu_r"
};

/// All keys, in the order docs/config.md lists them.
std::span<const KeySpec> schema();

/// The key with this dotted path, or nullptr.
const KeySpec* find_key(std::string_view path);

/// True if some key lives in [name].
bool is_section(std::string_view name);

/// "a number > 0", "one of \"box\", \"free\"", ...: what a value of this key must be, as
/// error messages and the documentation say it.
std::string expectation(const KeySpec& key);

/// The unit column of the documentation: "R / m", "H0 / A/m", "1" (a dimensionless
/// number) or "–" (not a number).
std::string_view unit_text(const KeySpec& key);

/// The key reference of docs/config.md, a Markdown table, one row per key.
std::string schema_markdown();

}  // namespace mrf::io

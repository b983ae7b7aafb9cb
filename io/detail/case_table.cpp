#include <charconv>
#include <climits>
#include <cmath>
#include <mrfluid/io/config_error.hpp>
#include <mrfluid/io/detail/case_table.hpp>
#include <mrfluid/io/detail/suggest.hpp>
#include <mrfluid/io/schema.hpp>
#include <sstream>
#include <stdexcept>

namespace mrf::io::detail {

namespace {

// The schema's defaults, parsed once, keyed by dotted path.
const toml::table& defaults() {
  static const toml::table table = [] {
    toml::table t;
    for (const KeySpec& key : schema()) {
      if (key.default_value.empty()) continue;
      auto parsed =
          toml::parse("v = " + std::string(key.default_value), std::string_view("schema default"));
      t.insert(std::string(key.path), std::move(*parsed.get("v")));
    }
    return t;
  }();
  return table;
}

bool in_range(double v, Range range) {
  switch (range) {
    case Range::any:
      return true;
    case Range::positive:
      return v > 0;
    case Range::non_negative:
      return v >= 0;
    case Range::open_unit:
      return v > 0 && v < 1;
    case Range::at_least_one:
      return v >= 1;
    case Range::reynolds:
      return v > 0 && v < 7.4;
    case Range::below_radius:  // the bound R is checked once the units are known
      return v > 0;
  }
  return false;
}

// A key's own position; a key set by an override has none, so its value's.
std::string where_key(const toml::key& key, const toml::node& value, std::string_view file) {
  return key.source().begin.line ? where(key.source(), file) : where(value, file);
}

// "<where>: <path> = <value>: <problem>"
[[noreturn]] void bad_value(const toml::node& node, std::string_view file, std::string_view path,
                            const std::string& problem) {
  fail(where(node, file), std::string(path) + " = " + show(node) + ": " + problem);
}

}  // namespace

std::string where(const toml::source_region& src, std::string_view file) {
  if (!src.path || src.begin.line == 0) return std::string(file);
  if (*src.path != file) return std::string(file) + " (" + *src.path + ")";
  return std::string(file) + ":" + std::to_string(src.begin.line) + ":" +
         std::to_string(src.begin.column);
}

std::string where(const toml::node& node, std::string_view file) {
  return where(node.source(), file);
}

std::string show(const toml::node& node) {
  if (node.is_table()) return "a table";
  if (const auto* s = node.as_string()) {
    // Double quotes, as the messages quote the choices (toml++ prints 'literal' strings).
    std::string quoted = "\"";
    for (char c : s->get()) quoted += c == '"' || c == '\\' ? std::string{'\\', c} : std::string{c};
    return quoted + "\"";
  }
  if (const auto* f = node.as_floating_point()) {
    // The shortest text that reads back as the value ("2e-06", not toml++'s
    // "1.9999999999999999e-06"), with ".0" where it would look like an integer.
    char buffer[32];
    std::string text(buffer, std::to_chars(buffer, buffer + sizeof buffer, f->get()).ptr);
    if (text.find_first_of(".eni") == std::string::npos) text += ".0";
    return text;
  }
  std::ostringstream os;
  node.visit([&](const auto& n) { os << n; });
  std::string text = os.str();
  constexpr std::size_t kMax = 60;
  if (text.size() > kMax) text = text.substr(0, kMax - 3) + "...";
  return text;
}

void fail(const std::string& location, const std::string& message) {
  throw ConfigError(location + ": " + message);
}

CaseTable::CaseTable(toml::table root, std::string file, Purpose purpose)
    : root_(std::move(root)), file_(std::move(file)) {
  for (auto&& [key, node] : root_) {
    const std::string path(key.str());
    if (find_key(path)) {
      check_value(node, path);
    } else if (is_section(path)) {
      const toml::table* section = node.as_table();
      if (!section) bad_value(node, file_, path, "expected a section [" + path + "]");
      for (auto&& [sub_key, sub_node] : *section) {
        const std::string sub = path + "." + std::string(sub_key.str());
        if (!find_key(sub))
          fail(where_key(sub_key, sub_node, file_), "unknown key " + sub + did_you_mean(sub));
        check_value(sub_node, sub);
      }
    } else {
      fail(where_key(key, node, file_),
           (node.is_table() ? "unknown section [" + path + "]" : "unknown key " + path) +
               did_you_mean(path));
    }
  }
  check_required(purpose);
  check_below_radius();
}

void CaseTable::check_value(const toml::node& node, std::string_view path) const {
  const KeySpec& key = *find_key(path);
  const std::string expected = "expected " + expectation(key);
  // One number, alone or inside a pair; `at` names it ("particles.positions[3]").
  auto check_number = [&](const toml::node& n, std::string_view at, const std::string& wanted) {
    if (!n.is_number()) bad_value(n, file_, at, wanted);
    const double v = *n.value<double>();
    if (!std::isfinite(v)) bad_value(n, file_, at, "not finite; " + wanted);
    if (!in_range(v, key.range)) bad_value(n, file_, at, wanted);
  };
  // An element of a list is judged by itself: "expected a pair [x, y] of numbers".
  auto check_pair = [&](const toml::node& n, std::string_view at, const std::string& wanted) {
    const toml::array* a = n.as_array();
    if (!a || a->size() != 2 || !(*a)[0].is_number() || !(*a)[1].is_number())
      bad_value(n, file_, at, wanted);
    for (const toml::node& element : *a) check_number(element, at, wanted);
  };

  switch (key.type) {
    case ValueType::string: {
      const auto s = node.value_exact<std::string>();
      bool known = false;
      for (std::string_view choice : key.choices) known = known || (s && *s == choice);
      if (!known) bad_value(node, file_, path, expected);
      break;
    }
    case ValueType::path: {
      const auto s = node.value_exact<std::string>();
      if (!s || s->empty()) bad_value(node, file_, path, expected);
      break;
    }
    case ValueType::number:
      check_number(node, path, expected);
      break;
    case ValueType::integer: {
      const auto v = node.value_exact<std::int64_t>();
      if (!v || *v < INT_MIN || *v > INT_MAX || !in_range(double(*v), key.range))
        bad_value(node, file_, path, expected);
      break;
    }
    case ValueType::pair:
      check_pair(node, path, expected);
      break;
    case ValueType::pair_list: {
      const toml::array* list = node.as_array();
      if (!list) bad_value(node, file_, path, expected);
      for (std::size_t i = 0; i < list->size(); ++i)
        check_pair(*list->get(i), std::string(path) + "[" + std::to_string(i) + "]",
                   "expected a pair [x, y] of numbers");
      break;
    }
  }
}

void CaseTable::check_required(Purpose purpose) {
  const bool si = text("units") == "si";
  const bool box = text("domain.kind") == "box";
  auto missing = [&](const KeySpec& key, const std::string& why) {
    fail(where(key.path), "missing required key " + std::string(key.path) + why);
  };
  auto ignored = [&](const KeySpec& key, const std::string& why) {
    warnings_.push_back(where(key.path) + ": " + std::string(key.path) + " is ignored: " + why);
  };
  for (const KeySpec& key : schema()) {
    const bool present = has(key.path);
    switch (key.required) {
      case Required::no:
        break;
      case Required::yes:
        if (!present) missing(key, "");
        break;
      case Required::in_si:
        if (si && !present) missing(key, " (required with units = \"si\")");
        break;
      case Required::in_box:
        if (box && !present) missing(key, " (required when domain.kind = \"box\")");
        if (!box && present) ignored(key, "domain.kind is not \"box\"");
        break;
      case Required::either: {
        std::string alternatives;
        bool any = present;
        for (std::string_view other : key.excludes) {
          if (present && has(other))
            fail(where(other), std::string(key.path) + " and " + std::string(other) +
                                   " are both given; give one of them");
          any = any || has(other);
          alternatives.append(alternatives.empty() ? " (or " : " or ").append(other);
        }
        if (!any) missing(key, alternatives + ")");
        break;
      }
      case Required::in_run:
        if (purpose == Purpose::run && !present) missing(key, " (required by mrfluid run)");
        break;
      case Required::si_only:
        // In reduced units the case has no SI scale for these to act on.
        if (!si && present) ignored(key, "units is not \"si\" (it only converts results to SI)");
        break;
    }
  }
}

// A length below the length unit R: in si the radius as given in metres, else 1.
void CaseTable::check_below_radius() const {
  const bool si = text("units") == "si";
  const double radius = si ? number("particles.radius") : 1.0;
  for (const KeySpec& key : schema()) {
    if (key.range != Range::below_radius || !has(key.path) || number(key.path) < radius) continue;
    std::ostringstream unit;
    if (si)
      unit << " (R = particles.radius = " << radius << " m)";
    else
      unit << " (R = 1 in reduced units)";
    bad(key.path, "expected " + expectation(key) + unit.str());
  }
}

const toml::node* CaseTable::given(std::string_view path) const {
  const auto dot = path.find('.');
  if (dot == std::string_view::npos) return root_.get(path);
  const toml::table* section = root_.get_as<toml::table>(path.substr(0, dot));
  return section ? section->get(path.substr(dot + 1)) : nullptr;
}

const toml::node& CaseTable::value(std::string_view path) const {
  if (const toml::node* n = given(path)) return *n;
  if (const toml::node* n = defaults().get(path)) return *n;
  // Only a bug gets here: required keys were checked in the constructor.
  throw std::logic_error("mrf::io: no value and no default for " + std::string(path));
}

bool CaseTable::has(std::string_view path) const {
  return given(path) != nullptr;
}

std::string CaseTable::text(std::string_view path) const {
  return *value(path).value_exact<std::string>();
}

double CaseTable::number(std::string_view path) const {
  return *value(path).value<double>();
}

int CaseTable::integer(std::string_view path) const {
  return int(*value(path).value_exact<std::int64_t>());
}

Pair CaseTable::pair(std::string_view path) const {
  const toml::array& a = *value(path).as_array();
  return {*a[0].value<double>(), *a[1].value<double>()};
}

std::vector<Pair> CaseTable::pairs(std::string_view path) const {
  std::vector<Pair> out;
  for (const toml::node& element : *value(path).as_array()) {
    const toml::array& a = *element.as_array();
    out.push_back({*a[0].value<double>(), *a[1].value<double>()});
  }
  return out;
}

void CaseTable::bad(std::string_view path, const std::string& problem) const {
  bad_value(value(path), file_, path, problem);
}

std::string CaseTable::where(std::string_view path) const {
  if (const toml::node* n = given(path)) return detail::where(*n, file_);
  const auto dot = path.find('.');
  if (dot != std::string_view::npos)
    if (const toml::node* section = root_.get(path.substr(0, dot)))
      return detail::where(*section, file_);
  return file_;
}

}  // namespace mrf::io::detail

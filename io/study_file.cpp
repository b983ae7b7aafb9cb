// Study file -> StudyPlan. A small schema of its own (cases, seeds, set, [quick]); the
// overrides are checked by the case files' own --set parser, so a study names a wrong key
// as soon as it is read, not when its first run starts.
#include <toml++/toml.h>

#include <algorithm>
#include <cctype>
#include <fstream>
#include <mrfluid/io/config_error.hpp>
#include <mrfluid/io/detail/case_table.hpp>
#include <mrfluid/io/detail/overrides.hpp>
#include <mrfluid/io/study_file.hpp>
#include <set>
#include <sstream>

namespace mrf::io {

namespace {

namespace fs = std::filesystem;
using detail::fail;

// The keys of a study file and of its [quick] table (docs/config.md, "Study files").
constexpr std::string_view kTopKeys[] = {"cases", "seeds", "set", "quick", "vary"};
constexpr std::string_view kQuickKeys[] = {"cases", "seeds", "set", "scale", "vary"};
constexpr std::string_view kVaryKeys[] = {"key", "values", "names"};

// A tag goes into directory names: letters, digits and . _ + - only.
bool safe_tag(std::string_view tag) {
  return !tag.empty() && std::all_of(tag.begin(), tag.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '+' ||
           c == '-';
  });
}

class StudyReader {
 public:
  StudyReader(std::string file) : file_(std::move(file)) {}

  void check_keys(const toml::table& table, std::span<const std::string_view> known,
                  std::string_view prefix) const {
    for (const auto& [key, value] : table) {
      if (std::find(known.begin(), known.end(), key.str()) != known.end()) continue;
      std::string list;
      for (std::string_view k : known) list += (list.empty() ? "" : ", ") + std::string(k);
      std::string owner = "a study file";
      if (!prefix.empty()) {  // "[vary]" for "vary."
        owner = "[";
        owner.append(prefix.substr(0, prefix.size() - 1));
        owner += ']';
      }
      fail(detail::where(key.source(), file_), "unknown key " + std::string(prefix) +
                                                   std::string(key.str()) + " (" + owner + " has " +
                                                   list + ")");
    }
  }

  // An array of `what` at `path` (non-empty unless `may_be_empty`); each element checked by
  // `element`.
  template <class Element>
  void array(const toml::table& table, std::string_view key, std::string_view path,
             std::string_view what, Element&& element, bool may_be_empty = false) const {
    const toml::node* node = table.get(key);
    if (!node) return;
    const toml::array* list = node->as_array();
    if (!list || (list->empty() && !may_be_empty))
      bad(*node, path,
          std::string(may_be_empty ? "expected a list of " : "expected a non-empty list of ") +
              std::string(what));
    for (const toml::node& item : *list) element(item);
  }

  std::vector<StudyCase> cases(const toml::table& table, std::string_view path) const {
    std::vector<StudyCase> found;
    std::set<std::string> stems;
    array(table, "cases", path, "case file names (strings)", [&](const toml::node& item) {
      const auto* name = item.as_string();
      if (!name) bad(item, path, "expected a case file name (string)");
      fs::path file = name->get();
      if (file.is_relative()) file = fs::path(file_).parent_path() / file;
      std::error_code error;
      if (!fs::is_regular_file(file, error))
        bad(item, path, "no such case file (" + file.string() + ")");
      StudyCase c{file, detail::where(item, file_), file.stem().string()};
      if (!stems.insert(c.stem).second)
        bad(item, path, "a second case named " + c.stem + ": the runs' directories would clash");
      found.push_back(std::move(c));
    });
    return found;
  }

  std::vector<long> seeds(const toml::table& table, std::string_view path) const {
    std::vector<long> found;
    array(table, "seeds", path, "integers >= 0", [&](const toml::node& item) {
      const auto* seed = item.as_integer();
      if (!seed || seed->get() < 0) bad(item, path, "expected an integer >= 0");
      if (std::find(found.begin(), found.end(), seed->get()) != found.end())
        bad(item, path, "the seed is listed twice");
      found.push_back(static_cast<long>(seed->get()));
    });
    return found;
  }

  // Each "key=value" is tried on an empty case, so that an unknown key or a value that is
  // not TOML is reported here, at its line.
  void overrides(const toml::table& table, std::string_view path,
                 std::vector<std::string>& out) const {
    array(
        table, "set", path, "overrides \"section.key=value\"",
        [&](const toml::node& item) {
          const auto* text = item.as_string();
          if (!text) bad(item, path, "expected an override \"section.key=value\" (string)");
          toml::table scratch;
          detail::apply_override(scratch, text->get(),
                                 detail::where(item, file_) + ": " + std::string(path));
          if (text->get().starts_with("particles.seed"))
            bad(item, path, "particles.seed is the study's: give the seeds in `seeds`");
          out.push_back(text->get());
        },
        true);
  }

  // [vary]: key, values (scalars, distinct) and optional names; each value's override is
  // tried on an empty case as `set`'s are.
  // `path` is "vary" or "quick.vary".
  void vary(const toml::node& node, std::string_view path, StudyPlan& plan) const {
    const std::string p(path);
    const toml::table* table = node.as_table();
    if (!table) bad(node, path, "expected a table [" + p + "]");
    check_keys(*table, kVaryKeys, p + ".");
    const toml::node* key = table->get("key");
    if (!key) fail(detail::where(node, file_), p + ".key: required, the case key to vary");
    if (!key->is_string() || key->as_string()->get().find('=') != std::string::npos)
      bad(*key, p + ".key", "expected a case key \"section.key\" (string)");
    plan.vary_key = key->as_string()->get();
    if (plan.vary_key.starts_with("particles.seed"))
      bad(*key, p + ".key", "particles.seed is the study's: give the seeds in `seeds`");
    if (!table->get("values")) fail(detail::where(node, file_), p + ".values: required");
    std::vector<StudyVariant> variants;
    const std::string leaf = plan.vary_key.substr(plan.vary_key.rfind('.') + 1);
    array(*table, "values", p + ".values", "values", [&](const toml::node& item) {
      if (!(item.is_number() || item.is_boolean() || item.is_string()))
        bad(item, p + ".values", "expected a number, a boolean or a string");
      StudyVariant v;
      v.value = detail::show(item);
      for (const auto& other : variants)
        if (other.value == v.value) bad(item, p + ".values", "the value is listed twice");
      v.override = plan.vary_key + "=" + v.value;
      toml::table scratch;
      detail::apply_override(scratch, v.override, detail::where(item, file_) + ": " + p);
      std::string plain = v.value;
      std::erase(plain, '"');
      v.tag = leaf + "-" + plain;
      variants.push_back(std::move(v));
    });
    std::size_t n = 0;
    array(*table, "names", p + ".names", "names (strings)", [&](const toml::node& item) {
      const auto* name = item.as_string();
      if (!name || !safe_tag(name->get()))
        bad(item, p + ".names",
            "expected a name of letters, digits and . _ + - (it goes into the runs' directory "
            "names)");
      if (n >= variants.size()) bad(item, p + ".names", "more names than values");
      for (std::size_t k = 0; k < n; ++k)
        if (variants[k].tag == name->get()) bad(item, p + ".names", "the name is listed twice");
      variants[n++].tag = name->get();
    });
    if (table->get("names") && n < variants.size())
      bad(*table->get("names"), p + ".names", "one name per value");
    for (const auto& v : variants)
      if (!safe_tag(v.tag))
        fail(detail::where(node, file_),
             p + ": the value " + v.value + " cannot name a directory; give " + p + ".names");
    plan.variants = std::move(variants);
  }

  [[noreturn]] void bad(const toml::node& node, std::string_view path,
                        const std::string& problem) const {
    fail(detail::where(node, file_),
         std::string(path) + " = " + detail::show(node) + ": " + problem);
  }

  const std::string& file() const { return file_; }

 private:
  std::string file_;
};

}  // namespace

StudyPlan parse_study(std::string_view toml_text, std::string_view source_name, bool quick) {
  const StudyReader reader{std::string(source_name)};
  toml::table root;
  try {
    root = toml::parse(toml_text, source_name);
  } catch (const toml::parse_error& e) {
    fail(detail::where(e.source(), reader.file()),
         "TOML syntax error: " + std::string(e.description()));
  }
  reader.check_keys(root, kTopKeys, "");
  StudyPlan plan;
  plan.source = reader.file();
  plan.quick = quick;
  plan.cases = reader.cases(root, "cases");
  if (plan.cases.empty()) fail(reader.file(), "cases: required, the list of case files");
  plan.seeds = reader.seeds(root, "seeds");
  if (plan.seeds.empty()) plan.seeds = {1};
  reader.overrides(root, "set", plan.overrides);
  if (const toml::node* vary = root.get("vary")) reader.vary(*vary, "vary", plan);

  const toml::node* quick_node = root.get("quick");
  if (!quick_node) return plan;
  const toml::table* q = quick_node->as_table();
  if (!q) reader.bad(*quick_node, "quick", "expected a table [quick]");
  reader.check_keys(*q, kQuickKeys, "quick.");
  // Read (and so checked) with or without --quick: a broken variant is found at once.
  auto cases = reader.cases(*q, "quick.cases");
  auto seeds = reader.seeds(*q, "quick.seeds");
  std::vector<std::string> sets;
  reader.overrides(*q, "quick.set", sets);
  double scale = 1;
  if (const toml::node* s = q->get("scale")) {
    const auto value = s->value<double>();
    if (!value || !(*value > 0 && *value <= 1))
      reader.bad(*s, "quick.scale", "expected a number in (0, 1]");
    scale = *value;
    if (quick) plan.where_scale = detail::where(*s, reader.file());
  }
  StudyPlan quick_vary;
  if (const toml::node* vary = q->get("vary")) reader.vary(*vary, "quick.vary", quick_vary);
  if (!quick) return plan;
  if (!quick_vary.vary_key.empty()) {
    plan.vary_key = std::move(quick_vary.vary_key);
    plan.variants = std::move(quick_vary.variants);
  }
  if (!cases.empty()) plan.cases = std::move(cases);
  if (!seeds.empty()) plan.seeds = std::move(seeds);
  plan.overrides.insert(plan.overrides.end(), sets.begin(), sets.end());
  plan.scale = scale;
  return plan;
}

StudyPlan load_study(const fs::path& file, bool quick) {
  std::ifstream in(file, std::ios::binary);
  if (!in || fs::is_directory(file))
    throw ConfigError(file.string() + ": cannot read the study file");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_study(text.str(), file.string(), quick);
}

}  // namespace mrf::io

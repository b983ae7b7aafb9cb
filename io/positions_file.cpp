#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <mrfluid/io/config_error.hpp>
#include <mrfluid/io/detail/text.hpp>
#include <mrfluid/io/positions_file.hpp>
#include <string>

namespace mrf::io {

namespace {

using detail::trim;

// The fields of a line: separated by commas if it has any (empty fields kept, so "1,,2"
// is an error), else by runs of blanks.
std::vector<std::string_view> fields(std::string_view line) {
  std::vector<std::string_view> out;
  const bool csv = line.find(',') != std::string_view::npos;
  std::size_t begin = 0;
  while (begin <= line.size()) {
    const std::size_t end =
        std::min(csv ? line.find(',', begin) : line.find_first_of(" \t\r", begin), line.size());
    const std::string_view field = trim(line.substr(begin, end - begin));
    if (csv || !field.empty()) out.push_back(field);
    begin = end + 1;
  }
  return out;
}

bool parse_number(std::string_view s, double& v) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  return ec == std::errc{} && end == s.data() + s.size() && !s.empty();
}

}  // namespace

std::vector<std::array<double, 2>> read_positions(std::istream& in, std::string_view name) {
  std::vector<std::array<double, 2>> out;
  std::string line;
  bool first_data_line = true;
  for (std::size_t number = 1; std::getline(in, line); ++number) {
    std::string_view text(line);
    if (const auto hash = text.find('#'); hash != std::string_view::npos)
      text = text.substr(0, hash);
    const auto f = fields(text);
    if (f.empty()) continue;
    std::array<double, 2> p{};
    const bool ok = f.size() == 2 && parse_number(f[0], p[0]) && parse_number(f[1], p[1]);
    // A header names the columns: its first field starts with a letter or a quote.
    const bool header =
        first_data_line && !ok && !f[0].empty() &&
        (std::isalpha(static_cast<unsigned char>(f[0].front())) || f[0].front() == '"');
    first_data_line = false;
    if (header) continue;
    const std::string at = std::string(name) + ":" + std::to_string(number) + ": ";
    if (!ok) throw ConfigError(at + "expected two numbers x,y, found '" + std::string(text) + "'");
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]))
      throw ConfigError(at + "position is not finite: '" + std::string(text) + "'");
    out.push_back(p);
  }
  if (in.bad()) throw ConfigError(std::string(name) + ": read error");
  return out;
}

std::vector<std::array<double, 2>> read_positions(const std::filesystem::path& file) {
  if (std::filesystem::is_directory(file))
    throw ConfigError(file.string() + ": cannot read positions file: it is a directory");
  std::ifstream in(file);
  if (!in)
    throw ConfigError(file.string() + ": cannot open positions file (" + std::strerror(errno) +
                      ")");
  return read_positions(in, file.string());
}

}  // namespace mrf::io

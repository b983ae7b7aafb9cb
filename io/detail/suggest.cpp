#include <algorithm>
#include <mrfluid/io/detail/suggest.hpp>
#include <mrfluid/io/schema.hpp>
#include <vector>

namespace mrf::io::detail {

namespace {

// Levenshtein distance, case-insensitive (a key typed "H0" where "h0" is meant, or back).
std::size_t edit_distance(std::string_view a, std::string_view b) {
  auto lower = [](char c) { return c >= 'A' && c <= 'Z' ? char(c - 'A' + 'a') : c; };
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min(
          {row[j] + 1, row[j - 1] + 1, diagonal + (lower(a[i - 1]) == lower(b[j - 1]) ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

std::string_view leaf(std::string_view path) {
  const auto dot = path.rfind('.');
  return dot == std::string_view::npos ? path : path.substr(dot + 1);
}

}  // namespace

std::string did_you_mean(std::string_view path) {
  // Candidates: every key, and every section name (for a mistyped [section]).
  std::vector<std::string_view> candidates;
  for (const KeySpec& key : schema()) {
    candidates.push_back(key.path);
    if (!key.section().empty()) candidates.push_back(key.section());
  }
  std::string_view best;
  std::size_t best_distance = std::max<std::size_t>(2, path.size() / 4) + 1;
  for (std::string_view candidate : candidates) {
    if (candidate == path) continue;
    // The right name in the wrong section ("field.mu_r") counts as one edit.
    const std::size_t d = leaf(candidate) == leaf(path) && candidate.find('.') != candidate.npos
                              ? 1
                              : edit_distance(path, candidate);
    if (d < best_distance) best = candidate, best_distance = d;
  }
  return best.empty() ? std::string{} : " (did you mean " + std::string(best) + "?)";
}

}  // namespace mrf::io::detail

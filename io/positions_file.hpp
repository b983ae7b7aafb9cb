#pragma once
// Particle centres from a text file, the alternative to listing them in the case file
// (particles.file): one "x,y" (or "x y") per line, '#' starts a comment, blank lines are
// skipped, and the first non-comment line may be a header ("x,y"). The numbers are in the
// case file's units; conversion to reduced units is the caller's.
//
//   auto centres = mrf::io::read_positions("initial.csv");   // {{x0, y0}, {x1, y1}, ...}
#include <array>
#include <filesystem>
#include <istream>
#include <string_view>
#include <vector>

namespace mrf::io {

/// Throws ConfigError naming the file and the line ("initial.csv:7: expected two numbers
/// x,y, found '1.5,abc'") for an unreadable file, a malformed line, a non-finite number.
std::vector<std::array<double, 2>> read_positions(const std::filesystem::path& file);

/// The same from a stream; `name` stands for the file in messages.
std::vector<std::array<double, 2>> read_positions(std::istream& in, std::string_view name);

}  // namespace mrf::io

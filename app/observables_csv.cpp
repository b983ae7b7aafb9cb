#include "observables_csv.hpp"

#include <charconv>
#include <fstream>
#include <iterator>
#include <mrfluid/io/config_error.hpp>
#include <mrfluid/io/units.hpp>
#include <stdexcept>
#include <string>

#include "output_dir.hpp"

namespace mrf::app {

namespace {

// The shortest text that reads back as the same double: no digits lost, none invented.
void put(std::string& row, double v) {
  char buffer[32];
  const auto end = std::to_chars(buffer, buffer + sizeof buffer, v).ptr;
  row.append(buffer, end).push_back(',');
}

void put(std::string& row, long v) {
  row.append(std::to_string(v)).push_back(',');
}

}  // namespace

std::vector<std::pair<std::string_view, std::string_view>> observables_units(const io::Case& c) {
  const auto u = io::unit_names(c);
  return {{"step", "1"},
          {"t", u.time},
          {"dt", u.time},
          {"mu_eff", "1"},
          {"mu_eff_flux", "1"},
          {"kinetic_energy", u.kinetic_energy},
          {"min_gap", u.length},
          {"lyapunov", u.energy},
          {"gmres_iterations", "1"},
          {"gmres_residual", "1"},
          {"rejected", "1"},
          {"clusters", "1"},
          {"mean_cluster", "particles"},
          {"largest_cluster", "particles"},
          {"bond_orientation", "1"},
          {"wall_seconds", "s"}};
}

ObservablesCsv::ObservablesCsv(const std::filesystem::path& file, const io::Case& c,
                               std::ios::openmode mode)
    : file_(file),
      out_(file, std::ios::binary | mode),
      box_(c.problem.domain == bem::Domain::box),
      time_(io::time_unit(c)),
      length_(io::length_unit(c)),
      energy_(io::energy_unit(c)),
      kinetic_energy_(io::kinetic_energy_unit(c)) {
  if (!out_) throw std::runtime_error(file_.string() + ": cannot write");
}

ObservablesCsv::ObservablesCsv(const std::filesystem::path& file, const io::Case& c)
    : ObservablesCsv(file, c, std::ios::trunc) {
  out_ << kObservablesHeader << '\n' << std::flush;
  if (!out_) throw std::runtime_error(file_.string() + ": cannot write");
}

ObservablesCsv ObservablesCsv::resume(const std::filesystem::path& file, const io::Case& c,
                                      long last_step) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw io::ConfigError(file.string() + ": cannot read the observables to continue");
  const std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  const std::string header = std::string(kObservablesHeader) + '\n';
  if (text.compare(0, header.size(), header) != 0)
    throw io::ConfigError(file.string() + ": the first line is not the header of observables.csv");
  // Whole rows of steps 1, 2, ... up to last_step; the row of a step, once written, is
  // the same in the continued run, so what follows is dropped and written again.
  std::size_t end = header.size();
  long step = 0;
  while (step < last_step) {
    const std::size_t newline = text.find('\n', end);
    if (newline == std::string::npos) break;
    long row_step = -1;
    std::from_chars(text.data() + end, text.data() + newline, row_step);
    if (row_step != step + 1) break;
    step = row_step, end = newline + 1;
  }
  if (step != last_step)
    throw io::ConfigError(file.string() + ": rows up to step " + std::to_string(step) +
                          " only, and the checkpoint is at step " + std::to_string(last_step));
  if (end != text.size()) write_file_atomically(file, std::string_view(text).substr(0, end));
  return ObservablesCsv(file, c, std::ios::app);
}

void ObservablesCsv::append(const dynamics::Observables& o) {
  std::string row;
  put(row, o.step);
  put(row, o.t * time_);
  put(row, o.dt * time_);
  if (box_) {
    put(row, o.mu_eff);
    put(row, o.mu_eff_flux);
  } else {
    row += ",,";
  }
  put(row, o.kinetic_energy * kinetic_energy_);
  put(row, o.min_gap * length_);
  put(row, o.lyapunov * energy_);
  put(row, long(o.gmres_iterations));
  put(row, o.gmres_residual);
  put(row, o.rejected);
  put(row, long(o.clusters));
  put(row, o.mean_cluster);
  put(row, o.largest_cluster);
  put(row, o.bond_orientation);
  put(row, o.wall_seconds);
  row.back() = '\n';
  out_ << row << std::flush;
  if (!out_) throw std::runtime_error(file_.string() + ": cannot write");
}

}  // namespace mrf::app

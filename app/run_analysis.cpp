#include "run_analysis.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <limits>
#include <mrfluid/dynamics/relaxation_fit.hpp>
#include <mrfluid/io/config.hpp>
#include <mrfluid/io/units.hpp>
#include <numbers>
#include <set>
#include <sstream>
#include <stdexcept>

namespace mrf::app {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr const char* kSaturation = "A (1 - exp(-t/t1)) + C";
constexpr const char* kDecay = "A exp(-t/t1) + C";
constexpr const char* kPowerLaw = "A phi^-n + C";

// JSON has no NaN or infinity: an undetermined value is null.
json number(double v) {
  return std::isfinite(v) ? json(v) : json(nullptr);
}

std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> fields;
  for (std::size_t start = 0;;) {
    const std::size_t comma = line.find(',', start);
    fields.push_back(line.substr(start, comma - start));
    if (comma == std::string_view::npos) return fields;
    start = comma + 1;
  }
}

json parameter(const dynamics::FitParameter& p, const std::string& unit) {
  return {{"value", number(p.value)}, {"std_error", number(p.std_error)}, {"unit", unit}};
}

json statistics(const dynamics::FitStatistics& s) {
  json covariance = json::array();
  for (const auto& row : s.covariance) {
    json r = json::array();
    for (double v : row) r.push_back(number(v));
    covariance.push_back(r);
  }
  return {{"points", s.points}, {"rss", number(s.rss)},         {"converged", s.converged},
          {"status", s.status}, {"evaluations", s.evaluations}, {"covariance", covariance}};
}

json relaxation_json(const char* model, const dynamics::RelaxationFit& f, const std::string& y_unit,
                     const std::string& time_unit) {
  json j = {{"model", model},
            {"A", parameter(f.A, y_unit)},
            {"t1", parameter(f.t1, time_unit)},
            {"C", parameter(f.C, y_unit)}};
  j.update(statistics(f.stats));
  return j;
}

// One fit of SPEC §5, or why there is none.
template <class Fit>
json try_fit(const char* model, Fit&& fit) {
  try {
    return fit();
  } catch (const std::invalid_argument& e) {
    return {{"model", model}, {"error", e.what()}};
  }
}

// phi = sum of pi R_k² over the box's area; null in free space, which has no area.
json area_fraction(const io::Case& c) {
  const bem::Problem& p = c.problem;
  if (p.domain != bem::Domain::box) return nullptr;
  double covered = 0;
  for (const auto& particle : p.particles)
    covered += std::numbers::pi * particle.radius * particle.radius;
  return covered / (p.Lx * p.Ly);
}

std::string run_name(const fs::path& dir) {
  const fs::path normal = dir.lexically_normal();
  return (normal.has_filename() ? normal.filename() : normal.parent_path().filename()).string();
}

void require_file(const fs::path& dir, const char* file) {
  if (!fs::is_regular_file(dir / file))
    throw io::ConfigError(dir.string() + ": not the output directory of a run (no " + file + ")");
}

json analyze_run(const fs::path& dir, double t_min) {
  if (!fs::is_directory(dir)) throw io::ConfigError(dir.string() + ": no such directory");
  require_file(dir, "config.toml");
  require_file(dir, "observables.csv");
  const io::Case c = io::load_case(dir / "config.toml");
  const auto names = io::unit_names(c);
  const double length = io::length_unit(c);
  const bem::Problem& p = c.problem;
  const ObservableSeries series = read_observables(dir / "observables.csv");
  return {{"dir", dir.string()},
          {"name", run_name(dir)},
          {"completed", fs::exists(dir / "summary.json")},
          {"particles", p.particles.size()},
          {"area_fraction", area_fraction(c)},
          // For drawing, in the run's length unit: the (first) radius and the box [Lx, Ly].
          {"radius", p.particles.empty() ? json(nullptr) : json(p.particles[0].radius * length)},
          {"box", p.domain == bem::Domain::box ? json::array({p.Lx * length, p.Ly * length})
                                               : json(nullptr)},
          {"units",
           {{"system", names.system},
            {"length", names.length},
            {"time", names.time},
            {"kinetic_energy", names.kinetic_energy}}},
          {"rows", series.t.size()},
          {"t_min", t_min},
          {"fits", relaxation_fits(series, t_min, std::string(names.time),
                                   std::string(names.kinetic_energy))}};
}

// t1(phi) across the runs whose fit of `observable` converged (seed eq. 4.2).
json power_law(const json& runs, const std::string& observable) {
  std::vector<double> phi, t1, sigma;
  std::set<double> fractions;
  std::set<std::string> time_units;
  json used = json::array();
  for (const json& run : runs) {
    const json& fit = run["fits"][observable];
    if (run["area_fraction"].is_null() || !fit.value("converged", false)) continue;
    phi.push_back(run["area_fraction"].get<double>());
    t1.push_back(fit["t1"]["value"].get<double>());
    const json& error = fit["t1"]["std_error"];
    sigma.push_back(error.is_null() ? 0.0 : error.get<double>());
    fractions.insert(phi.back());
    time_units.insert(run["units"]["time"].get<std::string>());
    used.push_back(run["name"]);
  }
  if (time_units.size() > 1)
    return {{"model", kPowerLaw}, {"error", "the runs' times are in different units (tau and s)"}};
  if (fractions.size() < 3)
    return {{"model", kPowerLaw},
            {"error", "needs converged fits at 3 distinct area fractions, has " +
                          std::to_string(fractions.size())}};
  const std::string time_unit = *time_units.begin();
  return try_fit(kPowerLaw, [&] {
    // Weighted by the runs' standard errors where every run has one (docs/analysis.md).
    const bool weighted = std::all_of(sigma.begin(), sigma.end(), [](double s) { return s > 0; });
    const auto f = dynamics::fit_power_law(phi, t1, weighted ? sigma : std::vector<double>{});
    json j = {{"model", kPowerLaw},
              {"A", parameter(f.A, time_unit)},
              {"n", parameter(f.n, "1")},
              {"C", parameter(f.C, time_unit)}};
    j.update(statistics(f.stats));
    j["runs"] = used;
    j["area_fractions"] = phi;
    j["t1"] = t1;
    j["t1_std_error"] = sigma;
    j["weighted"] = weighted;
    j["without_offset"] = power_law_without_offset(phi, t1, sigma, time_unit);
    return j;
  });
}

void warn_about(const std::string& what, const json& fit) {
  if (fit.contains("error"))
    std::cerr << "mrfluid: warning: " << what << ": no fit: " << fit["error"].get<std::string>()
              << '\n';
  else if (!fit["converged"].get<bool>())
    std::cerr << "mrfluid: warning: " << what << ": " << fit["status"].get<std::string>() << '\n';
}

std::string format(const char* spec, double v) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, spec, v);
  return buffer;
}

// "0.2501 ± 0.0012 s"; "0.2501 (no error estimate)" where there is none.
std::string with_error(const json& p) {
  std::string s = p["value"].is_null() ? "-" : format("%.4g", p["value"].get<double>());
  s += p["std_error"].is_null() ? " (±?)" : " ± " + format("%.2g", p["std_error"].get<double>());
  const std::string unit = p["unit"].get<std::string>();
  if (unit != "1") s += " " + unit;
  return s;
}

std::string fit_line(const char* label, const json& fit, const char* rate) {
  std::string s = std::string("  ") + label + " = " + fit["model"].get<std::string>() + ": ";
  if (fit.contains("error")) return s + "no fit (" + fit["error"].get<std::string>() + ")\n";
  s += "A = " + with_error(fit["A"]) + ", " + rate + " = " + with_error(fit[rate]) +
       ", C = " + with_error(fit["C"]);
  s += "  [" + std::to_string(fit["points"].get<std::size_t>()) + " points, " +
       (fit.value("weighted", false) ? "chi² " : "RSS ") +
       format("%.3g", fit["rss"].is_null() ? std::numeric_limits<double>::quiet_NaN()
                                           : fit["rss"].get<double>()) +
       (fit["converged"].get<bool>() ? "" : ", NOT CONVERGED") + "]\n";
  return s;
}

}  // namespace

ObservableSeries read_observables(const fs::path& csv) {
  std::ifstream in(csv, std::ios::binary);
  if (!in) throw std::runtime_error(csv.string() + ": cannot read");
  std::stringstream buffer;
  buffer << in.rdbuf();
  std::string text = buffer.str();
  // Rows are flushed whole, so only a crash in the middle of a write leaves a last line
  // without its newline: that row is incomplete and left out.
  if (const auto end = text.rfind('\n'); end != std::string::npos) text.resize(end + 1);
  std::istringstream lines(text);
  std::string line;
  if (!std::getline(lines, line))
    throw std::runtime_error(csv.string() + ": empty file, no header");
  if (!line.empty() && line.back() == '\r') line.pop_back();
  std::vector<std::string> header;  // copies: `line` is read over by the rows
  for (std::string_view name : split(line)) header.emplace_back(name);
  auto column = [&](std::string_view name) {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return i;
    throw std::runtime_error(csv.string() + ":1: no column '" + std::string(name) +
                             "' in the header");
  };
  const std::size_t t = column("t"), mu = column("mu_eff"), e = column("kinetic_energy");

  ObservableSeries s;
  std::size_t empty_mu = 0;
  for (int number_of_line = 2; std::getline(lines, line); ++number_of_line) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::string where = csv.string() + ":" + std::to_string(number_of_line) + ": ";
    const auto fields = split(line);
    if (fields.size() != header.size())
      throw std::runtime_error(where + std::to_string(fields.size()) + " fields, the header has " +
                               std::to_string(header.size()));
    auto value = [&](std::size_t i, bool may_be_empty) {
      const std::string_view f = fields[i];
      if (f.empty() && may_be_empty) return std::numeric_limits<double>::quiet_NaN();
      double v = 0;
      const auto [end, error] = std::from_chars(f.data(), f.data() + f.size(), v);
      if (error != std::errc() || end != f.data() + f.size() || !std::isfinite(v))
        throw std::runtime_error(where + header[i] + " = '" + std::string(f) +
                                 "' is not a finite number");
      return v;
    };
    s.t.push_back(value(t, false));
    s.mu_eff.push_back(value(mu, true));
    s.kinetic_energy.push_back(value(e, false));
    if (std::isnan(s.mu_eff.back())) ++empty_mu;
  }
  if (empty_mu != 0 && empty_mu != s.t.size())
    throw std::runtime_error(csv.string() + ": mu_eff is empty in " + std::to_string(empty_mu) +
                             " of " + std::to_string(s.t.size()) + " rows");
  s.has_mu_eff = empty_mu == 0;
  return s;
}

json relaxation_fits(const ObservableSeries& s, double t_min, const std::string& time_unit,
                     const std::string& energy_unit) {
  std::vector<double> t, mu, e;
  for (std::size_t i = 0; i < s.t.size(); ++i)
    if (s.t[i] >= t_min)
      t.push_back(s.t[i]), mu.push_back(s.mu_eff[i]), e.push_back(s.kinetic_energy[i]);
  json mu_fit = s.has_mu_eff
                    ? try_fit(kSaturation,
                              [&] {
                                return relaxation_json(kSaturation, dynamics::fit_saturation(t, mu),
                                                       "1", time_unit);
                              })
                    : json{{"model", kSaturation}, {"error", "free space has no mu_eff"}};
  json e_fit = try_fit(kDecay, [&] {
    return relaxation_json(kDecay, dynamics::fit_decay(t, e), energy_unit, time_unit);
  });
  return {{"mu_eff", mu_fit}, {"kinetic_energy", e_fit}};
}

json analyze_runs(const std::vector<fs::path>& dirs, double t_min) {
  json runs = json::array();
  for (const fs::path& dir : dirs) {
    runs.push_back(analyze_run(dir, t_min));
    for (const char* observable : {"mu_eff", "kinetic_energy"})
      warn_about(dir.string() + ": " + observable, runs.back()["fits"][observable]);
  }
  json laws = {{"mu_eff", power_law(runs, "mu_eff")},
               {"kinetic_energy", power_law(runs, "kinetic_energy")}};
  if (dirs.size() >= 3)
    for (const char* observable : {"mu_eff", "kinetic_energy"})
      warn_about(std::string("t1(phi) from ") + observable, laws[observable]);
  return {{"mrfluid_version", MRFLUID_VERSION}, {"runs", runs}, {"power_law", laws}};
}

std::string analysis_table(const json& analysis) {
  std::ostringstream s;
  for (const json& run : analysis["runs"]) {
    const std::string time = run["units"]["time"].get<std::string>();
    s << run["dir"].get<std::string>() << ": " << run["particles"].get<std::size_t>()
      << " particles, phi = "
      << (run["area_fraction"].is_null() ? "- (free space)"
                                         : format("%.4f", run["area_fraction"].get<double>()))
      << ", " << run["rows"].get<std::size_t>() << " steps"
      << (run["completed"].get<bool>() ? "" : " (run not finished: no summary.json)");
    if (run["t_min"].get<double>() > 0)
      s << ", fitted from t >= " << run["t_min"].get<double>() << " " << time;
    s << '\n'
      << fit_line("mu_eff(t)", run["fits"]["mu_eff"], "t1")
      << fit_line("E(t)", run["fits"]["kinetic_energy"], "t1");
  }
  s << "t1 across area fractions (seed eq. 4.2; then without C, a line in log-log):\n";
  for (const auto& [label, key] :
       {std::pair{"t1 from mu_eff", "mu_eff"}, {"t1 from E", "kinetic_energy"}}) {
    const json& law = analysis["power_law"][key];
    s << fit_line(label, law, "n");
    if (!law.contains("without_offset")) continue;
    const json& line = law["without_offset"];
    s << "    " << line["model"].get<std::string>() << ": ";
    if (line.contains("error"))
      s << "no fit (" << line["error"].get<std::string>() << ")\n";
    else
      s << "A = " << with_error(line["A"]) << ", n = " << with_error(line["n"]) << "  ["
        << line["points"].get<std::size_t>() << " points]\n";
  }
  return s.str();
}

json power_law_without_offset(const std::vector<double>& phi, const std::vector<double>& t1,
                              const std::vector<double>& sigma, const std::string& time_unit) {
  constexpr const char* model = "A phi^-n";
  return try_fit(model, [&] {
    const bool weighted =
        !sigma.empty() && std::all_of(sigma.begin(), sigma.end(), [](double s) { return s > 0; });
    const auto f =
        dynamics::fit_power_law_without_offset(phi, t1, weighted ? sigma : std::vector<double>{});
    return json{
        {"model", model},           {"A", parameter(f.A, time_unit)}, {"n", parameter(f.n, "1")},
        {"points", f.stats.points}, {"rss", number(f.stats.rss)},     {"status", f.stats.status},
        {"weighted", weighted}};
  });
}

}  // namespace mrf::app

#include "solve_report.hpp"

#include <algorithm>
#include <cstdio>
#include <mrfluid/io/units.hpp>
#include <ostream>

namespace mrf::app {

namespace {

nlohmann::json scaled(const std::vector<bem::Vec2>& v, double unit) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& [a, b] : v) out.push_back({a * unit, b * unit});
  return out;
}

nlohmann::json optional_number(const std::optional<double>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}

// printf into a string: the summary's number formats are easiest to read this way.
template <class... Args>
std::string format(const char* fmt, Args... args) {
  char buffer[256];
  std::snprintf(buffer, sizeof buffer, fmt, args...);
  return buffer;
}

}  // namespace

nlohmann::json solve_times_json(const bem::SolveTimes& t) {
  return {{"discretize", t.discretize},
          {"fmm_setup", t.fmm_setup},
          {"near_field", t.near_field},
          {"preconditioner", t.preconditioner},
          {"setup", t.setup},
          {"gmres", t.gmres},
          {"matvec", t.matvec},
          {"block_solves", t.block_solves},
          {"observables", t.observables},
          {"total", t.total()}};
}

nlohmann::json solve_json(const io::Case& c, const bem::SolveResult& r) {
  const auto names = io::unit_names(c);
  const double force = io::force_unit(c), dipole = io::dipole_unit(c);
  return {
      {"unknowns", r.unknowns},
      {"gmres_iterations", r.gmres_iterations},
      {"residual", r.residual},
      {"converged", r.converged},
      {"mu_eff", optional_number(r.mu_eff)},
      {"mu_eff_flux", optional_number(r.mu_eff_flux)},
      {"forces", scaled(r.forces, force)},
      {"forces_stress", scaled(r.forces_stress, force)},
      {"dipoles", scaled(r.dipoles, dipole)},
      {"nodes_per_particle", r.nodes_per_particle},
      {"error_estimate", r.error_estimate},
      {"times", solve_times_json(r.times)},
      {"units",
       {{"system", names.system},
        {"length", names.length},
        {"force", names.force},
        {"dipole", names.dipole}}},
  };
}

void print_solve_summary(std::ostream& out, const io::Case& c, const bem::SolveResult& r) {
  const auto names = io::unit_names(c);
  const bem::Problem& p = c.problem;
  const double length = io::length_unit(c), force = io::force_unit(c);
  const std::string domain =
      p.domain == bem::Domain::box
          ? format("box %g x %g ", p.Lx * length, p.Ly * length) + std::string(names.length)
          : "free space";
  out << c.source << ": " << p.particles.size() << " particles, " << domain << ", " << names.system
      << " units\n";
  out << format("%zu unknowns, %d GMRES iterations, residual %.2e%s, %.3f s, error estimate %.1e\n",
                r.unknowns, r.gmres_iterations, r.residual, r.converged ? "" : " (NOT converged)",
                r.times.total(), r.error_estimate);
  if (r.mu_eff) out << format("mu_eff = %.8g (from the dipoles)\n", *r.mu_eff);
  if (r.mu_eff_flux)
    out << format("mu_eff = %.8g (from the flux through the walls)\n", *r.mu_eff_flux);
  const std::size_t shown = std::min<std::size_t>(10, r.forces.size());
  if (shown) out << "particle, centre (" << names.length << "), force (" << names.force << "):\n";
  for (std::size_t k = 0; k < shown; ++k)
    out << format("  %4zu  (%.6g, %.6g)  (%.6e, %.6e)\n", k, p.particles[k].x * length,
                  p.particles[k].y * length, r.forces[k][0] * force, r.forces[k][1] * force);
  if (r.forces.size() > shown) out << "  ... " << r.forces.size() - shown << " more (see --json)\n";
}

}  // namespace mrf::app

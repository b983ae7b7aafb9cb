#include "run_summary.hpp"

#include <ctime>
#include <mrfluid/io/h5md_writer.hpp>
#include <mrfluid/io/units.hpp>

#include "observables_csv.hpp"
#include "run_analysis.hpp"
#include "solve_report.hpp"

namespace mrf::app {

std::string utc_now() {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char buffer[32];
  std::strftime(buffer, sizeof buffer, "%Y-%m-%dT%H:%M:%SZ", &utc);
  return buffer;
}

namespace {

nlohmann::json work_json(const dynamics::Simulation::Work& w) {
  nlohmann::json seconds = solve_times_json(w.solve);
  seconds["repulsion_and_projection"] = w.repulsion_and_projection;
  return {
      {"solves", w.solves},
      {"gmres_iterations", w.gmres_iterations},
      {"rejected_by_cause",
       {{"error", w.rejected_error},
        {"inadmissible_stage", w.rejected_inadmissible},
        {"overshoot", w.rejected_overshoot}}},
      {"preconditioner_blocks", {{"factored", w.clusters_factored}, {"reused", w.clusters_reused}}},
      {"fmm_plans", {{"moved", w.fmm_plans_moved}, {"lists_kept", w.fmm_lists_kept}}},
      {"contact_projections",
       {{"projections", w.contacts.projections},
        {"sweeps", w.contacts.sweeps},
        {"interior_point", w.contacts.interior_point},
        {"newton_steps", w.contacts.newton_steps},
        {"fallbacks", w.contacts.fallbacks}}},
      {"stiffness_solves", w.stiffness_solves},
      {"steps_stabilized", w.steps_stabilized},
      {"seconds", seconds}};
}

// The fits never fail the run: whatever goes wrong is recorded in their place.
nlohmann::json fits_json(const io::Case& c, const std::filesystem::path& csv) {
  if (csv.empty()) return nullptr;
  const auto names = io::unit_names(c);
  try {
    return relaxation_fits(read_observables(csv), 0, std::string(names.time),
                           std::string(names.kinetic_energy));
  } catch (const std::exception& e) {
    return {{"error", e.what()}};
  }
}

}  // namespace

nlohmann::json run_summary(const io::Case& c, const dynamics::Observables& last,
                           const dynamics::Simulation::Work& work, const RunRecord& record) {
  const auto names = io::unit_names(c);
  const bool box = c.problem.domain == bem::Domain::box;
  const double time = io::time_unit(c);
  nlohmann::json columns = nlohmann::json::object();
  for (const auto& [column, unit] : observables_units(c)) columns[std::string(column)] = unit;
  auto box_only = [&](double v) { return box ? nlohmann::json(v) : nlohmann::json(nullptr); };
  return {
      {"status", "completed"},
      {"mrfluid_version", MRFLUID_VERSION},
      {"hdf5_version", io::hdf5_version()},
      {"case", c.source},
      {"config", nlohmann::json::parse(c.merged_config_json)},
      {"units",
       {{"system", names.system},
        {"length", names.length},
        {"time", names.time},
        {"force", names.force},
        {"dipole", names.dipole},
        {"energy", names.energy},
        {"kinetic_energy", names.kinetic_energy},
        // The SI value of the reduced time unit, where the case has an SI scale.
        {"tau_seconds", c.units == io::Case::Units::si ? nlohmann::json(c.time_unit_s)
                                                       : nlohmann::json(nullptr)}}},
      {"observables_units", columns},
      {"particles", c.problem.particles.size()},
      {"domain", box ? "box" : "free"},
      {"t_end", c.dynamics.t_end * time},
      {"t", last.t * time},
      {"steps", last.step + last.rejected},
      {"accepted", last.step},
      {"rejected", last.rejected},
      {"frames", record.frames},
      {"output_every", c.output.every},
      {"threads", record.threads},
      {"wall_seconds", record.wall_seconds},
      {"work", work_json(work)},
      {"fits", fits_json(c, record.observables_csv)},
      {"started", record.started},
      {"finished", record.finished},
      {"final",
       {{"mu_eff", box_only(last.mu_eff)},
        {"mu_eff_flux", box_only(last.mu_eff_flux)},
        {"kinetic_energy", last.kinetic_energy * io::kinetic_energy_unit(c)},
        {"min_gap", last.min_gap * io::length_unit(c)},
        {"lyapunov", last.lyapunov * io::energy_unit(c)},
        {"clusters", last.clusters},
        {"largest_cluster", last.largest_cluster},
        {"bond_orientation", last.bond_orientation}}},
  };
}

}  // namespace mrf::app

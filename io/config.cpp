// Case file -> Case: parse the TOML, apply the overrides, check everything against the
// schema (detail/case_table), then build the bem::Problem in reduced units (SPEC §4.2),
// the solver and dynamics options, and finish with the geometric checks of bem::validate.
#include <fstream>
#include <mrfluid/io/config.hpp>
#include <mrfluid/io/detail/case_table.hpp>
#include <mrfluid/io/detail/overrides.hpp>
#include <mrfluid/io/positions_file.hpp>
#include <mrfluid/io/schema.hpp>
#include <mrfluid/io/units.hpp>
#include <sstream>

namespace mrf::io {

namespace {

using detail::CaseTable;
using detail::fail;

// What a value in the file's units is divided by to give reduced units, per key: in si the
// particle radius for lengths, H0 for the field, tau for times, mu0 H0^2 R for forces; in
// reduced units 1.
struct Scales {
  double length = 1, field = 1, time = 1, force = 1;
  double of(std::string_view path) const {
    switch (find_key(path)->dimension) {
      case Dimension::length:
        return length;
      case Dimension::inverse_length:
        return 1 / length;
      case Dimension::field:
        return field;
      case Dimension::time:
        return time;
      case Dimension::force:
        return force;
      case Dimension::viscosity:  // SI constants: used as written
      case Dimension::density:
      case Dimension::none:
        break;
    }
    return 1;
  }
  /// A number key in reduced units. A default is in reduced units already (schema.hpp), so
  /// only a value given in the file is converted.
  double reduced(const CaseTable& t, std::string_view path) const {
    return t.has(path) ? t.number(path) / of(path) : t.number(path);
  }
};

std::vector<detail::Pair> read_centres_file(const CaseTable& t) {
  std::filesystem::path file = t.text("particles.file");
  if (file.is_relative()) file = std::filesystem::path(t.file()).parent_path() / file;
  try {
    return read_positions(file);
  } catch (const ConfigError& e) {
    throw ConfigError(std::string(e.what()) + " (particles.file at " + t.where("particles.file") +
                      ")");
  }
}

// The schema has checked that exactly one of positions and file is given.
std::vector<detail::Pair> centres(const CaseTable& t) {
  return t.has("particles.positions") ? t.pairs("particles.positions") : read_centres_file(t);
}

// particles.count: uniformly random centres in the box with the hard-sphere gap, so the
// dynamics starts from an admissible state.
std::vector<bem::Particle> placed_at_random(const CaseTable& t, const Scales& s,
                                            const bem::Problem& p, double radius, double mu_r) {
  if (p.domain != bem::Domain::box)
    fail(t.where("particles.count"),
         "particles.count needs domain.kind = \"box\" (particles are placed in the box)");
  try {
    return dynamics::random_placement(p.Lx, p.Ly, t.integer("particles.count"), radius, mu_r,
                                      s.reduced(t, "dynamics.gap_min"),
                                      static_cast<unsigned long>(t.integer("particles.seed")));
  } catch (const std::invalid_argument& e) {
    t.bad("particles.count", e.what());
  }
}

bem::Problem build_problem(const CaseTable& t, const Scales& s) {
  bem::Problem p;
  p.domain = t.text("domain.kind") == "box" ? bem::Domain::box : bem::Domain::free_space;
  if (p.domain == bem::Domain::box) {
    const auto size = t.pair("domain.size");
    p.Lx = size[0] / s.of("domain.size");
    p.Ly = size[1] / s.of("domain.size");
  }
  p.H0 = s.reduced(t, "field.H0");
  const double radius = s.reduced(t, "particles.radius");
  const double mu_r = t.number("particles.mu_r");
  if (t.has("particles.count")) {
    p.particles = placed_at_random(t, s, p, radius, mu_r);
    return p;
  }
  // Centres from a file are in the same units as particles.positions.
  const double length = s.of("particles.positions");
  for (const auto& [x, y] : centres(t))
    p.particles.push_back({.x = x / length, .y = y / length, .radius = radius, .mu_r = mu_r});
  return p;
}

bem::SolverOptions build_solver_options(const CaseTable& t) {
  bem::SolverOptions o;
  try {
    o.discretization = bem::parse_discretization(t.text("solver.discretization"));
  } catch (const std::invalid_argument& e) {  // the schema's choices and bem disagree
    fail(t.where("solver.discretization"), e.what());
  }
  o.nodes_per_particle = t.integer("solver.nodes_per_particle");
  o.resolution = t.number("solver.resolution");
  o.accuracy = t.number("solver.accuracy");
  o.tolerance = t.has("solver.tolerance") ? t.number("solver.tolerance") : 0;  // 0: accuracy/10
  o.max_iterations = t.integer("solver.max_iterations");
  o.restart = t.integer("solver.restart");
  return o;
}

dynamics::DynamicsOptions build_dynamics_options(const CaseTable& t, const Scales& s) {
  dynamics::DynamicsOptions o;
  o.t_end = t.has("dynamics.t_end") ? s.reduced(t, "dynamics.t_end") : 0;
  o.gap_min = s.reduced(t, "dynamics.gap_min");
  o.tolerance = s.reduced(t, "dynamics.tolerance");
  o.contact_margin = t.has("dynamics.contact_margin") ? s.reduced(t, "dynamics.contact_margin") : 0;
  o.dt_max = s.reduced(t, "dynamics.dt_max");
  const std::string integrator = t.text("dynamics.integrator");
  o.integrator = integrator == "rkc2"               ? dynamics::Integrator::rkc2
                 : integrator == "bogacki-shampine" ? dynamics::Integrator::bogacki_shampine
                                                    : dynamics::Integrator::adaptive;
  o.error_norm =
      t.text("dynamics.error_norm") == "rms" ? dynamics::ErrorNorm::rms : dynamics::ErrorNorm::max;
  o.error_cap = t.number("dynamics.error_cap");
  if (t.has("dynamics.stage_accuracy")) {
    o.stage_accuracy = t.number("dynamics.stage_accuracy");
    if (o.stage_accuracy < t.number("solver.accuracy")) {
      std::ostringstream accuracy;
      accuracy << t.number("solver.accuracy");
      t.bad("dynamics.stage_accuracy",
            "expected at least solver.accuracy (" + accuracy.str() + ")");
    }
  }
  o.repulsion_A = s.reduced(t, "dynamics.repulsion_A");
  o.repulsion_beta = s.reduced(t, "dynamics.repulsion_beta");
  return o;
}

Case build_case(const CaseTable& t) {
  Case c;
  c.source = t.file();
  c.reynolds = t.number("dynamics.reynolds");
  c.viscosity_Pa_s = t.number("dynamics.viscosity");
  c.particle_density_kg_m3 = t.number("dynamics.particle_density");
  Scales scales;
  if (t.text("units") == "si") {
    c.units = Case::Units::si;
    c.length_unit_m = scales.length = t.number("particles.radius");
    c.field_unit_A_per_m = scales.field = t.number("field.H0");
    c.time_unit_s = scales.time = tau_seconds(c.viscosity_Pa_s, c.field_unit_A_per_m, c.reynolds);
    scales.force = mu0 * scales.field * scales.field * scales.length;
  }
  c.problem = build_problem(t, scales);
  c.solver = build_solver_options(t);
  c.dynamics = build_dynamics_options(t, scales);
  c.output.every = t.integer("output.every");
  c.output.dimension = t.integer("output.dimension");
  if (c.output.dimension != 2 && c.output.dimension != 3)
    t.bad("output.dimension", "expected 2 or 3");
  c.output.checkpoint_every_steps = t.integer("output.checkpoint_every_steps");
  c.output.checkpoint_seconds = t.number("output.checkpoint_seconds");
  std::ostringstream merged, json;
  merged << t.root();
  c.merged_config = merged.str();
  json << toml::json_formatter{t.root()};
  c.merged_config_json = json.str();
  c.warnings = t.warnings();
  return c;
}

}  // namespace

Case parse_case(std::string_view toml_text, std::string_view source_name,
                std::span<const std::string> overrides, Purpose purpose) {
  const std::string file(source_name);
  toml::table root;
  try {
    root = toml::parse(toml_text, file);
  } catch (const toml::parse_error& e) {
    fail(detail::where(e.source(), file), "TOML syntax error: " + std::string(e.description()));
  }
  for (const std::string& text : overrides) detail::apply_override(root, text, file);
  Case c = build_case(CaseTable(std::move(root), file, purpose));
  validate_case(c);
  return c;
}

Case load_case(const std::filesystem::path& file, std::span<const std::string> overrides,
               Purpose purpose) {
  std::ifstream in(file, std::ios::binary);
  if (!in || std::filesystem::is_directory(file))
    throw ConfigError(file.string() + ": cannot read the case file");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_case(text.str(), file.string(), overrides, purpose);
}

void validate_case(const Case& c) {
  try {
    bem::validate(c.problem);
  } catch (const std::invalid_argument& e) {
    std::ostringstream message;
    message << c.source << ": invalid geometry: " << e.what();
    if (c.units == Case::Units::si)
      message << " (lengths in reduced units: divided by particles.radius = " << c.length_unit_m
              << " m)";
    throw ConfigError(message.str());
  }
}

}  // namespace mrf::io

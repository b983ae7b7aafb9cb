// The key table of the case file. Defaults of the [particles], [solver] and [dynamics]
// rows repeat those of bem::Particle, bem::SolverOptions and dynamics::DynamicsOptions;
// tests/io/test_config.cpp checks that they agree.
#include <algorithm>
#include <array>
#include <mrfluid/io/schema.hpp>

namespace mrf::io {

namespace {

constexpr std::string_view kUnits[] = {"reduced", "si"};
constexpr std::string_view kDomains[] = {"box", "free"};
// Must match bem::parse_discretization (a test checks every name parses).
constexpr std::string_view kDiscretizations[] = {"fourier", "panel"};
// Must match dynamics::Integrator (io/config.cpp maps them).
constexpr std::string_view kIntegrators[] = {"adaptive", "bogacki-shampine", "rkc2"};
constexpr std::string_view kErrorNorms[] = {"max", "rms"};
// The three ways of giving the particles; each excludes the other two.
constexpr std::string_view kNotPositions[] = {"particles.file", "particles.count"};
constexpr std::string_view kNotFile[] = {"particles.positions", "particles.count"};
constexpr std::string_view kNotCount[] = {"particles.positions", "particles.file"};

using enum ValueType;

const KeySpec kSchema[] = {
    {.path = "units",
     .type = string,
     .default_value = R"("reduced")",
     .meaning = "unit system of every length and field in the file: \"reduced\" (lengths in "
                "R, field in H0, SPEC §4.2) or \"si\" (metres, A/m)",
     .choices = kUnits},

    {.path = "domain.kind",
     .type = string,
     .default_value = R"("box")",
     .meaning = "\"box\": the seed's container [0, Lx] × [0, Ly] with phi = H0 (Ly − y) on its "
                "walls; \"free\": free space, phi → −H0 y at infinity (SPEC §1)",
     .choices = kDomains},
    {.path = "domain.size",
     .type = pair,
     .dimension = Dimension::length,
     .range = Range::positive,
     .meaning = "container size [Lx, Ly] (seed: [158.0, 66.67] in R)",
     .required = Required::in_box},

    {.path = "field.H0",
     .type = number,
     .dimension = Dimension::field,
     .range = Range::positive,
     .default_value = "1.0",
     .meaning = "applied field, uniform, along +y; with si it is the field unit (seed: 1.33e4 "
                "A/m)",
     .required = Required::in_si},

    {.path = "particles.radius",
     .type = number,
     .dimension = Dimension::length,
     .range = Range::positive,
     .default_value = "1.0",
     .meaning = "particle radius R; with si it is the length unit (seed: 1.5e-6 m)",
     .required = Required::in_si},
    {.path = "particles.mu_r",
     .type = number,
     .range = Range::positive,
     .default_value = "2000.0",
     .meaning = "relative permeability mu_k / mu0 of every particle (seed: 2000)"},
    {.path = "particles.positions",
     .type = pair_list,
     .dimension = Dimension::length,
     .meaning = "particle centres [[x, y], …]",
     .required = Required::either,
     .excludes = kNotPositions},
    {.path = "particles.file",
     .type = path,
     .dimension = Dimension::length,
     .meaning = "CSV file of particle centres, one x,y per line (see below); relative to the "
                "case file's directory",
     .required = Required::either,
     .excludes = kNotFile},
    {.path = "particles.count",
     .type = integer,
     .range = Range::non_negative,
     .meaning = "number of particles placed uniformly at random in the box (random sequential "
                "addition, gaps >= dynamics.gap_min to each other and to the walls, from "
                "particles.seed); box only. Random addition jams near 55 % of the densest "
                "packing: a count beyond any packing of the box (Oler's bound) is refused at "
                "once, one it cannot reach after 2000 tries a particle with how many it placed",
     .required = Required::either,
     .excludes = kNotCount},
    {.path = "particles.seed",
     .type = integer,
     .range = Range::non_negative,
     .default_value = "1",
     .meaning = "seed of the random placement of particles.count: the same seed gives the same "
                "centres on every platform; unused without particles.count"},

    {.path = "solver.discretization",
     .type = string,
     .default_value = R"("fourier")",
     .meaning = "\"fourier\": trapezoidal nodes on each circle, resolution from each gap; "
                "\"panel\": the seed's constant panels (SPEC §2.4)",
     .choices = kDiscretizations},
    {.path = "solver.nodes_per_particle",
     .type = integer,
     .range = Range::non_negative,
     .default_value = "0",
     .meaning = "fixed nodes (or panels) per particle; 0: chosen per particle from accuracy "
                "(fourier) or 64 (panel)"},
    {.path = "solver.resolution",
     .type = number,
     .range = Range::positive,
     .default_value = "1",
     .meaning = "multiplies every particle's nodes (or panels), fixed or chosen from "
                "accuracy: 2 is twice the resolution at the same FMM accuracy and GMRES "
                "tolerance, for convergence checks"},
    {.path = "solver.accuracy",
     .type = number,
     .range = Range::open_unit,
     .default_value = "1e-6",
     .meaning = "target relative accuracy of the forces; sets resolution, FMM accuracy and "
                "the default tolerance"},
    {.path = "solver.tolerance",
     .type = number,
     .range = Range::open_unit,
     .meaning = "GMRES relative residual; absent: accuracy / √M for M particles"},
    {.path = "solver.max_iterations",
     .type = integer,
     .range = Range::at_least_one,
     .default_value = "1000",
     .meaning = "GMRES iterations at most"},
    {.path = "solver.restart",
     .type = integer,
     .range = Range::at_least_one,
     .default_value = "200",
     .meaning = "GMRES restart length (Krylov vectors kept)"},

    // [dynamics]: SPEC §4. Defaults repeat those of dynamics::DynamicsOptions (a test
    // checks); tau = 4 pi viscosity / (mu0 H0^2 log(7.4/reynolds)) is the time unit.
    {.path = "dynamics.t_end",
     .type = number,
     .dimension = Dimension::time,
     .range = Range::positive,
     .meaning = "simulated time: the run ends at t = t_end, starting from t = 0 (seed: about "
                "0.09 s)",
     .required = Required::in_run},
    {.path = "dynamics.gap_min",
     .type = number,
     .dimension = Dimension::length,
     .range = Range::below_radius,
     .default_value = "0.04",
     .meaning = "hard-sphere rule: no gap between particles or to a wall falls below this after "
                "a step (SPEC §4.3; seed: 4 % of R)"},
    {.path = "dynamics.tolerance",
     .type = number,
     .dimension = Dimension::length,
     .range = Range::positive,
     .default_value = "1e-3",
     .meaning = "local error allowed per time step, of the particles' displacements in "
                "dynamics.error_norm"},
    {.path = "dynamics.error_norm",
     .type = string,
     .default_value = R"("max")",
     .meaning = "how a step's error is taken over the particles: \"max\", the largest "
                "particle's; \"rms\", their root mean square, which lets a few particles err "
                "more and takes longer steps in dense cases (docs/dynamics.md)",
     .choices = kErrorNorms},
    {.path = "dynamics.error_cap",
     .type = number,
     .range = Range::at_least_one,
     .default_value = "3.0",
     .meaning = "with error_norm = \"rms\": no particle's displacement error above error_cap "
                "times the tolerance either (1 makes it the max norm); without it a few "
                "particles in a dense cluster zig-zag at the integrator's stability limit "
                "(docs/dynamics.md)"},
    {.path = "dynamics.stage_accuracy",
     .type = number,
     .range = Range::open_unit,
     .meaning = "the loosest force accuracy Bogacki-Shampine's two inner stages may be solved "
                "to, at least solver.accuracy: each step's stages loosen their GMRES "
                "tolerance by what the step length needs, up to stage_accuracy / accuracy, "
                "while every step's end keeps solver.accuracy; absent: solver.accuracy "
                "(docs/dynamics.md)"},
    {.path = "dynamics.integrator",
     .type = string,
     .default_value = R"("adaptive")",
     .meaning = "\"adaptive\": Bogacki-Shampine 3(2), handing over to Runge-Kutta-Chebyshev 2 "
                "while stiff chains hold its steps at their stability limit; "
                "\"bogacki-shampine\" or \"rkc2\" throughout (docs/dynamics.md)",
     .choices = kIntegrators},
    {.path = "dynamics.contact_margin",
     .type = number,
     .dimension = Dimension::length,
     .range = Range::below_radius,
     .meaning = "pairs (and particles and walls) closer than gap_min + contact_margin count as "
                "touching and may not close in; absent: a tenth of dynamics.tolerance, at most a "
                "tenth of gap_min. Fix it to compare runs at different tolerances with the same "
                "contacts (docs/dynamics.md)"},
    {.path = "dynamics.dt_max",
     .type = number,
     .dimension = Dimension::time,
     .range = Range::positive,
     .default_value = "1.0",
     .meaning = "largest time step"},
    {.path = "dynamics.repulsion_A",
     .type = number,
     .dimension = Dimension::force,
     .range = Range::non_negative,
     .default_value = "1.0",
     .meaning = "strength A of the short-range repulsion A exp(−β d) between particles and from "
                "walls (SPEC §4.1); 0 turns it off"},
    {.path = "dynamics.repulsion_beta",
     .type = number,
     .dimension = Dimension::inverse_length,
     .range = Range::positive,
     .default_value = "40.0",
     .meaning = "decay rate β of the repulsion with the gap d (seed: 40 per R)"},
    {.path = "dynamics.reynolds",
     .type = number,
     .range = Range::reynolds,
     .default_value = "1e-3",
     .meaning = "Reynolds number Re of Lamb's 2D drag D = 4π ηc / log(7.4/Re) (SPEC §4.1); with "
                "viscosity and H0 it sets the time unit tau (see below)",
     .required = Required::si_only},
    {.path = "dynamics.viscosity",
     .type = number,
     .dimension = Dimension::viscosity,
     .range = Range::positive,
     .default_value = "0.1",
     .meaning = "viscosity ηc of the carrier fluid (seed: 0.1 Pa s); sets the time unit tau",
     .required = Required::si_only},
    {.path = "dynamics.particle_density",
     .type = number,
     .dimension = Dimension::density,
     .range = Range::positive,
     .default_value = "7000.0",
     .meaning = "particle density ρp (seed: 7 ρ0 = 7000 kg/m³), for the kinetic energy in J/m",
     .required = Required::si_only},

    {.path = "output.every",
     .type = integer,
     .range = Range::at_least_one,
     .default_value = "1",
     .meaning = "`mrfluid run` writes a trajectory frame every this many accepted steps; the "
                "initial and the last state always (docs/output.md)"},
    {.path = "output.dimension",
     .type = integer,
     .range = Range::at_least_one,
     .default_value = "2",
     .meaning = "2 or 3: with 3, trajectory.h5 and trajectory.xmf hold positions, dipoles and "
                "box edges with z = 0 added, for readers that assume 3D (docs/output.md)"},
    {.path = "output.checkpoint_every_steps",
     .type = integer,
     .range = Range::at_least_one,
     .default_value = "100",
     .meaning = "`mrfluid run` writes checkpoint.h5 every this many accepted steps (and at the "
                "start and the end), so that `--resume` loses at most these (docs/output.md)"},
    {.path = "output.checkpoint_seconds",
     .type = number,
     .range = Range::positive,
     .default_value = "600.0",
     .meaning = "in seconds of wall-clock time, not simulated time: a checkpoint also once this "
                "long has passed since the last one, whichever of the two comes first"},
};

std::string_view range_text(Range range) {
  switch (range) {
    case Range::any:
      return "";
    case Range::positive:
      return " > 0";
    case Range::non_negative:
      return " >= 0";
    case Range::open_unit:
      return " in (0, 1)";
    case Range::at_least_one:
      return " >= 1";
    case Range::reynolds:
      return " in (0, 7.4)";
    case Range::below_radius:
      return " in (0, R)";
  }
  return "";
}

// "one of this, `particles.file`, `particles.count`"
std::string others(const KeySpec& key) {
  std::string text = "one of this";
  for (std::string_view other : key.excludes) text.append(", `").append(other).append("`");
  return text;
}

std::string default_text(const KeySpec& key) {
  // append(), not "`" + std::string(...): GCC 12 reports a false -Wrestrict on the latter.
  std::string text =
      key.default_value.empty() ? "–" : std::string("`").append(key.default_value).append("`");
  switch (key.required) {
    case Required::no:
      break;
    case Required::yes:
      return "required";
    case Required::in_si:
      return text + " (required with si)";
    case Required::in_box:
      return "required for box";
    case Required::either:
      return "required: " + others(key);
    case Required::in_run:
      return "required for run";
    case Required::si_only:
      return text + " (si only)";
  }
  return text;
}

}  // namespace

std::string_view KeySpec::section() const {
  const auto dot = path.find('.');
  return dot == std::string_view::npos ? std::string_view{} : path.substr(0, dot);
}

std::string_view KeySpec::name() const {
  const auto dot = path.find('.');
  return dot == std::string_view::npos ? path : path.substr(dot + 1);
}

std::span<const KeySpec> schema() {
  return kSchema;
}

const KeySpec* find_key(std::string_view path) {
  const auto it = std::find_if(std::begin(kSchema), std::end(kSchema),
                               [&](const KeySpec& k) { return k.path == path; });
  return it == std::end(kSchema) ? nullptr : &*it;
}

bool is_section(std::string_view name) {
  return !name.empty() && std::any_of(std::begin(kSchema), std::end(kSchema),
                                      [&](const KeySpec& k) { return k.section() == name; });
}

std::string expectation(const KeySpec& key) {
  const std::string range(range_text(key.range));
  switch (key.type) {
    case string: {
      std::string text = "one of";
      for (std::size_t i = 0; i < key.choices.size(); ++i)
        text += (i ? ", \"" : " \"") + std::string(key.choices[i]) + "\"";
      return text;
    }
    case number:
      return "a number" + range;
    case integer:
      return "an integer" + range;
    case pair:
      return "a pair [a, b] of numbers" + range;
    case pair_list:
      return "a list of pairs [[x, y], ...] of numbers" + range;
    case path:
      return "a file name (string)";
  }
  return {};
}

std::string_view unit_text(const KeySpec& key) {
  switch (key.dimension) {
    case Dimension::length:
      return "R / m";
    case Dimension::inverse_length:
      return "1/R / 1/m";
    case Dimension::field:
      return "H0 / A/m";
    case Dimension::time:
      return "tau / s";
    case Dimension::force:
      return "mu0 H0² R / N/m";
    case Dimension::viscosity:
      return "– / Pa s";
    case Dimension::density:
      return "– / kg/m³";
    case Dimension::none:
      break;
  }
  return key.type == number || key.type == integer ? "1" : "–";
}

std::string schema_markdown() {
  std::string md =
      "| key | value | unit (reduced / si) | default | meaning |\n"
      "|---|---|---|---|---|\n";
  for (const KeySpec& key : kSchema) {
    md += "| `" + std::string(key.path) + "` | " + expectation(key) + " | " +
          std::string(unit_text(key)) + " | " + default_text(key) + " | " +
          std::string(key.meaning) + " |\n";
  }
  return md;
}

}  // namespace mrf::io

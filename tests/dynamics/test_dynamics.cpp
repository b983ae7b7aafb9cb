// Particle dynamics (SPEC §4): the hard-sphere rule, the integrator's order, the
// Lyapunov function, on cases small enough for CI.
#include <doctest/doctest.h>

#include <cmath>
#include <memory>
#include <mrfluid/dynamics/forces.hpp>
#include <mrfluid/dynamics/simulation.hpp>
#include <numbers>
#include <tuple>

using namespace mrf;
using dynamics::DynamicsOptions;
using dynamics::Simulation;

namespace {

bem::Problem free_pair(double gap, bool along, double mu_r = 100) {
  bem::Particle a{.x = 0, .y = 0, .radius = 1, .mu_r = mu_r}, b = a;
  (along ? b.y : b.x) = 2 + gap;
  return {.domain = bem::Domain::free_space, .H0 = 1, .particles = {a, b}};
}

double pair_gap(const bem::Problem& p) {
  return std::hypot(p.particles[1].x - p.particles[0].x, p.particles[1].y - p.particles[0].y) - 2;
}

const bem::SolverOptions fast{.accuracy = 1e-4, .threads = 2};

// 12 particles on a slightly sheared 4 x 3 lattice in a box, gaps of 0.9-1.6 R.
bem::Problem sheared_lattice() {
  bem::Problem p{.domain = bem::Domain::box, .Lx = 16, .Ly = 10, .H0 = 1};
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 3; ++j)
      p.particles.push_back(
          {.x = 2.5 + 3.6 * i + 0.3 * j, .y = 2 + 2.9 * j + 0.2 * i, .radius = 1, .mu_r = 2000});
  return p;
}

}  // namespace

TEST_CASE("two particles along the field close in and stop at gap_min; across they part") {
  const DynamicsOptions o{.t_end = 4, .gap_min = 0.04, .tolerance = 1e-3};
  Simulation along(free_pair(0.6, true), fast, o);
  double smallest = 1e9, last_dt = 0;
  along.run([&](const Simulation& s, const dynamics::Observables& obs) {
    smallest = std::min(smallest, pair_gap(s.problem()));
    CHECK(obs.min_gap >= o.gap_min * (1 - 1e-9));
    last_dt = obs.dt;
  });
  CHECK(pair_gap(along.problem()) == doctest::Approx(0.04).epsilon(0.05));
  CHECK(smallest >= 0.04 * (1 - 1e-9));
  // Resting in contact does not make the step collapse.
  CHECK(last_dt > 0.05);
  CHECK(along.observables().step < 200);

  Simulation across(free_pair(0.6, false), fast, o);
  across.run();
  CHECK(pair_gap(across.problem()) > 0.6 + 0.05);
}

TEST_CASE("contact_margin: a pair within gap_min + margin is held where it is") {
  // The default margin is a tenth of the tolerance (at most of gap_min); a margin that is
  // set replaces it, whatever the tolerance.
  CHECK(dynamics::contact_gap(0.04, 1e-3) == doctest::Approx(0.0401).epsilon(1e-12));
  CHECK(dynamics::contact_gap(0.04, 1.0) == doctest::Approx(0.044).epsilon(1e-12));
  CHECK(dynamics::contact_gap(0.04, 1e-3, 0.01) == doctest::Approx(0.05).epsilon(1e-12));
  CHECK(dynamics::contact_gap(0.04, 1e-5, 0.01) == doctest::Approx(0.05).epsilon(1e-12));

  // Along the field the pair attracts. At 0.045 R it is outside the default margin and
  // closes to gap_min; with a margin of 0.01 R it counts as touching and stays.
  DynamicsOptions o{.t_end = 2, .gap_min = 0.04, .tolerance = 1e-3};
  Simulation free(free_pair(0.045, true), fast, o);
  free.run();
  CHECK(pair_gap(free.problem()) == doctest::Approx(0.04).epsilon(1e-3));
  o.contact_margin = 0.01;
  Simulation held(free_pair(0.045, true), fast, o);
  held.run([&](const Simulation& s, const dynamics::Observables&) {
    CHECK(pair_gap(s.problem()) >= 0.045 * (1 - 1e-9));
  });
  CHECK(pair_gap(held.problem()) == doctest::Approx(0.045).epsilon(1e-6));
}

TEST_CASE("a particle near a wall is held off it") {
  bem::Problem p{.domain = bem::Domain::box,
                 .Lx = 10,
                 .Ly = 10,
                 .H0 = 1,
                 .particles = {{.x = 5, .y = 1.3, .radius = 1, .mu_r = 100}}};
  const DynamicsOptions o{.t_end = 1.5, .gap_min = 0.04, .tolerance = 1e-3};
  Simulation s(p, fast, o);
  s.run([&](const Simulation&, const dynamics::Observables& obs) {
    CHECK(obs.min_gap >= o.gap_min * (1 - 1e-9));
  });
  const double gap = s.problem().particles[0].y - 1;
  CHECK(gap < 0.3);                 // it was pulled towards the wall ...
  CHECK(gap >= 0.04 * (1 - 1e-9));  // ... and stopped at the hard-sphere gap or above
}

TEST_CASE("random configurations: no gap below gap_min, no collapsing steps") {
  // The first 10 accepted steps of each: the fastest part of the run (chains forming
  // from the random start), where the hard-sphere clamp is busiest.
  for (auto [fraction, seed] : {std::pair{0.05, 1ul}, {0.2, 3ul}, {0.4, 2ul}}) {
    const double L = 14;
    const int count = int(fraction * L * L / std::numbers::pi);
    bem::Problem p{.domain = bem::Domain::box, .Lx = L, .Ly = L, .H0 = 1};
    p.particles = dynamics::random_placement(L, L, count, 1, 2000, 0.04, seed);
    const DynamicsOptions o{.t_end = 0.5, .gap_min = 0.04, .tolerance = 2e-3, .max_steps = 10};
    Simulation s(p, {.accuracy = 1e-3, .threads = 2}, o);
    double min_dt = 1e9;
    s.run([&](const Simulation&, const dynamics::Observables& obs) {
      CHECK(obs.min_gap >= o.gap_min * (1 - 1e-9));
      // After the first steps, which grow from a cautious start.
      if (obs.step > 5 && obs.t < o.t_end * (1 - 1e-9)) min_dt = std::min(min_dt, obs.dt);
    });
    CAPTURE(fraction);
    CAPTURE(seed);
    CHECK(min_dt > 3e-5);  // the floor stated in docs/dynamics.md
    CHECK((s.observables().step == 10 || s.done()));
    // The contact projections' tally: one a stage with contacts, the sweeps counted, no
    // programme left to the fallback sweeps.
    const auto& c = s.work().contacts;
    MESSAGE("contact projections ", c.projections, " (interior point ", c.interior_point,
            ", Newton steps ", c.newton_steps, "), sweeps ", c.sweeps, "; solves ",
            s.work().solves);
    CHECK(c.projections > 0);
    CHECK(c.sweeps >= c.projections);
    CHECK(c.interior_point <= c.projections);
    CHECK(c.newton_steps >= c.interior_point);
    CHECK(c.fallbacks == 0);
  }
}

// Errors of fixed-step runs with steps 0.4, 0.2 and 0.1 against steps of 0.025, on a smooth
// 3-particle case: far enough apart that no contact forms before t_end (a contact would
// make the right-hand side only piecewise smooth).
std::vector<double> fixed_step_errors(dynamics::Integrator integrator) {
  bem::Problem p{.domain = bem::Domain::free_space,
                 .H0 = 1,
                 .particles = {{.x = 0, .y = 0, .radius = 1, .mu_r = 50},
                               {.x = 2.25, .y = 3.9, .radius = 1, .mu_r = 50},
                               {.x = -4.2, .y = 1.65, .radius = 1, .mu_r = 50}}};
  auto final_positions = [&](double h) {
    Simulation s(
        p, {.accuracy = 1e-10, .threads = 2},
        {.integrator = integrator, .t_end = 1.6, .tolerance = 1e9, .dt_max = h, .dt_initial = h});
    s.run();
    return s.problem();
  };
  const auto ref = final_positions(0.025);
  std::vector<double> err;
  for (double h : {0.4, 0.2, 0.1}) {
    const auto q = final_positions(h);
    double e = 0;
    for (std::size_t k = 0; k < 3; ++k)
      e = std::max(e, std::hypot(q.particles[k].x - ref.particles[k].x,
                                 q.particles[k].y - ref.particles[k].y));
    err.push_back(e);
  }
  return err;
}

TEST_CASE("Bogacki-Shampine is third order, RKC2 second (fixed steps, smooth 3-particle case)") {
  for (auto [integrator, order_min, order_max] :
       {std::tuple{dynamics::Integrator::bogacki_shampine, 2.6, 3.6},
        {dynamics::Integrator::rkc2, 1.8, 2.6}}) {
    const auto err = fixed_step_errors(integrator);
    for (std::size_t i = 1; i < err.size(); ++i) {
      const double order = std::log2(err[i - 1] / err[i]);
      CAPTURE(int(integrator));
      CAPTURE(order);
      CHECK(order > order_min);
      CHECK(order < order_max);
    }
  }
}

TEST_CASE("a stiff chain: the adaptive integrator hands over to RKC2 and saves solves") {
  // Six particles in a zig-zag chain along the field: it closes to gap_min and straightens
  // within about a tau, then should hold still; a zig-zag mode of eigenvalue ~ -14 / tau
  // holds Bogacki-Shampine's steps at 2.5 / 14 = 0.18 tau. RKC2 steps at dt_max.
  bem::Problem p{.domain = bem::Domain::free_space, .H0 = 1};
  for (int i = 0; i < 6; ++i)
    p.particles.push_back({.x = i % 2 ? 0.05 : -0.05, .y = 2.1 * i, .radius = 1, .mu_r = 2000});
  auto run = [&](dynamics::Integrator integrator) {
    auto s = std::make_unique<Simulation>(
        p, bem::SolverOptions{.accuracy = 1e-3, .threads = 2},
        DynamicsOptions{.integrator = integrator, .t_end = 30, .tolerance = 1e-2});
    s->run([&](const Simulation&, const dynamics::Observables& o) {
      CHECK(o.min_gap >= 0.04 * (1 - 1e-9));
    });
    return s;
  };
  const auto bs3 = run(dynamics::Integrator::bogacki_shampine);
  const auto adaptive = run(dynamics::Integrator::adaptive);
  CHECK(bs3->work().steps_stabilized == 0);
  CHECK(adaptive->work().steps_stabilized > 0);
  MESSAGE("solves: Bogacki-Shampine " << bs3->work().solves << ", adaptive "
                                      << adaptive->work().solves << " ("
                                      << adaptive->work().stiffness_solves << " for stiffness)");
  CHECK(adaptive->work().solves < 0.6 * double(bs3->work().solves));
  // RKC2 damps the zig-zag: the chain comes to rest. Bogacki-Shampine, held at its
  // stability limit, keeps it swinging (gaps 0.0409-0.0411 R, 1/2 Vbar^2 ~ 5e-3 at t = 30).
  CHECK(adaptive->observables().kinetic_energy < 1e-6);
  double apart = 0;
  for (std::size_t k = 0; k < p.particles.size(); ++k)
    apart = std::max(
        apart, std::hypot(adaptive->problem().particles[k].x - bs3->problem().particles[k].x,
                          adaptive->problem().particles[k].y - bs3->problem().particles[k].y));
  CHECK(apart < 1e-2);
}

TEST_CASE("a run restored from its state while on RKC2 takes the same steps, bitwise") {
  bem::Problem p{.domain = bem::Domain::free_space, .H0 = 1};
  for (int i = 0; i < 6; ++i)
    p.particles.push_back({.x = i % 2 ? 0.05 : -0.05, .y = 2.1 * i, .radius = 1, .mu_r = 2000});
  const DynamicsOptions o{.t_end = 30, .tolerance = 1e-2};
  const bem::SolverOptions so{.accuracy = 1e-3, .threads = 2};
  Simulation a(p, so, o);
  // Stop 3 steps before the next estimate (every 25 steps), so that both runs make one.
  auto before_estimate = [&] {
    const auto st = a.state().stiffness;
    return st.stabilized && st.rho_step >= 0 && a.observables().step - st.rho_step == 22;
  };
  while (!before_estimate()) a.step();
  const dynamics::State saved = a.state();
  CHECK(saved.stiffness.rho > 0);
  CHECK(saved.stiffness.mode.size() == p.particles.size());
  Simulation b(p, so, o);
  CHECK(b.restore(saved));
  for (int i = 0; i < 8; ++i) a.step(), b.step();  // across a stiffness estimate
  CHECK(a.observables().t == b.observables().t);
  CHECK(b.state().stiffness.rho_step > saved.stiffness.rho_step);
  CHECK(a.state().stiffness.rho == b.state().stiffness.rho);
  CHECK(a.state().stiffness.rho_step == b.state().stiffness.rho_step);
  std::size_t differ = 0;
  for (std::size_t k = 0; k < p.particles.size(); ++k)
    differ += (a.problem().particles[k].x != b.problem().particles[k].x) +
              (a.problem().particles[k].y != b.problem().particles[k].y);
  CHECK(differ == 0);
}

TEST_CASE("a state whose densities are on other nodes is continued from a fresh solve") {
  // As a checkpoint of an engine version that discretized the same positions otherwise.
  bem::Problem p{.domain = bem::Domain::free_space, .H0 = 1};
  for (int i = 0; i < 4; ++i) p.particles.push_back({.x = 0.3 * i, .y = 2.3 * i, .radius = 1});
  const DynamicsOptions o{.t_end = 2, .tolerance = 1e-3};
  const bem::SolverOptions so{.accuracy = 1e-4, .threads = 2};
  Simulation a(p, so, o);
  for (int i = 0; i < 3; ++i) a.step();
  dynamics::State saved = a.state();
  saved.densities.resize(saved.densities.size() + 8, 0.0);  // another node count
  Simulation b(p, so, o);
  CHECK_FALSE(b.restore(saved));
  CHECK(b.observables().t == a.observables().t);
  CHECK(b.observables().step == a.observables().step);
  // The fresh solve's densities and first stage differ from the saved ones by the
  // solver's accuracy only, so both runs go on together to about that.
  CHECK(b.state().densities.size() == a.state().densities.size());
  for (int i = 0; i < 4; ++i) a.step(), b.step();
  double apart = 0;
  for (std::size_t k = 0; k < p.particles.size(); ++k)
    apart = std::max(apart, std::hypot(a.problem().particles[k].x - b.problem().particles[k].x,
                                       a.problem().particles[k].y - b.problem().particles[k].y));
  CHECK(apart < 1e-3);
  CHECK(b.observables().mu_eff == doctest::Approx(a.observables().mu_eff).epsilon(1e-4));
}

TEST_CASE("the Lyapunov function L = W - U_rep never decreases beyond the step error") {
  const double L = 30;
  bem::Problem p{.domain = bem::Domain::box, .Lx = L, .Ly = L, .H0 = 1};
  p.particles = dynamics::random_placement(L, L, 50, 1, 2000, 0.04, 3);  // 5.6 %
  Simulation s(p, {.accuracy = 1e-4, .threads = 2},
               {.t_end = 1.0, .tolerance = 1e-3, .max_steps = 10});
  double last = s.observables().lyapunov, rise = 0, worst_drop = 0;
  s.run([&](const Simulation&, const dynamics::Observables& o) {
    if (o.lyapunov >= last)
      rise += o.lyapunov - last;
    else
      worst_drop = std::max(worst_drop, last - o.lyapunov);
    last = o.lyapunov;
  });
  CHECK(rise > 0);
  CHECK(worst_drop < 1e-2 * rise);
}

TEST_CASE("1 and 2 threads take the same steps to the same positions, bitwise") {
  const bem::Problem p = sheared_lattice();
  const DynamicsOptions o{.t_end = 1, .gap_min = 0.04, .tolerance = 1e-2, .max_steps = 12};
  bem::SolverOptions one = fast, two = fast;
  one.threads = 1, two.threads = 2;
  Simulation a(p, one, o), b(p, two, o);
  a.run();
  b.run();
  CHECK(a.observables().step == b.observables().step);
  CHECK(a.observables().rejected == b.observables().rejected);
  CHECK(a.observables().t == b.observables().t);
  CHECK(a.observables().mu_eff == b.observables().mu_eff);
  std::size_t differ = 0;
  for (std::size_t k = 0; k < p.particles.size(); ++k)
    differ += (a.problem().particles[k].x != b.problem().particles[k].x) +
              (a.problem().particles[k].y != b.problem().particles[k].y);
  CHECK(differ == 0);
}

TEST_CASE("stages move the FMM plan of the step's start: the run of new plans, to its accuracy") {
  const bem::Problem p = sheared_lattice();
  const DynamicsOptions o{.t_end = 1, .gap_min = 0.04, .tolerance = 1e-2};
  bem::SolverOptions moved = fast, built = fast;
  built.fmm_reuse_shift = -1;
  Simulation a(p, moved, o), b(p, built, o);
  a.run();
  b.run();
  CHECK(a.work().fmm_plans_moved > 0);
  CHECK(b.work().fmm_plans_moved == 0);
  // The stages' solves only: the step's end builds its own plan, which a resumed run does too.
  CHECK(a.work().fmm_plans_moved <= a.work().solves - a.observables().step);
  CHECK(a.observables().step == b.observables().step);
  CHECK(a.observables().t == doctest::Approx(b.observables().t).epsilon(1e-12));
  double worst = 0, travelled = 0;
  for (std::size_t k = 0; k < p.particles.size(); ++k) {
    const auto &pa = a.problem().particles[k], &pb = b.problem().particles[k];
    worst = std::max(worst, std::hypot(pa.x - pb.x, pa.y - pb.y));
    travelled = std::max(travelled, std::hypot(pa.x - p.particles[k].x, pa.y - p.particles[k].y));
  }
  MESSAGE("moved plans ", a.work().fmm_plans_moved, " of ", a.work().solves, " solves; lists kept ",
          a.work().fmm_lists_kept, "; positions differ by ", worst, " R of ", travelled,
          " R travelled");
  CHECK(travelled > 0.1);
  CHECK(worst < fast.accuracy * travelled);
}

// The inner stages' force errors move each step's end by h b_i times them, and this
// lattice's chains amplify what moves them (0.011 R of 2.2 R travelled at 10 times the
// accuracy): still far less than the step error the tolerance allows, which a tenfold
// tighter tolerance shows (0.75 R).
TEST_CASE("inner stages to a looser stage_accuracy: fewer iterations, within the step error") {
  const bem::Problem p = sheared_lattice();
  const DynamicsOptions o{.integrator = dynamics::Integrator::bogacki_shampine,
                          .t_end = 1,
                          .gap_min = 0.04,
                          .tolerance = 1e-2};
  DynamicsOptions loose = o, tight = o;
  loose.stage_accuracy = 10 * fast.accuracy;
  tight.tolerance = o.tolerance / 10;
  Simulation a(p, fast, o), b(p, fast, loose), t(p, fast, tight);
  a.run();
  b.run();
  t.run();
  CHECK(b.work().gmres_iterations < 0.9 * a.work().gmres_iterations);
  // The step's start still lends its FMM plan to the looser stages (cut to their order).
  CHECK(b.work().fmm_plans_moved > 0);
  double stage_error = 0, step_error = 0, travelled = 0;
  for (std::size_t k = 0; k < p.particles.size(); ++k) {
    const auto &pa = a.problem().particles[k], &pb = b.problem().particles[k];
    const auto& pt = t.problem().particles[k];
    stage_error = std::max(stage_error, std::hypot(pa.x - pb.x, pa.y - pb.y));
    step_error = std::max(step_error, std::hypot(pa.x - pt.x, pa.y - pt.y));
    travelled = std::max(travelled, std::hypot(pa.x - p.particles[k].x, pa.y - p.particles[k].y));
  }
  MESSAGE("GMRES iterations ", a.work().gmres_iterations, " -> ", b.work().gmres_iterations, " in ",
          a.work().solves, " and ", b.work().solves, " solves; positions differ by ", stage_error,
          " R of ", travelled, " R travelled; from the tighter tolerance's by ", step_error, " R");
  CHECK(travelled > 0.1);
  CHECK(stage_error < 0.1 * step_error);

  // RKC2's stages are left alone: the same run, bitwise.
  DynamicsOptions rkc = o, rkc_loose = loose;
  rkc.integrator = rkc_loose.integrator = dynamics::Integrator::rkc2;
  rkc.t_end = rkc_loose.t_end = 0.3;
  Simulation c(p, fast, rkc), d(p, fast, rkc_loose);
  c.run();
  d.run();
  CHECK(c.work().gmres_iterations == d.work().gmres_iterations);
  for (std::size_t k = 0; k < p.particles.size(); ++k)
    CHECK(c.problem().particles[k].x == d.problem().particles[k].x);

  DynamicsOptions tighter = o;
  tighter.stage_accuracy = 0.5 * fast.accuracy;
  CHECK_THROWS_AS(Simulation(p, fast, tighter), std::invalid_argument);
}

// Far apart, two disks along the field are point dipoles (SPEC §3.2: p = 2 pi lambda R^2 H0
// alone), each in the other's field. Their co-energy (SPEC §3.3) gives each, in reduced
// units (SPEC §4.2) with R = 1,
//   F(r) = -4 pi lambda^2 / (r^3 (1 - lambda / r^2)^2)      (mutual induction: the factor)
// and both move, so dr/dt = 2 F(r): integrated,
//   8 pi lambda^2 t = G(r0) - G(r),   G(r) = r^4 / 4 - lambda r^2 + lambda^2 log r.
// The induced quadrupoles enter at relative order r^-4, so doubling the distances
// divides the mismatch by about 16. Without the factor (r^4 falling at 32 pi lambda^2 per
// tau) the mismatch is of order r^-2.
TEST_CASE("far apart along the field, two disks close in as mutually induced dipoles") {
  const double mu_r = 100, lambda = (mu_r - 1) / (mu_r + 1);
  const double k = 8 * std::numbers::pi * lambda * lambda;
  auto G = [&](double r) {
    return std::pow(r, 4) / 4 - lambda * r * r + lambda * lambda * std::log(r);
  };
  std::vector<double> mismatch, leading;
  for (double r0 : {12.0, 24.0}) {
    // Long enough to halve the distance by the leading law.
    const double T = (std::pow(r0, 4) - std::pow(r0 / 2, 4)) / (4 * k);
    Simulation s(free_pair(r0 - 2, true, mu_r), {.accuracy = 1e-8, .threads = 2},
                 {.t_end = T, .gap_min = 0.04, .tolerance = 1e-6, .dt_max = T});
    s.run();
    const double r = pair_gap(s.problem()) + 2;
    mismatch.push_back((G(r0) - G(r)) / k / T - 1);
    leading.push_back((std::pow(r0, 4) - std::pow(r, 4)) / (4 * k) / T - 1);
    MESSAGE("r0 = ", r0, ": ", s.observables().step, " steps, r(T) = ", r, ", mismatch ",
            mismatch.back(), ", leading law alone ", leading.back());
  }
  CHECK(std::abs(mismatch[0]) < 2e-3);
  CHECK(std::abs(mismatch[1]) < 2e-4);
  CHECK(std::abs(mismatch[0] / mismatch[1]) > 8);  // O(r^-4)
  const double order2 = std::log2(std::abs(leading[0] / leading[1]));
  CHECK(order2 == doctest::Approx(2).epsilon(0.15));  // O(r^-2) without mutual induction
}

// The rms error norm (DynamicsOptions::error_norm): where only a pair moves among
// particles that hardly do, its estimate is the pair's error times sqrt(2/M), so its steps
// are longer than the max norm's, and the hard-sphere rule holds all the same. The cap
// (DynamicsOptions::error_cap) bounds the pair's error by cap x tolerance: at 1 the steps
// are the max norm's exactly, and between 1 and sqrt(M/2) (3.2 here) the steps lie between.
TEST_CASE("the rms error norm: longer steps where few particles move, gap_min held, capped") {
  bem::Problem p = free_pair(0.6, true);
  for (int i = 0; i < 18; ++i)  // 30 R apart and from the pair: nearly still
    p.particles.push_back(
        {.x = 30.0 * (1 + i % 6), .y = 30.0 * (i / 6 - 1), .radius = 1, .mu_r = 100});
  struct Norm {
    dynamics::ErrorNorm norm;
    double cap;
  };
  const Norm norms[] = {{dynamics::ErrorNorm::max, 3},
                        {dynamics::ErrorNorm::rms, 1},
                        {dynamics::ErrorNorm::rms, 1.5},
                        {dynamics::ErrorNorm::rms, 1e9}};
  long steps[4] = {};
  double gap[4] = {}, x[4] = {};
  for (int k = 0; k < 4; ++k) {
    const DynamicsOptions o{.error_norm = norms[k].norm,
                            .t_end = 4,
                            .gap_min = 0.04,
                            .tolerance = 1e-5,
                            .error_cap = norms[k].cap};
    Simulation s(p, fast, o);
    s.run([&](const Simulation&, const dynamics::Observables& obs) {
      CHECK(obs.min_gap >= o.gap_min * (1 - 1e-9));
    });
    steps[k] = s.observables().step + s.observables().rejected;
    gap[k] = pair_gap(s.problem());
    x[k] = s.problem().particles[0].x;
  }
  MESSAGE("attempts: max ", steps[0], ", rms capped at 1 ", steps[1], ", at 1.5 ", steps[2],
          ", uncapped ", steps[3]);
  for (int k = 0; k < 4; ++k) CHECK(gap[k] == doctest::Approx(0.04).epsilon(0.05));
  CHECK(steps[1] == steps[0]);  // the cap at 1 is the max norm
  CHECK(x[1] == x[0]);
  CHECK(steps[2] < steps[0]);
  CHECK(steps[3] < steps[2]);
  CHECK(steps[3] < 0.85 * steps[0]);  // 59 and 45 when written
}

// Simulation::on_attempt: every attempt, accepted or rejected, with the error the
// controller judged, max(rms, largest / cap) of the particles' errors it reports; only
// the moving pair can hold the steps; and listening changes nothing. "Hold" counts the
// attempts whose error is at least 1e-3 of the tolerance: the first step, of 4e-6 tau,
// errs by 1e-13 everywhere, round-off, and which particle is largest there is chance
// (the still ones were, once the circles' series came into the FMM).
TEST_CASE("on_attempt reports every attempt with the particle errors the controller judged") {
  bem::Problem p = free_pair(0.6, true);
  for (int i = 0; i < 18; ++i)
    p.particles.push_back(
        {.x = 30.0 * (1 + i % 6), .y = 30.0 * (i / 6 - 1), .radius = 1, .mu_r = 100});
  const DynamicsOptions o{.error_norm = dynamics::ErrorNorm::rms,
                          .t_end = 4,
                          .gap_min = 0.04,
                          .tolerance = 1e-5,
                          .error_cap = 1.5};
  Simulation quiet(p, fast, o);
  quiet.run();
  Simulation s(p, fast, o);
  long attempts = 0, accepted = 0, estimated = 0, holding = 0, held_by_pair = 0;
  s.on_attempt([&](const Simulation::AttemptReport& r) {
    ++attempts, accepted += r.accepted;
    CHECK(r.t >= 0);
    CHECK(r.h > 0);
    CHECK(r.start.particles.size() == p.particles.size());
    CHECK(r.velocities.size() == p.particles.size());
    if (r.particle_errors.empty()) return;
    ++estimated;
    REQUIRE(r.particle_errors.size() == p.particles.size());
    double squares = 0, largest = 0;
    std::size_t worst = 0;
    for (std::size_t k = 0; k < r.particle_errors.size(); ++k) {
      squares += r.particle_errors[k] * r.particle_errors[k];
      if (r.particle_errors[k] > largest) largest = r.particle_errors[k], worst = k;
    }
    const double judged =
        std::max(std::sqrt(squares / double(r.particle_errors.size())), largest / o.error_cap);
    CHECK(r.error == doctest::Approx(judged).epsilon(1e-12));
    CHECK(r.accepted == (r.error <= o.tolerance));
    if (r.error < 1e-3 * o.tolerance) return;
    ++holding;
    held_by_pair += worst < 2;
  });
  s.run();
  MESSAGE(attempts, " attempts, ", accepted, " accepted, ", estimated, " with an estimate");
  CHECK(attempts == s.observables().step + s.observables().rejected);
  CHECK(accepted == s.observables().step);
  CHECK(estimated > 0);
  CHECK(holding > estimated / 2);
  CHECK(held_by_pair == holding);
  CHECK(s.problem().particles[0].x == quiet.problem().particles[0].x);
  CHECK(s.observables().step == quiet.observables().step);
}

#pragma once
// Everything a host program needs to embed mrfluid (docs/embedding.md): describe a system
// (bem::Problem: box, particles, field; dynamics::random_placement), solve it once
// (bem::Solver: forces, dipoles, mu_eff), step it (dynamics::Simulation, with a callback
// after every accepted step), read a case file (io::load_case), and route mrfluid's log
// (io::set_logger). Threads: bem::SolverOptions::threads, or one engine::Scheduler shared
// by every solver and simulation of the host. Reduced units throughout (SPEC §4.2).
//
//   mrf::bem::Problem p{.Lx = 20, .Ly = 20,
//                       .particles = mrf::dynamics::random_placement(20, 20, 6, 1, 2000, 1, 7)};
//   auto once = mrf::bem::Solver(p, {.accuracy = 1e-4}).solve();      // once.mu_eff, .forces
//   mrf::dynamics::Simulation sim(p, {.accuracy = 1e-4}, {.t_end = 1});
//   sim.run([](const auto& s, const mrf::dynamics::Observables& o) { /* o.t, o.mu_eff */ });
#include <mrfluid/bem/problem.hpp>
#include <mrfluid/bem/solver.hpp>
#include <mrfluid/dynamics/forces.hpp>
#include <mrfluid/dynamics/simulation.hpp>
#include <mrfluid/engine/scheduler.hpp>
#include <mrfluid/io/io.hpp>
#include <mrfluid/io/logging.hpp>
#include <mrfluid/version.hpp>

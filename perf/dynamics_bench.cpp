// Benchmark of the particle dynamics (issue 4): the seed's container and particles
// (SPEC §6), random start, a stretch of simulated time; wall time, steps, accepted and
// rejected, solves, GMRES iterations, seconds per step, and the time split by stage from
// the solver's own timers. JSON on stdout.
//
//   build/bin/dynamics_bench --count 341 --t-end 0.5 --threads 2
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iostream>
#include <mrfluid/dynamics/forces.hpp>
#include <mrfluid/dynamics/simulation.hpp>
#include <mrfluid/engine/memory.hpp>
#include <mrfluid/io/checkpoint.hpp>
#include <mrfluid/io/positions_file.hpp>
#include <nlohmann/json.hpp>

int main(int argc, char** argv) {
  mrf::engine::keep_freed_memory();  // engine/memory.hpp
  CLI::App app{"mrfluid dynamics benchmark"};
  int count = 341, threads = 1;
  long max_steps = 1000000;
  double t_end = 0.5, accuracy = 1e-3, tolerance = 1e-2, error_cap = 3, stage_accuracy = 0,
         contact_margin = 0;
  unsigned long seed = 1;
  bool trace = false, no_circle_series = false;
  int cluster_size = 8;
  std::size_t cluster_unknowns = 256;
  double reuse_shift = 0.05, cluster_gap = 0, fmm_reuse_shift = 0.1, resolution = 1;
  std::vector<double> box{158, 66.67};
  std::string attempts_file;
  std::string positions, save_state, restore_state, integrator = "adaptive", error_norm = "max";
  app.add_option("--count", count, "particles (seed: 170, 341, 511, 682, 1024)");
  app.add_option("--t-end", t_end, "simulated time, tau (0.09 s is 142 tau at Re = 1e-3)");
  app.add_option("--max-steps", max_steps, "stop after this many accepted steps");
  app.add_option("--threads", threads, "worker threads");
  app.add_option("--accuracy", accuracy, "force accuracy of each solve");
  app.add_flag("--no-circle-series", no_circle_series,
               "the particles' near field as point sums plus the near matrix's corrections "
               "(the path before 2026-12-25)");
  app.add_option("--tolerance", tolerance, "local error per step, R");
  app.add_option("--resolution", resolution,
                 "multiplies every particle's nodes (2: twice the resolution)");
  app.add_option("--integrator", integrator, "adaptive (the default), bogacki-shampine or rkc2")
      ->check(CLI::IsMember({"adaptive", "bogacki-shampine", "rkc2"}));
  app.add_option("--error-norm", error_norm, "max (the default) or rms over the particles")
      ->check(CLI::IsMember({"max", "rms"}));
  app.add_option("--error-cap", error_cap,
                 "with --error-norm rms: no particle's error above this times the tolerance");
  app.add_option("--contact-margin", contact_margin,
                 "dynamics.contact_margin, R (0: a tenth of the tolerance, at most of gap_min)");
  app.add_option("--stage-accuracy", stage_accuracy,
                 "force accuracy of Bogacki-Shampine's inner stages (0: --accuracy)");
  app.add_option("--seed", seed, "placement seed");
  app.add_flag("--trace", trace, "one line per accepted step on stderr (t, dt, rejected, GMRES)");
  app.add_option(
      "--cluster-gap", cluster_gap,
      "preconditioner clusters within this gap, R (0: none, the default; 0.25 joins pairs)");
  app.add_option("--cluster-size", cluster_size, "preconditioner: largest cluster, particles");
  app.add_option("--cluster-unknowns", cluster_unknowns,
                 "preconditioner: largest cluster, unknowns");
  app.add_option("--reuse-shift", reuse_shift,
                 "preconditioner: reuse a block of the step's start up to this shape change, R "
                 "(negative: never)");
  app.add_option("--fmm-reuse-shift", fmm_reuse_shift,
                 "stages move the FMM plan of the step's start while no node moved farther, R "
                 "(negative: every solve builds its own)");
  app.add_option("--box", box,
                 "the container's sides Lx Ly, R (the seed's cases: 158 66.666667, 2.37e-4 x "
                 "1e-4 m at R = 1.5e-6 m; 66.67, the default, is what the earlier entries of "
                 "perf/RESULTS.md ran with)")
      ->expected(2);
  app.add_option(
      "--attempts", attempts_file,
      "write every attempt at a step to this CSV: its error, the particles' largest "
      "errors by rank, and where the worst particle stood (perf/attempts.py sums it up)");
  app.add_option("--positions", positions,
                 "start from these centres (x,y in R per line), e.g. a clustered state, "
                 "instead of a random placement");
  app.add_option("--save-state", save_state,
                 "write the integrator's state to this checkpoint file after every accepted "
                 "step (to replay a step that went wrong)");
  app.add_option(
      "--restore", restore_state,
      "continue from a state --save-state wrote, or a run's checkpoint.h5 (same --count and "
      "options; a seed case's checkpoint with --box 158 66.666667)");
  CLI11_PARSE(app, argc, argv);

  mrf::bem::Problem p{.domain = mrf::bem::Domain::box, .Lx = box[0], .Ly = box[1], .H0 = 1};
  if (positions.empty())
    p.particles = mrf::dynamics::random_placement(p.Lx, p.Ly, count, 1, 2000, 0.04, seed);
  else
    for (const auto& c : mrf::io::read_positions(positions))
      p.particles.push_back({.x = c[0], .y = c[1], .radius = 1, .mu_r = 2000});
  count = int(p.particles.size());
  const auto t0 = std::chrono::steady_clock::now();
  mrf::dynamics::Simulation sim(
      p,
      {.resolution = resolution,
       .accuracy = accuracy,
       .cluster_gap = cluster_gap,
       .cluster_size = cluster_size,
       .cluster_unknowns = cluster_unknowns,
       .cluster_reuse_shift = reuse_shift,
       .fmm_reuse_shift = fmm_reuse_shift,
       .circle_series = !no_circle_series,
       .threads = threads},
      {.integrator = integrator == "rkc2"       ? mrf::dynamics::Integrator::rkc2
                     : integrator == "adaptive" ? mrf::dynamics::Integrator::adaptive
                                                : mrf::dynamics::Integrator::bogacki_shampine,
       .error_norm =
           error_norm == "rms" ? mrf::dynamics::ErrorNorm::rms : mrf::dynamics::ErrorNorm::max,
       .t_end = t_end,
       .tolerance = tolerance,
       .error_cap = error_cap,
       .stage_accuracy = stage_accuracy,
       .contact_margin = contact_margin,
       .max_steps = max_steps});
  if (!restore_state.empty()) {
    const auto c = mrf::io::read_checkpoint(restore_state);
    const auto& k = c.stiffness;
    const bool exact = sim.restore({c.t,
                                    c.dt,
                                    c.step,
                                    c.rejected,
                                    c.positions,
                                    c.densities,
                                    c.velocities,
                                    {k.stabilized, k.rho, k.rho_step, k.stiff_steps,
                                     k.switched_step, k.mode, k.h_last, k.err_last}});
    if (!exact)
      std::cerr << restore_state << ": densities of another discretization (another engine "
                << "version); continued from a fresh solve at its positions\n";
  }
  std::ofstream attempts;
  // e<n>: the n-th largest particle error; rms_without_<n>: the rms over all but the n
  // largest (so that rms_without_<n> and e<n+1> judge a step without those n).
  static constexpr std::size_t ranks[] = {1, 2, 3, 5, 10, 20, 50, 100},
                               without[] = {1, 2, 4, 9, 19, 49, 99};
  const double touching = mrf::dynamics::contact_gap(0.04, tolerance);
  if (!attempts_file.empty()) {
    attempts.open(attempts_file);
    if (!attempts) {
      std::cerr << "cannot write " << attempts_file << '\n';
      return 1;
    }
    attempts << "t,h,integrator,accepted,error,rms";
    for (std::size_t n : ranks) attempts << ",e" << n;
    for (std::size_t n : without) attempts << ",rms_without_" << n;
    attempts << ",worst,worst_speed,worst_gap,worst_neighbour,worst_closing,worst_touching\n";
    attempts.precision(9);
    sim.on_attempt([&](const mrf::dynamics::Simulation::AttemptReport& r) {
      attempts << r.t << ',' << r.h << ',' << (r.stabilized ? "rkc2" : "bs3") << ','
               << int(r.accepted) << ',' << r.error;
      const auto& e = r.particle_errors;
      if (e.empty()) {
        attempts << std::string(1 + std::size(ranks) + std::size(without) + 6, ',') << '\n';
        return;
      }
      std::vector<double> sorted(e.begin(), e.end());
      std::sort(sorted.begin(), sorted.end(), std::greater<>());
      std::vector<double> tail(sorted.size() + 1, 0.0);  // squares summed from rank n on
      for (std::size_t n = sorted.size(); n-- > 0;) tail[n] = tail[n + 1] + sorted[n] * sorted[n];
      const std::size_t M = sorted.size();
      attempts << ',' << std::sqrt(tail[0] / double(M));
      for (std::size_t n : ranks) attempts << ',' << (n <= M ? sorted[n - 1] : 0.0);
      for (std::size_t n : without)
        attempts << ',' << (n < M ? std::sqrt(tail[n] / double(M - n)) : 0.0);
      // The worst particle's nearest surface: another particle's (the speed at which
      // they close in) or a wall's (-1).
      const auto& P = r.start.particles;
      const std::size_t k = std::size_t(std::max_element(e.begin(), e.end()) - e.begin());
      double gap =
                 std::min({P[k].x, r.start.Lx - P[k].x, P[k].y, r.start.Ly - P[k].y}) - P[k].radius,
             closing = 0;
      long neighbour = -1;
      for (std::size_t l = 0; l < P.size(); ++l) {
        if (l == k) continue;
        const double dx = P[l].x - P[k].x, dy = P[l].y - P[k].y, d = std::hypot(dx, dy);
        if (d - P[k].radius - P[l].radius < gap) {
          gap = d - P[k].radius - P[l].radius, neighbour = long(l);
          const auto& vk = r.velocities[k];
          const auto& vl = r.velocities[l];
          closing = -((vl[0] - vk[0]) * dx + (vl[1] - vk[1]) * dy) / d;
        }
      }
      attempts << ',' << k << ',' << std::hypot(r.velocities[k][0], r.velocities[k][1]) << ','
               << gap << ',' << neighbour << ',' << closing << ',' << int(gap < touching) << '\n';
    });
  }
  sim.run([&](const mrf::dynamics::Simulation& s, const mrf::dynamics::Observables& o) {
    if (!save_state.empty()) {
      const auto st = s.state();
      mrf::io::Checkpoint c;
      c.step = st.step, c.rejected = st.rejected, c.t = st.t, c.dt = st.dt, c.frames = 1;
      c.positions = st.positions, c.densities = st.densities, c.velocities = st.velocities;
      const auto& k = st.stiffness;
      c.stiffness = {k.stabilized,    k.rho,  k.rho_step, k.stiff_steps,
                     k.switched_step, k.mode, k.h_last,   k.err_last};
      mrf::io::write_checkpoint(save_state, c);
    }
    if (!trace) return;
    const auto stiffness = s.state().stiffness;
    std::cerr << "step " << o.step << " t " << o.t << " dt " << o.dt << " rejected " << o.rejected
              << " (err " << s.work().rejected_error << " stage " << s.work().rejected_inadmissible
              << " overshoot " << s.work().rejected_overshoot << ") gmres " << o.gmres_iterations
              << " rkc2 " << stiffness.stabilized << " rho " << stiffness.rho << " solves "
              << s.work().solves << " wall " << o.wall_seconds << " mu_eff " << o.mu_eff
              << " largest " << o.largest_cluster << '\n';
  });
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto& o = sim.observables();
  const auto& w = sim.work();
  nlohmann::json j{
      {"count", count},
      {"box", box},
      {"threads", threads},
      {"accuracy", accuracy},
      {"circle_series", !no_circle_series},
      {"tolerance", tolerance},
      {"integrator", integrator},
      {"error_norm", error_norm},
      {"error_cap", error_cap},
      {"stage_accuracy", stage_accuracy},
      {"contact_margin", contact_margin},
      {"cluster_gap", cluster_gap},
      {"resolution", resolution},
      {"cluster_size", cluster_size},
      {"cluster_unknowns", cluster_unknowns},
      {"reuse_shift", reuse_shift},
      {"fmm_reuse_shift", fmm_reuse_shift},
      {"positions", positions},
      {"t_reached", o.t},
      {"wall_seconds", wall},
      {"accepted", o.step},
      {"rejected", o.rejected},
      {"rejected_by_cause",
       {{"error", w.rejected_error},
        {"inadmissible_stage", w.rejected_inadmissible},
        {"overshoot", w.rejected_overshoot}}},
      {"preconditioner_blocks", {{"factored", w.clusters_factored}, {"reused", w.clusters_reused}}},
      {"fmm_plans", {{"moved", w.fmm_plans_moved}, {"lists_kept", w.fmm_lists_kept}}},
      {"solves", w.solves},
      {"stiffness_solves", w.stiffness_solves},
      {"steps_stabilized", w.steps_stabilized},
      {"gmres_iterations", w.gmres_iterations},
      {"seconds_per_step", wall / std::max(1L, o.step)},
      {"mu_eff", o.mu_eff},
      {"min_gap", o.min_gap},
      {"largest_cluster", o.largest_cluster},
      {"stage_seconds",
       {{"discretize", w.solve.discretize},
        {"fmm_setup", w.solve.fmm_setup},
        {"near_field", w.solve.near_field},
        {"preconditioner", w.solve.preconditioner},
        {"setup_wall", w.solve.setup},
        {"gmres_far_and_near", w.solve.matvec},
        {"gmres_block_solves", w.solve.block_solves},
        {"gmres_overhead", w.solve.gmres - w.solve.matvec - w.solve.block_solves},
        {"forces_and_observables", w.solve.observables},
        {"repulsion_and_projection", w.repulsion_and_projection}}}};
  std::cout << j.dump() << std::endl;
}

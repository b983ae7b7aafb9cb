// Can a particle's magnetic force *change* be computed from a small problem around it?
// A multirate step would sub-step the few fast particles between the global solves with
// forces F_i(x) ~ F_i^global(x0) + F_i^local(x) - F_i^local(x0), where F^local solves only
// the particles within `radius` of the moving ones, in free space under H0 (or in the box,
// with `--local-box`). This probe
// measures that correction's error against global solves, and what a local solve costs.
//
// For each of the `count` fastest particles (projected speed, SPEC §4.2, at least `wall`
// radii from the walls) it moves the particle by `delta` along its projected velocity and
// compares the change of every nearby particle's force, global against local, per radius.
//
//   build/bin/local_force_probe --checkpoint STATE.h5 --count 8 --delta 0.02 --radius 3,5,8
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <mrfluid/bem/solver.hpp>
#include <mrfluid/dynamics/forces.hpp>
#include <mrfluid/engine/memory.hpp>
#include <numeric>

#include "probe_state.hpp"

namespace {

using mrf::bem::Vec2;

double distance(const mrf::bem::Particle& a, const mrf::bem::Particle& b) {
  return std::hypot(a.x - b.x, a.y - b.y);
}

}  // namespace

int main(int argc, char** argv) {
  mrf::engine::keep_freed_memory();  // engine/memory.hpp
  CLI::App app{"mrfluid: local force changes against global ones (a multirate feasibility probe)"};
  std::string checkpoint, positions;
  double accuracy = 1e-5, delta = 0.02, wall = 8;
  std::vector<double> radii{3, 5, 8};
  int threads = 1, count = 8;
  bool free_space = false, local_box = false;
  app.add_option("--checkpoint", checkpoint, "a run's checkpoint.h5 (reduced units)");
  app.add_option("--positions", positions,
                 "or centres (x,y in R per line) in the seed's box, mu_r 2000, gap_min 0.04 R");
  app.add_option("--accuracy", accuracy, "force accuracy of every solve");
  app.add_option("--delta", delta, "displacement along the projected velocity, R");
  app.add_option("--radius", radii,
                 "local problems: particles whose surface is within this of "
                 "the moved one's, R")
      ->delimiter(',');
  app.add_option("--count", count, "particles probed (the fastest)");
  app.add_option("--wall", wall, "probed particles at least this far from the walls, R");
  app.add_option("--threads", threads, "worker threads");
  app.add_flag("--free-space", free_space,
               "the global problem in free space too (the same particles, no walls)");
  app.add_flag("--local-box", local_box,
               "the local problems in the box, with its walls (instead of free space)");
  CLI11_PARSE(app, argc, argv);

  const auto state = mrf::perf::read_probe_state(checkpoint, positions, 0.04, 0.003);
  mrf::bem::Problem p = state.problem;
  const double gap_min = state.gap_min, tolerance = state.tolerance;
  const mrf::dynamics::Repulsion rep = state.repulsion;
  if (free_space) p.domain = mrf::bem::Domain::free_space;
  const std::size_t M = p.particles.size();

  mrf::bem::SolverOptions so{.accuracy = accuracy, .cross_checks = false, .threads = threads};
  so.scheduler = std::make_shared<mrf::engine::Scheduler>(threads);
  auto forces = [&](const mrf::bem::Problem& q, double* seconds = nullptr) {
    const auto t0 = std::chrono::steady_clock::now();
    mrf::bem::Solver s(q, so);
    auto f = s.solve().forces;
    if (seconds)
      *seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return f;
  };

  // The projected velocities of the stepper's touching contacts give each particle's
  // direction of motion.
  const double contact = mrf::dynamics::contact_gap(gap_min, tolerance);
  const auto contacts = mrf::dynamics::find_contacts(p, gap_min, contact, 0, {});
  const std::vector<Vec2> F0 = forces(p);
  std::vector<Vec2> v = F0;
  mrf::dynamics::add_repulsion(p, rep, v);
  mrf::dynamics::project_velocities(p, contacts, v);

  std::vector<std::size_t> order(M);
  std::iota(order.begin(), order.end(), 0);
  std::erase_if(order, [&](std::size_t k) {
    const auto& q = p.particles[k];
    return std::min({q.x, p.Lx - q.x, q.y, p.Ly - q.y}) < wall;
  });
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return std::hypot(v[a][0], v[a][1]) > std::hypot(v[b][0], v[b][1]);
  });
  order.resize(std::min<std::size_t>(order.size(), std::size_t(count)));
  double fmax = 0;
  for (const auto& f : F0) fmax = std::max(fmax, std::hypot(f[0], f[1]));

  std::cout << "particles " << M << ", accuracy " << accuracy << ", delta " << delta
            << " R, largest force " << fmax << "\n";
  std::cout << "particle,speed,radius,local_particles,dF_global_self,err_self,"
               "err_neighbours,err_uncorrected,local_solve_s,ratio_self,cos_self\n";
  for (const std::size_t i : order) {
    const double s = std::hypot(v[i][0], v[i][1]);
    mrf::bem::Problem q = p;
    q.particles[i].x += delta * v[i][0] / s, q.particles[i].y += delta * v[i][1] / s;
    const auto F1 = forces(q);
    // The neighbours whose force change is judged: within 3 R of i's surface.
    std::vector<std::size_t> judged;
    for (std::size_t k = 0; k < M; ++k)
      if (distance(p.particles[k], p.particles[i]) - 2 < 3) judged.push_back(k);
    auto change = [&](std::size_t k) { return Vec2{F1[k][0] - F0[k][0], F1[k][1] - F0[k][1]}; };
    double scale = 0;  // the largest global change among the judged particles
    for (std::size_t k : judged) scale = std::max(scale, std::hypot(change(k)[0], change(k)[1]));
    for (const double r : radii) {
      mrf::bem::Problem lp = p;
      lp.particles.clear();
      if (!local_box) lp.domain = mrf::bem::Domain::free_space;
      std::vector<std::size_t> members;
      for (std::size_t k = 0; k < M; ++k)
        if (distance(p.particles[k], p.particles[i]) - 2 < r) members.push_back(k);
      for (std::size_t k : members) lp.particles.push_back(p.particles[k]);
      double seconds = 0;
      const auto L0 = forces(lp, &seconds);
      auto lq = lp;
      const auto at = std::size_t(std::find(members.begin(), members.end(), i) - members.begin());
      lq.particles[at] = q.particles[i];
      const auto L1 = forces(lq);
      double self = 0, others = 0, uncorrected = 0, ratio = 0, cosine = 0;
      for (std::size_t m = 0; m < members.size(); ++m) {
        const std::size_t k = members[m];
        if (std::find(judged.begin(), judged.end(), k) == judged.end()) continue;
        const Vec2 g = change(k);
        const double e = std::hypot(L1[m][0] - L0[m][0] - g[0], L1[m][1] - L0[m][1] - g[1]);
        if (k == i) {
          self = e / std::hypot(g[0], g[1]);
          const Vec2 l{L1[m][0] - L0[m][0], L1[m][1] - L0[m][1]};
          ratio = std::hypot(l[0], l[1]) / std::hypot(g[0], g[1]);
          const double norms = std::hypot(l[0], l[1]) * std::hypot(g[0], g[1]);
          cosine = norms > 0 ? (l[0] * g[0] + l[1] * g[1]) / norms : 0;
          // The local force itself in place of the global one: what the correction avoids.
          uncorrected =
              std::hypot(L1[m][0] - F1[k][0], L1[m][1] - F1[k][1]) / std::hypot(F1[k][0], F1[k][1]);
        } else {
          others = std::max(others, e / scale);
        }
      }
      const Vec2 g = change(i);
      std::cout << i << ',' << s << ',' << r << ',' << members.size() << ','
                << std::hypot(g[0], g[1]) / fmax << ',' << self << ',' << others << ','
                << uncorrected << ',' << seconds << ',' << ratio << ',' << cosine << "\n";
    }
  }
}

// The Jacobian of the particles' projected velocities (SPEC §4.2) at one state, from
// finite differences over a distance-2 colouring of the near-neighbour graph (Curtis,
// Powell & Reid 1974): each colour's particles are displaced together, one solve per
// colour and direction, and each particle's velocity change is credited to the one
// displaced particle within its neighbourhood. The long-range couplings beyond the
// neighbourhood are left out, so this is the local part of J: what a linearly implicit
// step would treat implicitly. Reports the spectrum of its symmetric part, its asymmetry,
// and how well it reproduces directional derivatives of the full right-hand side.
//
//   build/bin/jacobian_probe --checkpoint RUN/checkpoint.h5 --threads 2
#include <CLI/CLI.hpp>
#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <iostream>
#include <mrfluid/bem/solver.hpp>
#include <mrfluid/dynamics/forces.hpp>
#include <mrfluid/engine/memory.hpp>
#include <nlohmann/json.hpp>
#include <random>

#include "contact_linearisation.hpp"
#include "probe_state.hpp"
#include "probe_velocity.hpp"

using mrf::bem::Vec2;

int main(int argc, char** argv) {
  mrf::engine::keep_freed_memory();  // engine/memory.hpp
  CLI::App app{"mrfluid: the local Jacobian of the particle dynamics at one state"};
  std::string checkpoint, positions, dump;
  double accuracy = 1e-3, delta = 1e-2, range = 0.5, gap_min = 0.04, tolerance = 0.003, step = 0;
  int threads = 1;
  app.add_option("--checkpoint", checkpoint, "a run's checkpoint.h5 (reduced units)");
  app.add_option("--positions", positions, "or centres (x,y in R per line)");
  app.add_option("--accuracy", accuracy, "force accuracy of each solve");
  app.add_option("--delta", delta, "finite-difference displacement, R");
  app.add_option("--range", range, "neighbours: gaps below this, R");
  app.add_option("--gap-min", gap_min, "dynamics.gap_min, R (with --positions)");
  app.add_option("--tolerance", tolerance,
                 "dynamics.tolerance (sets the contact margin), R (with --positions)");
  app.add_option("--threads", threads, "worker threads");
  app.add_option("--step", step,
                 "project on the contacts of a step this long (tau), speculative ones included");
  app.add_option("--dump", dump, "write the local Jacobian and the contacts' normals here");
  CLI11_PARSE(app, argc, argv);

  const auto state = mrf::perf::read_probe_state(checkpoint, positions, gap_min, tolerance);
  mrf::bem::Problem p = state.problem;
  gap_min = state.gap_min, tolerance = state.tolerance;
  const mrf::dynamics::Repulsion rep = state.repulsion;
  const mrf::io::Checkpoint& saved = state.checkpoint;
  const std::size_t M = p.particles.size();
  const auto t_start = std::chrono::steady_clock::now();

  mrf::bem::SolverOptions so{.accuracy = accuracy, .cross_checks = false, .threads = threads};
  so.scheduler = std::make_shared<mrf::engine::Scheduler>(threads);
  const double contact = mrf::dynamics::contact_gap(gap_min, tolerance);
  // The stepper's contacts for a step of length `step` (speculative ones included), or the
  // touching ones only (step = 0).
  mrf::dynamics::Contacts contacts = mrf::dynamics::find_contacts(p, gap_min, contact, 0, {});
  mrf::perf::ProbeVelocity f{so, rep, &contacts};
  if (step > 0) contacts = mrf::dynamics::step_contacts(p, gap_min, contact, step, f(p, false));
  mrf::bem::DensityField base;
  const std::vector<Vec2> f0 = f(p, true, &base);
  const std::vector<Vec2> u0 = f(p, false);
  f.warm = &base;

  // Neighbours: gaps below `range` (a cell list would do; M^2 is seconds here).
  std::vector<std::vector<std::size_t>> near(M);
  for (std::size_t i = 0; i < M; ++i)
    for (std::size_t j = i + 1; j < M; ++j) {
      const double d =
          std::hypot(p.particles[i].x - p.particles[j].x, p.particles[i].y - p.particles[j].y) - 2;
      if (d < range) near[i].push_back(j), near[j].push_back(i);
    }
  // Greedy distance-2 colouring: no two particles of a colour share a neighbour.
  std::vector<int> colour(M, -1);
  int colours = 0;
  for (std::size_t i = 0; i < M; ++i) {
    std::vector<char> used(M + 1, 0);
    auto mark = [&](std::size_t k) {
      if (colour[k] >= 0) used[std::size_t(colour[k])] = 1;
    };
    for (std::size_t j : near[i]) {
      mark(j);
      for (std::size_t k : near[j]) mark(k);
    }
    int c = 0;
    while (used[std::size_t(c)]) ++c;
    colour[i] = c, colours = std::max(colours, c + 1);
  }

  // J(2j + a, 2i + b) = d v_j[a] / d x_i[b].
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(Eigen::Index(2 * M), Eigen::Index(2 * M));
  for (int c = 0; c < colours; ++c)
    for (int b = 0; b < 2; ++b) {
      mrf::bem::Problem q = p;
      for (std::size_t i = 0; i < M; ++i)
        if (colour[i] == c) (b == 0 ? q.particles[i].x : q.particles[i].y) += delta;
      const auto v = f(q, false);
      for (std::size_t j = 0; j < M; ++j) {
        auto credit = [&](std::size_t i) {
          if (colour[i] != c) return;
          for (int a = 0; a < 2; ++a)
            J(Eigen::Index(2 * j + a), Eigen::Index(2 * i + b)) = (v[j][a] - u0[j][a]) / delta;
        };
        credit(j);
        for (std::size_t i : near[j]) credit(i);
      }
    }

  // The contacts held as equalities: n . (d_l - d_k) = 0 for pairs, n . d_k = 0 for walls.
  // The projected dynamics moves in their null space Z; its linearisation there is
  // Z^T J Z (the constraint forces' turning with the bonds left out).
  const std::size_t rows = contacts.pairs.size() + contacts.walls.size();
  const Eigen::MatrixXd Ct = mrf::perf::contact_normals(p, contacts);
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(Ct);
  const Eigen::Index rank = rows ? qr.rank() : 0;
  const Eigen::MatrixXd Q = qr.householderQ();
  const Eigen::MatrixXd Z = Q.rightCols(Eigen::Index(2 * M) - rank);
  // The contact forces lambda of the projection, f0 = u0 + C^T lambda (unit mobility), and
  // their turning with the bonds (contact_linearisation.hpp).
  Eigen::VectorXd df(Eigen::Index(2 * M));
  for (std::size_t k = 0; k < M; ++k)
    for (int a = 0; a < 2; ++a) df[Eigen::Index(2 * k + a)] = f0[k][a] - u0[k][a];
  const Eigen::VectorXd lambda_c = rows ? Eigen::VectorXd(qr.solve(df)) : Eigen::VectorXd();
  Eigen::MatrixXd Jt = J;
  if (rows) mrf::perf::add_contact_turning(p, contacts, lambda_c, Jt);

  // --dump: the contact-corrected local Jacobian and the contacts' normals, for comparing
  // states offline (how long a Jacobian stays good for a linearly implicit step):
  // int64 n = 2M, int64 rows, then Jt (n x n), C^T (n x rows) and J without the contacts'
  // turning term (n x n), column-major doubles.
  if (!dump.empty()) {
    std::ofstream out(dump, std::ios::binary);
    const std::int64_t n = Jt.rows(), r = std::int64_t(rows);
    out.write(reinterpret_cast<const char*>(&n), sizeof n);
    out.write(reinterpret_cast<const char*>(&r), sizeof r);
    out.write(reinterpret_cast<const char*>(Jt.data()), std::streamsize(sizeof(double) * n * n));
    out.write(reinterpret_cast<const char*>(Ct.data()), std::streamsize(sizeof(double) * n * r));
    out.write(reinterpret_cast<const char*>(J.data()), std::streamsize(sizeof(double) * n * n));
    if (!out) throw std::runtime_error(dump + ": cannot write the Jacobian");
  }

  // The softest mode's participation (Sum |m_k|^2)^2 / Sum |m_k|^4 over particles.
  auto participation = [&](const Eigen::VectorXd& u) {
    double s2 = 0, s4 = 0;
    for (std::size_t k = 0; k < M; ++k) {
      const double m2 = u[Eigen::Index(2 * k)] * u[Eigen::Index(2 * k)] +
                        u[Eigen::Index(2 * k + 1)] * u[Eigen::Index(2 * k + 1)];
      s2 += m2, s4 += m2 * m2;
    }
    return s4 > 0 ? s2 * s2 / s4 : 0.0;
  };
  // Directional derivatives of the projected right-hand side (what the stepper sees)
  // against the local J: along a direction in the contacts' null space.
  auto check = [&](const Eigen::VectorXd& dir) {
    const double umax = dir.cwiseAbs().maxCoeff();
    mrf::bem::Problem q = p;
    for (std::size_t i = 0; i < M; ++i)
      q.particles[i].x += delta * dir[Eigen::Index(2 * i)] / umax,
          q.particles[i].y += delta * dir[Eigen::Index(2 * i + 1)] / umax;
    const auto v = f(q, true);
    Eigen::VectorXd fd(Eigen::Index(2 * M));
    for (std::size_t j = 0; j < M; ++j)
      for (int a = 0; a < 2; ++a)
        fd[Eigen::Index(2 * j + a)] = (v[j][a] - f0[j][a]) / (delta / umax);
    const Eigen::VectorXd local = Jt * dir;
    const Eigen::VectorXd zfd = Z.transpose() * fd, zlocal = Z.transpose() * local;
    return nlohmann::json{{"relative_difference_in_null_space", (zfd - zlocal).norm() / zfd.norm()},
                          {"rayleigh_full", dir.dot(fd) / dir.squaredNorm()},
                          {"rayleigh_local", dir.dot(local) / dir.squaredNorm()}};
  };
  auto spectrum = [&](const Eigen::MatrixXd& A) {
    const Eigen::MatrixXd Sym = 0.5 * (A + A.transpose());
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(Sym);
    const Eigen::VectorXd& lambda = eig.eigenvalues();  // ascending
    nlohmann::json counts;
    for (double x : {1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0, 200.0}) {
      long below = 0, above = 0;
      for (Eigen::Index k = 0; k < lambda.size(); ++k) below += lambda[k]<-x, above += lambda[k]> x;
      counts[std::to_string(int(x))] = {below, above};
    }
    return std::make_pair(
        nlohmann::json{{"dimension", A.rows()},
                       {"most_negative", lambda[0]},
                       {"most_positive", lambda[lambda.size() - 1]},
                       {"asymmetry", (A - A.transpose()).norm() / (A + A.transpose()).norm()},
                       {"eigenvalues_below_minus_above_plus", counts}},
        Eigen::VectorXd(eig.eigenvectors().col(0)));
  };
  auto [free_spectrum, free_mode] = spectrum(J);
  auto [held_spectrum, held_mode] = spectrum(Z.transpose() * Jt * Z);
  const Eigen::VectorXd stiffest = Z * held_mode;
  held_spectrum["participation_of_most_negative"] = participation(stiffest);
  held_spectrum["check_stiffest"] = check(stiffest);
  held_spectrum["check_stiffest_reversed"] = check(-stiffest);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal;
  Eigen::VectorXd random(Z.cols());
  for (Eigen::Index k = 0; k < random.size(); ++k) random[k] = normal(rng);
  held_spectrum["check_random"] = check(Z * random);
  long degree = 0;
  for (const auto& n : near) degree = std::max<long>(degree, long(n.size()));
  nlohmann::json out{
      {"particles", M},
      {"t", saved.t},
      {"dt", saved.dt},
      {"rho_of_checkpoint", saved.stiffness.rho},
      {"accuracy", accuracy},
      {"delta", delta},
      {"range", range},
      {"step", step},
      {"speculative_contacts", std::count_if(contacts.pair_allow.begin(), contacts.pair_allow.end(),
                                             [](double a) { return a > 0; })},
      {"contacts", contacts.pairs.size()},
      {"wall_contacts", contacts.walls.size()},
      {"largest_degree", degree},
      {"colours", colours},
      {"constraint_rank", rank},
      {"unconstrained", free_spectrum},
      {"in_the_contacts_null_space", held_spectrum},
      {"solves", f.solves},
      {"seconds",
       std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count()}};
  std::cout << out.dump(1) << '\n';
}

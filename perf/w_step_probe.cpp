// How long could a linearly implicit step be in a dense late phase? From one state, this
// probe takes steps of a Rosenbrock-W method with the local Jacobian of jacobian_probe
// (its --dump, the magnetic and repulsive part, taken once at the state) and compares
// where they land with reference states at the same times (a run at a tighter tolerance).
//
// The method is ROS2 (Verwer, Spee, Blom & Hundsdorfer 1999): second order for any matrix
// in place of the Jacobian, L-stable, two solves a step,
//   (I - g h A) k1 = f(x0),  (I - g h A) k2 = f(x0 + h k1) - 2 k1,  g = 1 + 1/sqrt(2),
//   x1 = x0 + 3/2 h k1 + 1/2 h k2,  error estimate x1 - (x0 + h k1) = h/2 (k1 + k2).
// f is the projected velocity of the step's contacts (speculative ones included, as the
// engine's stages), and A acts in the null space Z of the contacts that the projection
// holds tight: A = Z^T (J + T) Z with T the contacts' turning term, rebuilt every step from
// the projection's multipliers (perf/RESULTS.md: a stale T gets stiff modes' signs wrong).
// Motion across those contacts is left explicit (A = 0 there, Heun's step). The step ends
// with the engine's position projection onto gap_min. `--explicit` takes A = 0 everywhere
// for comparison; `--exact` the projected velocity's own Jacobian in Z, one solve per
// direction; `--krylov` solves the stages with products from solves (perf/RESULTS.md).
//
//   build/bin/w_step_probe --checkpoint L72.h5 --jacobian J_L72.bin --accuracy 1e-4
//       --reference R72.2.h5 --substeps 1,2,4
#include <CLI/CLI.hpp>
#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <iostream>
#include <mrfluid/engine/memory.hpp>
#include <nlohmann/json.hpp>

#include "contact_linearisation.hpp"
#include "probe_state.hpp"
#include "probe_velocity.hpp"

namespace {

using Eigen::Index;
using mrf::bem::Vec2;

// The third block of jacobian_probe --dump: J without the contacts' turning term.
Eigen::MatrixXd read_local_jacobian(const std::string& file, Index n) {
  std::ifstream in(file, std::ios::binary);
  std::int64_t dim = 0, rows = 0;
  in.read(reinterpret_cast<char*>(&dim), sizeof dim);
  in.read(reinterpret_cast<char*>(&rows), sizeof rows);
  if (!in || dim != n) throw std::runtime_error(file + ": not a Jacobian of this state's size");
  in.seekg(std::streamoff(2 * sizeof(std::int64_t) +
                          sizeof(double) * std::size_t(dim) * std::size_t(dim + rows)));
  Eigen::MatrixXd J(n, n);
  in.read(reinterpret_cast<char*>(J.data()), std::streamsize(sizeof(double) * std::size_t(n * n)));
  if (!in) throw std::runtime_error(file + ": truncated");
  return J;
}

Eigen::VectorXd flat(const std::vector<Vec2>& v) {
  Eigen::VectorXd x(Index(2 * v.size()));
  for (std::size_t k = 0; k < v.size(); ++k)
    x[Index(2 * k)] = v[k][0], x[Index(2 * k + 1)] = v[k][1];
  return x;
}

// The centres as one vector (x0, y0, x1, ...), the Jacobian's ordering.
Eigen::VectorXd centres(const mrf::bem::Problem& p) {
  Eigen::VectorXd x(Index(2 * p.particles.size()));
  for (std::size_t k = 0; k < p.particles.size(); ++k)
    x[Index(2 * k)] = p.particles[k].x, x[Index(2 * k + 1)] = p.particles[k].y;
  return x;
}

// rms and largest particle norm of a displacement field, and how many particles exceed `cap`.
nlohmann::json particle_norms(const Eigen::VectorXd& d, double cap) {
  double s = 0, m = 0;
  long over = 0;
  const Index M = d.size() / 2;
  for (Index k = 0; k < M; ++k) {
    const double e = std::hypot(d[2 * k], d[2 * k + 1]);
    s += e * e, m = std::max(m, e), over += e > cap;
  }
  return {{"rms", std::sqrt(s / double(M))}, {"max", m}, {"over_cap", over}};
}

}  // namespace

int main(int argc, char** argv) {
  mrf::engine::keep_freed_memory();  // engine/memory.hpp
  CLI::App app{"mrfluid: Rosenbrock-W (ROS2) steps against a reference state"};
  std::string checkpoint, jacobian, reference, end_positions, exact_save, exact_load;
  double accuracy = 1e-4, cap = 0.009, contact_tolerance = 0, krylov = 0;
  std::vector<int> substeps{1};
  int threads = 1;
  bool explicit_only = false, stable_part = false, check = false, exact = false;
  app.add_option("--checkpoint", checkpoint, "the state the steps start from")->required();
  app.add_option("--jacobian", jacobian, "jacobian_probe --dump of that state")->required();
  app.add_option("--reference", reference, "a state at the steps' end (its t sets h)")->required();
  app.add_option("--substeps", substeps, "steps to reach it, e.g. 1,2,4")->delimiter(',');
  app.add_option("--accuracy", accuracy, "force accuracy of every solve");
  app.add_option("--cap", cap, "a particle's error counted as over this, R");
  app.add_option("--threads", threads, "worker threads");
  app.add_flag("--explicit", explicit_only, "A = 0: Heun's step with the same contacts");
  app.add_flag("--stable-part", stable_part,
               "A without the positive part of its symmetric part (growing modes explicit)");
  app.add_option("--krylov", krylov,
                 "solve the stages by GMRES to this relative residual, with products from "
                 "solves and the W matrix as preconditioner (0: the W matrix alone)");
  app.add_flag("--exact", exact,
               "A from one solve per null-space direction at the first step, kept after");
  app.add_option("--exact-save", exact_save, "write --exact's J_f Z and Z here");
  app.add_option("--exact-load", exact_load,
                 "take --exact's J_f Z and Z from here (an earlier state's: a stale true J)");
  app.add_flag("--check", check, "finite-difference checks of A's extreme modes (first step)");
  app.add_option("--end-positions", end_positions,
                 "write where the steps end (x,y in R per line; the last --substeps' run)");
  app.add_option("--contact-tolerance", contact_tolerance,
                 "the dynamics.tolerance whose contact margin the steps take (that of the "
                 "reference run; default the state's)");
  CLI11_PARSE(app, argc, argv);

  const auto start = mrf::perf::read_probe_state(checkpoint, {}, 0.04, 0.003);
  const auto ref = mrf::perf::read_probe_state(reference, {}, 0.04, 0.003);
  const std::size_t M = start.problem.particles.size();
  if (ref.problem.particles.size() != M)
    throw std::invalid_argument(reference + ": another number of particles");
  const Index n = Index(2 * M);
  const double gamma = 1 + 1 / std::sqrt(2.0);
  const double T = ref.checkpoint.t - start.checkpoint.t;
  const double contact = mrf::dynamics::contact_gap(
      start.gap_min, contact_tolerance > 0 ? contact_tolerance : start.tolerance);
  const Eigen::MatrixXd J =
      explicit_only ? Eigen::MatrixXd::Zero(n, n) : read_local_jacobian(jacobian, n);
  const Eigen::VectorXd x_ref = centres(ref.problem);

  mrf::bem::SolverOptions so{.accuracy = accuracy, .cross_checks = false, .threads = threads};
  so.scheduler = std::make_shared<mrf::engine::Scheduler>(threads);
  nlohmann::json runs = nlohmann::json::array();
  for (int steps : substeps) {
    const auto t0 = std::chrono::steady_clock::now();
    const double h = T / steps;
    mrf::bem::Problem q = start.problem;
    mrf::dynamics::Contacts contacts;
    mrf::perf::ProbeVelocity f{so, start.repulsion, &contacts};
    nlohmann::json per_step = nlohmann::json::array();
    bool admissible = true;
    Eigen::MatrixXd JfZ, Z_exact;  // --exact
    for (int s = 0; s < steps && admissible; ++s) {
      mrf::bem::DensityField field;
      f.warm = nullptr;
      const std::vector<Vec2> u0 = f(q, false, &field);
      f.warm = &field;
      contacts = mrf::dynamics::step_contacts(q, start.gap_min, contact, h, u0);
      std::vector<Vec2> v0 = u0;
      mrf::dynamics::project_velocities(q, contacts, v0);
      const Eigen::VectorXd f0 = flat(v0), df = f0 - flat(u0);

      // The rows the projection holds tight (at their allowed approach), and their
      // multipliers: f0 = u0 + C_A lambda.
      const Eigen::MatrixXd Ct = mrf::perf::contact_normals(q, contacts);
      const std::size_t rows = contacts.pairs.size() + contacts.walls.size();
      std::vector<Index> tight;
      const double scale = 1e-6 * std::max(f0.cwiseAbs().maxCoeff(), df.cwiseAbs().maxCoeff());
      for (std::size_t r = 0; r < rows; ++r) {
        const double allow = r < contacts.pairs.size()
                                 ? contacts.pair_allow[r]
                                 : contacts.wall_allow[r - contacts.pairs.size()];
        if (Ct.col(Index(r)).dot(f0) + allow <= scale) tight.push_back(Index(r));
      }
      Eigen::MatrixXd CA(n, Index(std::max<std::size_t>(tight.size(), 1)));
      CA.setZero();
      for (std::size_t i = 0; i < tight.size(); ++i) CA.col(Index(i)) = Ct.col(tight[i]);
      Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(CA);
      const Index rank = tight.empty() ? 0 : qr.rank();
      const Eigen::MatrixXd Q = qr.householderQ();
      const Eigen::MatrixXd Z = Q.rightCols(n - rank);
      Eigen::VectorXd lambda = Eigen::VectorXd::Zero(Index(std::max<std::size_t>(rows, 1)));
      if (!tight.empty()) {
        const Eigen::VectorXd l = qr.solve(df);
        for (std::size_t i = 0; i < tight.size(); ++i) lambda[tight[i]] = l[Index(i)];
      }
      Eigen::MatrixXd Jt = J;
      if (!explicit_only) mrf::perf::add_contact_turning(q, contacts, lambda, Jt);
      const Eigen::VectorXd x0 = centres(q);
      auto moved = [&](const Eigen::VectorXd& x) {
        mrf::bem::Problem r = q;
        for (std::size_t k = 0; k < M; ++k)
          r.particles[k].x = x[Index(2 * k)], r.particles[k].y = x[Index(2 * k + 1)];
        return r;
      };
      Eigen::MatrixXd A = Z.transpose() * Jt * Z;
      // --exact: the projected velocity's own Jacobian along Z's columns, J_f Z, from
      // finite differences, one solve each (the turning of the normals included): what a
      // matrix-free (Rosenbrock-Krylov) step would see, to tell the local J's share of the
      // error from the method's. Taken at the first step and kept, as a W-method would:
      // a later step's null space Z' sees Z'^T (J_f Z)(Z^T Z'), its part outside Z's span
      // explicit.
      if (exact) {
        if (s == 0 && !exact_load.empty()) {
          std::ifstream in(exact_load, std::ios::binary);
          std::int64_t cols = 0;
          in.read(reinterpret_cast<char*>(&cols), sizeof cols);
          JfZ.resize(n, Index(cols)), Z_exact.resize(n, Index(cols));
          in.read(reinterpret_cast<char*>(JfZ.data()),
                  std::streamsize(sizeof(double) * JfZ.size()));
          in.read(reinterpret_cast<char*>(Z_exact.data()),
                  std::streamsize(sizeof(double) * Z_exact.size()));
          if (!in) throw std::runtime_error(exact_load + ": not a --exact-save of this size");
        } else if (s == 0) {
          JfZ.resize(n, Z.cols());
          for (Index i = 0; i < Z.cols(); ++i) {
            const double delta = 0.003 / Z.col(i).cwiseAbs().maxCoeff();
            JfZ.col(i) = (flat(f(moved(x0 + delta * Z.col(i)), true)) - f0) / delta;
          }
          Z_exact = Z;
          if (!exact_save.empty()) {
            std::ofstream out(exact_save, std::ios::binary);
            const std::int64_t cols = Z.cols();
            out.write(reinterpret_cast<const char*>(&cols), sizeof cols);
            out.write(reinterpret_cast<const char*>(JfZ.data()),
                      std::streamsize(sizeof(double) * JfZ.size()));
            out.write(reinterpret_cast<const char*>(Z.data()),
                      std::streamsize(sizeof(double) * Z.size()));
          }
        }
        A = Z.transpose() * JfZ * (Z_exact.transpose() * Z);
      }
      // The growing modes (attraction of pairs closing in) put a pole of (I - g h A)^-1 at
      // h lambda = 1/g; a W-method may take any matrix, so --stable-part drops the positive
      // part of A's symmetric part and treats those modes explicitly.
      const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(0.5 * (A + A.transpose()));
      const Eigen::VectorXd& mu = eig.eigenvalues();
      long growing = 0;
      for (Index i = 0; i < mu.size(); ++i) growing += mu[i] > 0;
      // --check: the extreme modes' Rayleigh quotients, the local J's and the turning
      // term's share, against a finite difference of the projected velocity (one solve
      // each), and how many particles carry them.
      nlohmann::json checks = nlohmann::json::array();
      if (check && s == 0 && mu.size())
        for (Index i : {Index(0), mu.size() - 1}) {
          const Eigen::VectorXd e = Z * eig.eigenvectors().col(i);
          const double delta = 0.003 / e.cwiseAbs().maxCoeff();
          const Eigen::VectorXd fd = (flat(f(moved(x0 + delta * e), true)) - f0) / delta;
          double s2 = 0, s4 = 0;
          for (std::size_t k = 0; k < M; ++k) {
            const double m2 =
                e[Index(2 * k)] * e[Index(2 * k)] + e[Index(2 * k + 1)] * e[Index(2 * k + 1)];
            s2 += m2, s4 += m2 * m2;
          }
          checks.push_back({{"eigenvalue", mu[i]},
                            {"local_J", e.dot(J * e)},
                            {"turning", e.dot((Jt - J) * e)},
                            {"finite_difference", e.dot(fd)},
                            {"participation", s2 * s2 / s4}});
        }
      if (stable_part)
        A -= eig.eigenvectors() * mu.cwiseMax(0).asDiagonal() * eig.eigenvectors().transpose();
      const Eigen::PartialPivLU<Eigen::MatrixXd> lu(Eigen::MatrixXd::Identity(A.rows(), A.cols()) -
                                                    gamma * h * A);
      // --krylov TOL: the stages' systems (I - g h A_f) y = b with A_f the projected
      // velocity's own Jacobian in Z, by right-preconditioned GMRES whose products are
      // finite differences (one solve each), preconditioned by the W matrix above: a
      // Rosenbrock-Krylov step. Restarted never; at most 40 products a stage.
      std::vector<int> krylov_iterations;
      std::vector<double> krylov_residuals;
      auto krylov_solve = [&](const Eigen::VectorXd& b) -> Eigen::VectorXd {
        const double beta = b.norm();
        if (beta == 0) return b;
        const int kmax = 40;
        std::vector<Eigen::VectorXd> V{b / beta};
        Eigen::MatrixXd H = Eigen::MatrixXd::Zero(kmax + 1, kmax);
        Eigen::VectorXd c;
        double residual = 1;
        int j = 0;
        for (; j < kmax; ++j) {
          const Eigen::VectorXd p = lu.solve(V[std::size_t(j)]), d = Z * p;
          const double delta = 0.003 / d.cwiseAbs().maxCoeff();
          Eigen::VectorXd w =
              p - gamma * h * (Z.transpose() * (flat(f(moved(x0 + delta * d), true)) - f0) / delta);
          for (int i = 0; i <= j; ++i) {
            H(i, j) = V[std::size_t(i)].dot(w);
            w -= H(i, j) * V[std::size_t(i)];
          }
          H(j + 1, j) = w.norm();
          Eigen::VectorXd e1 = Eigen::VectorXd::Zero(j + 2);
          e1[0] = beta;
          const Eigen::MatrixXd Hj = H.topLeftCorner(j + 2, j + 1);
          c = Hj.colPivHouseholderQr().solve(e1);
          residual = (e1 - Hj * c).norm() / beta;
          if (residual < krylov || H(j + 1, j) == 0) break;
          V.push_back(w / H(j + 1, j));
        }
        krylov_iterations.push_back(std::min(j + 1, kmax));
        krylov_residuals.push_back(residual);
        Eigen::VectorXd u = Eigen::VectorXd::Zero(b.size());
        for (Index i = 0; i < c.size(); ++i) u += c[i] * V[std::size_t(i)];
        return lu.solve(u);
      };
      auto apply = [&](const Eigen::VectorXd& r) -> Eigen::VectorXd {
        const Eigen::VectorXd zr = Z.transpose() * r;
        return r + Z * ((krylov > 0 ? krylov_solve(zr) : Eigen::VectorXd(lu.solve(zr))) - zr);
      };

      const Eigen::VectorXd k1 = apply(f0);
      Eigen::VectorXd g;
      try {
        g = flat(f(moved(x0 + h * k1), true));
      } catch (const std::invalid_argument& e) {
        per_step.push_back({{"inadmissible", e.what()}});
        admissible = false;
        break;
      }
      const Eigen::VectorXd k2 = apply(g - 2 * k1);
      const Eigen::VectorXd x1 = x0 + 1.5 * h * k1 + 0.5 * h * k2;
      q = moved(x1);
      const double push = mrf::dynamics::project_positions(q, start.gap_min);
      per_step.push_back({{"contacts", rows},
                          {"tight", tight.size()},
                          {"rank", rank},
                          {"most_negative", mu.size() ? mu[0] : 0.0},
                          {"most_positive", mu.size() ? mu[mu.size() - 1] : 0.0},
                          {"growing", growing},
                          {"checks", checks},
                          {"krylov_iterations", krylov_iterations},
                          {"krylov_residuals", krylov_residuals},
                          {"estimate", particle_norms(0.5 * h * (k1 + k2), cap)},
                          {"position_projection", push},
                          {"min_gap", mrf::dynamics::min_gap(q)}});
    }
    nlohmann::json run{{"steps", steps}, {"h", h}, {"solves", f.solves}, {"per_step", per_step}};
    if (admissible) {
      const Eigen::VectorXd x = centres(q);
      run["error"] = particle_norms(x - x_ref, cap);
      if (!end_positions.empty()) {
        std::ofstream out(end_positions);
        out.precision(17);
        for (std::size_t k = 0; k < M; ++k)
          out << x[Index(2 * k)] << ',' << x[Index(2 * k + 1)] << '\n';
      }
    }
    run["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    runs.push_back(run);
    std::cerr << run.dump() << '\n';
  }
  // The reference's own displacement over T, for scale.
  std::cout << nlohmann::json{{"t0", start.checkpoint.t},
                              {"T", T},
                              {"explicit", explicit_only},
                              {"stable_part", stable_part},
                              {"reference_displacement",
                               particle_norms(x_ref - centres(start.problem), cap)},
                              {"runs", runs}}
                   .dump(1)
            << '\n';
}

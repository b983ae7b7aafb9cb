// Would Krylov recycling (GCRO-DR; Parks, de Sturler et al. 2006) speed up the time
// stepper's solves? A warm-started solve converges at about 0.7 an iteration, the slow end
// of the spectrum (perf/RESULTS.md). If that end were a few dozen modes that persist from
// one configuration to the next, the harmonic Ritz vectors of one solve's Krylov space
// would deflate them from the next solve. This probe solves the configuration P0 with a
// full Arnoldi process, takes the k harmonic Ritz vectors of smallest modulus, and solves
// the next configuration P1 (warm-started from P0's solution) by plain GMRES and by GCRO
// with those vectors, C = A1 U computed exactly (k more products): the ideal case, before
// any cheaper approximation of C.
// Both configurations get the same nodes (a fixed count per particle) and, in the box, must
// keep the same wall panels, so that a density of one is a density of the other.
//
//   build/bin/recycle_probe --from P0.csv --to P1.csv --nodes 72 --recycle 10,20,40
#include <CLI/CLI.hpp>
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <iostream>
#include <mrfluid/bem/gmres.hpp>
#include <mrfluid/bem/solver.hpp>
#include <mrfluid/engine/memory.hpp>
#include <mrfluid/io/positions_file.hpp>

namespace {

using Vector = std::vector<double>;
using Basis = std::vector<Vector>;

// Arnoldi on A from r0 (modified Gram-Schmidt twice, as bem::gmres), after projecting out
// the columns of Q when given: the GMRES (Q empty) or GCRO iteration, up to `limit`
// products, until the least-squares residual falls to tol ||b||. Returns the iterations
// and fills V, Hbar and, for GCRO, B = Q^T A V.
struct Arnoldi {
  Basis V;
  Eigen::MatrixXd H;  // (m + 1) x m
  Eigen::MatrixXd B;  // k x m
  int iterations = 0;
  double residual = 0;  // least-squares estimate, relative to ||b||
  Eigen::VectorXd y;
};

Arnoldi arnoldi(mrf::bem::Solver& A, const Vector& r0, double b_norm, double tol, int limit,
                const Basis& Q) {
  Arnoldi a;
  const std::size_t n = r0.size();
  const double beta = mrf::bem::norm(r0);
  a.V.push_back(r0);
  for (double& v : a.V[0]) v /= beta;
  a.H = Eigen::MatrixXd::Zero(limit + 1, limit);
  a.B = Eigen::MatrixXd::Zero(Eigen::Index(Q.size()), limit);
  Vector w(n), h(std::size_t(limit) + 1);
  for (int j = 0; j < limit; ++j) {
    A.apply(a.V[std::size_t(j)], w);
    for (std::size_t q = 0; q < Q.size(); ++q) {  // w -= Q (Q^T w), twice
      for (int pass = 0; pass < 2; ++pass) {
        const double c = mrf::bem::dot(Q[q], w);
        for (std::size_t t = 0; t < n; ++t) w[t] -= c * Q[q][t];
        a.B(Eigen::Index(q), j) += c;
      }
    }
    std::fill(h.begin(), h.end(), 0.0);
    const double norm = mrf::bem::orthogonalise(a.V, j, w, h);
    for (int i = 0; i <= j; ++i) a.H(i, j) = h[std::size_t(i)];
    a.H(j + 1, j) = norm;
    a.V.push_back(w);
    for (double& v : a.V.back()) v /= norm;
    a.iterations = j + 1;
    const Eigen::MatrixXd Hj = a.H.topLeftCorner(j + 2, j + 1);
    Eigen::VectorXd e = Eigen::VectorXd::Zero(j + 2);
    e[0] = beta;
    a.y = Hj.colPivHouseholderQr().solve(e);
    a.residual = (e - Hj * a.y).norm() / b_norm;
    if (a.residual <= tol) break;
  }
  a.H.conservativeResize(a.iterations + 1, a.iterations);
  a.B.conservativeResize(Eigen::Index(Q.size()), a.iterations);
  return a;
}

// x += V y (the first y.size() columns).
void add_basis(const Basis& V, const Eigen::VectorXd& y, Vector& x) {
  for (Eigen::Index i = 0; i < y.size(); ++i)
    for (std::size_t t = 0; t < x.size(); ++t) x[t] += y[i] * V[std::size_t(i)][t];
}

double true_residual(mrf::bem::Solver& A, const Vector& b, const Vector& x) {
  Vector r(b.size());
  A.apply(x, r);
  for (std::size_t t = 0; t < r.size(); ++t) r[t] = b[t] - r[t];
  return mrf::bem::norm(r) / mrf::bem::norm(b);
}

}  // namespace

int main(int argc, char** argv) {
  mrf::engine::keep_freed_memory();  // engine/memory.hpp
  CLI::App app{"mrfluid: does Krylov recycling between consecutive solves pay?"};
  std::string from, to;
  double accuracy = 1e-3, fraction = 1;
  int nodes = 72, threads = 1, limit = 200;
  bool free_space = false;
  std::vector<int> recycle{10, 20, 40};
  app.add_option("--from", from, "P0: centres (x,y in R per line), the seed's box")->required();
  app.add_option("--to", to, "P1: the same particles a little later")->required();
  app.add_option("--fraction", fraction, "P1 taken as P0 + fraction (P1 - P0)");
  app.add_option("--nodes", nodes, "nodes per particle, the same on all");
  app.add_option("--accuracy", accuracy, "FMM accuracy; GMRES to accuracy / sqrt(M)");
  app.add_option("--recycle", recycle, "harmonic Ritz vectors kept")->delimiter(',');
  app.add_option("--limit", limit, "most iterations of a solve");
  app.add_option("--threads", threads, "worker threads");
  app.add_flag("--free-space", free_space, "no walls");
  CLI11_PARSE(app, argc, argv);

  auto problem = [&](const std::vector<std::array<double, 2>>& c) {
    mrf::bem::Problem p{.domain = free_space ? mrf::bem::Domain::free_space : mrf::bem::Domain::box,
                        .Lx = 158,
                        .Ly = 200.0 / 3,
                        .H0 = 1};
    for (const auto& q : c)
      p.particles.push_back({.x = q[0], .y = q[1], .radius = 1, .mu_r = 2000});
    return p;
  };
  const auto c0 = mrf::io::read_positions(from);
  auto c1 = mrf::io::read_positions(to);
  for (std::size_t k = 0; k < c1.size(); ++k)
    for (int d = 0; d < 2; ++d) c1[k][d] = c0[k][d] + fraction * (c1[k][d] - c0[k][d]);
  mrf::bem::SolverOptions so{
      .nodes_per_particle = nodes, .accuracy = accuracy, .cross_checks = false, .threads = threads};
  so.scheduler = std::make_shared<mrf::engine::Scheduler>(threads);
  mrf::bem::Solver A0(problem(c0), so), A1(problem(c1), so);
  const Vector b0 = A0.right_hand_side(), b1 = A1.right_hand_side();
  if (b0.size() != b1.size())
    throw std::invalid_argument(
        "P0 and P1 have different unknowns (the walls' panels): try "
        "--free-space or a smaller --fraction");
  const std::size_t n = b0.size();
  const double tol = mrf::bem::gmres_tolerance(so, c0.size());
  std::cout << "unknowns " << n << ", tolerance " << tol << "\n";

  // P0 from zero, keeping its Krylov space.
  const Arnoldi a0 = arnoldi(A0, b0, mrf::bem::norm(b0), tol, limit, {});
  Vector x0(n, 0.0);
  add_basis(a0.V, a0.y, x0);
  std::cout << "P0 from zero: " << a0.iterations << " iterations, residual "
            << true_residual(A0, b0, x0) << "\n";

  // P1 from x0, plain.
  Vector r(n);
  A1.apply(x0, r);
  for (std::size_t t = 0; t < n; ++t) r[t] = b1[t] - r[t];
  const double b1_norm = mrf::bem::norm(b1);
  std::cout << "P1 warm start residual " << mrf::bem::norm(r) / b1_norm << "\n";
  const Arnoldi plain = arnoldi(A1, r, b1_norm, tol, limit, {});
  std::cout << "P1 plain GMRES: " << plain.iterations << " iterations\n";

  // Harmonic Ritz vectors of A0 from its Arnoldi relation (Morgan 2002): the eigenvectors
  // g of H + h^2 H^-T e_m e_m^T, smallest |theta| first.
  const int m = a0.iterations;
  const Eigen::MatrixXd Hm = a0.H.topLeftCorner(m, m);
  Eigen::VectorXd em = Eigen::VectorXd::Zero(m);
  em[m - 1] = 1;
  const double hm = a0.H(m, m - 1);
  const Eigen::VectorXd f = Hm.transpose().colPivHouseholderQr().solve(em);
  const Eigen::MatrixXd G0 = Hm + hm * hm * f * em.transpose();
  Eigen::EigenSolver<Eigen::MatrixXd> es(G0);
  std::vector<int> order(static_cast<std::size_t>(m));
  for (int i = 0; i < m; ++i) order[std::size_t(i)] = i;
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    return std::abs(es.eigenvalues()[a]) < std::abs(es.eigenvalues()[b]);
  });
  std::cout << "smallest harmonic Ritz values:";
  for (int i = 0; i < std::min(m, 8); ++i)
    std::cout << " " << es.eigenvalues()[order[std::size_t(i)]];
  std::cout << "\n";

  const Eigen::MatrixXcd vectors = es.eigenvectors();  // computed: keep it, not a view
  for (int k : recycle) {
    if (k >= m) continue;
    // A real basis of the k vectors (a complex pair gives its real and imaginary parts).
    Eigen::MatrixXd Gk(m, k);
    for (int i = 0; i < k; ++i) {
      const Eigen::VectorXcd v = vectors.col(order[std::size_t(i)]);
      Gk.col(i) = (i % 2 == 0 || v.imag().norm() == 0) ? Eigen::VectorXd(v.real())
                                                       : Eigen::VectorXd(v.imag());
    }
    const auto kk = static_cast<std::size_t>(k);
    Basis U(kk, Vector(n, 0.0)), C(kk, Vector(n));
    for (int i = 0; i < k; ++i) add_basis(a0.V, Gk.col(i), U[std::size_t(i)]);
    // C = A1 U exactly (k products), then QR: C = Q R, U <- U R^-1.
    for (int i = 0; i < k; ++i) A1.apply(U[std::size_t(i)], C[std::size_t(i)]);
    Eigen::MatrixXd R = Eigen::MatrixXd::Zero(k, k);
    for (int i = 0; i < k; ++i) {
      auto& c = C[std::size_t(i)];
      for (int pass = 0; pass < 2; ++pass)
        for (int j = 0; j < i; ++j) {
          const double d = mrf::bem::dot(C[std::size_t(j)], c);
          for (std::size_t t = 0; t < n; ++t) c[t] -= d * C[std::size_t(j)][t];
          R(j, i) += d;
        }
      R(i, i) = mrf::bem::norm(c);
      for (double& v : c) v /= R(i, i);
    }
    const Eigen::MatrixXd Rinv =
        R.triangularView<Eigen::Upper>().solve(Eigen::MatrixXd::Identity(k, k));
    Basis Up(kk, Vector(n, 0.0));
    for (int i = 0; i < k; ++i) add_basis(U, Rinv.col(i), Up[std::size_t(i)]);
    // GCRO: x = x0 + U' Q^T r0 + (V - U' B) y, the residual (I - Q Q^T) r0 - V_{m+1} H y.
    Vector x = x0, r1 = r;
    Eigen::VectorXd qr(k);
    for (int i = 0; i < k; ++i) qr[i] = mrf::bem::dot(C[std::size_t(i)], r1);
    add_basis(Up, qr, x);
    for (int i = 0; i < k; ++i)
      for (std::size_t t = 0; t < n; ++t) r1[t] -= qr[i] * C[std::size_t(i)][t];
    const double start = mrf::bem::norm(r1) / b1_norm;
    const Arnoldi g = arnoldi(A1, r1, b1_norm, tol, limit, C);
    add_basis(g.V, g.y, x);
    add_basis(Up, -(g.B * g.y), x);
    std::cout << "P1 GCRO, k = " << k << ": residual after deflating r0 " << start << ", "
              << g.iterations << " iterations (+" << k << " products for A1 U), true residual "
              << true_residual(A1, b1, x) << "\n";
  }
}

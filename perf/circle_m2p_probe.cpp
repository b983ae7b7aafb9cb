// Would the particles' near field be cheaper from each circle's exact multipole series?
//
// A circle whose density is the trigonometric interpolant of its n nodal values has a
// single layer that is exactly a multipole expansion of order n/2 outside it
// (bem/layer_weights.hpp). Today a product sums every other circle's nodes as point
// sources (the FMM's P2P) and then corrects the near ones with stored weights (the near
// matrix). Evaluating the series instead (an "M2P" per target and circle) gives the
// same exact integral with neither. This probe, on a saved state, times one product of
// the solver and today's particle P2P on the plan's own lists, then the series over
// pairs of circles: those closer than a cut-off, and the near pairs of a tree over the
// centres, each pair's series cut where the distance allows (order_for at the pair's
// worst ratio R / (d - R), at most n/2). It checks the series against the closed-form
// circle weights on a few pairs. perf/RESULTS.md has what it measured.
//
//   circle_m2p_probe --positions S1.csv --threads 1
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <complex>
#include <cstdio>
#include <map>
#include <mrfluid/bem/layer_weights.hpp>
#include <mrfluid/bem/solver.hpp>
#include <mrfluid/engine/fmm_evaluator.hpp>
#include <mrfluid/fmm/detail/clones.hpp>
#include <mrfluid/fmm/expansions.hpp>
#include <mrfluid/fmm/interaction_lists.hpp>
#include <mrfluid/fmm/p2p.hpp>
#include <mrfluid/fmm/parameters.hpp>
#include <mrfluid/fmm/tree.hpp>
#include <mrfluid/io/positions_file.hpp>
#include <numbers>
#include <vector>

namespace {

using complex = std::complex<double>;
using clock_type = std::chrono::steady_clock;
typedef double v8 __attribute__((vector_size(64)));

double seconds_since(clock_type::time_point t0) {
  return std::chrono::duration<double>(clock_type::now() - t0).count();
}

template <class F>
double median_seconds(int repeat, F&& f) {
  std::vector<double> t;
  for (int r = 0; r < repeat; ++r) {
    const auto t0 = clock_type::now();
    f();
    t.push_back(seconds_since(t0));
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

// F'(z) = sum_{k=0}^{K} c_k / (z - c)^{k+1} of a circle's single layer (gradient
// conj(F')), c_k = R^{k+1} e^{i k theta0} D_k / n, D_k = sum_j u_j e^{2 pi i j k / n},
// the Nyquist term halved: the exact integral of the interpolant, order n/2.
struct Series {
  complex centre;
  int n = 0;
  std::vector<double> re, im;  // c_0 .. c_{n/2}
};

Series circle_series_exact(complex centre, double R, double theta0, std::span<const double> u) {
  Series s{centre, int(u.size()), {}, {}};
  const int n = s.n, K = n / 2;
  s.re.resize(K + 1), s.im.resize(K + 1);
  for (int k = 0; k <= K; ++k) {
    complex d = 0;
    for (int j = 0; j < n; ++j) d += u[j] * std::polar(1.0, 2 * std::numbers::pi * j * k / n);
    complex c = std::pow(R, k + 1) * std::polar(1.0, k * theta0) * d / double(n);
    if (k == K && n % 2 == 0) c *= 0.5;
    s.re[k] = c.real(), s.im[k] = c.imag();
  }
  return s;
}

// F' at m <= 8 G targets from terms 0..K of the series, by Horner in w = 1 / (z - c):
// G independent chains, so that the multiply-adds do not wait on each other.
template <int G>
MRF_KERNEL_CLONES void m2p_groups(const Series& s, int K, const double* tx, const double* ty, int m,
                                  double* fr, double* fi) {
  v8 wr[G], wi[G], ar[G], ai[G];
  for (int g = 0; g < G; ++g) {
    v8 x, y;
    for (int l = 0; l < 8; ++l) {
      const int i = std::min(8 * g + l, m - 1);
      x[l] = tx[i], y[l] = ty[i];
    }
    const v8 ex = x - s.centre.real(), ey = y - s.centre.imag();
    const v8 inv = 1.0 / (ex * ex + ey * ey);
    wr[g] = ex * inv, wi[g] = -ey * inv;
    ar[g] = wr[g] * 0 + s.re[K], ai[g] = wr[g] * 0 + s.im[K];
  }
  for (int k = K - 1; k >= 0; --k)
    for (int g = 0; g < G; ++g) {
      const v8 tr = ar[g] * wr[g] - ai[g] * wi[g] + s.re[k];
      ai[g] = ar[g] * wi[g] + ai[g] * wr[g] + s.im[k];
      ar[g] = tr;
    }
  for (int g = 0; g < G; ++g) {
    const v8 gr = ar[g] * wr[g] - ai[g] * wi[g], gi = ar[g] * wi[g] + ai[g] * wr[g];
    for (int l = 0; l < 8 && 8 * g + l < m; ++l) fr[8 * g + l] += gr[l], fi[8 * g + l] += gi[l];
  }
}

void m2p_gradient(const Series& s, int K, const double* tx, const double* ty, int m, double* fr,
                  double* fi) {
  for (int b = 0; b < m; b += 32) {
    const int c = std::min(32, m - b);
    switch ((c + 7) / 8) {
      case 1:
        m2p_groups<1>(s, K, tx + b, ty + b, c, fr + b, fi + b);
        break;
      case 2:
        m2p_groups<2>(s, K, tx + b, ty + b, c, fr + b, fi + b);
        break;
      case 3:
        m2p_groups<3>(s, K, tx + b, ty + b, c, fr + b, fi + b);
        break;
      default:
        m2p_groups<4>(s, K, tx + b, ty + b, c, fr + b, fi + b);
        break;
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"circle series (M2P) against point sums plus near corrections"};
  std::string positions;
  int threads = 1, repeat = 9;
  double accuracy = 1e-3;
  std::vector<double> cuts = {3, 4, 5, 6};
  app.add_option("--positions", positions, "centres in R (x,y per line)")->required();
  app.add_option("--threads", threads, "worker threads of the solver");
  app.add_option("--repeat", repeat, "timings (median)");
  app.add_option("--accuracy", accuracy, "solver accuracy");
  app.add_option("--cuts", cuts, "centre distances (R) below which a pair is near");
  double eps_series = 0;
  app.add_option("--eps", eps_series,
                 "accuracy the series are truncated to (0: the solver's FMM accuracy; a relaxed "
                 "GMRES product asks for less)");
  CLI11_PARSE(app, argc, argv);

  mrf::bem::Problem problem{.domain = mrf::bem::Domain::box, .Lx = 158.0, .Ly = 66.67, .H0 = 1};
  for (const auto& c : mrf::io::read_positions(positions))
    problem.particles.push_back({.x = c[0], .y = c[1], .radius = 1, .mu_r = 2000});
  const std::size_t M = problem.particles.size();
  mrf::bem::Solver solver(problem, {.accuracy = accuracy, .threads = threads});
  const auto res = solver.solve();
  const auto u = solver.densities();
  const auto nodes = solver.nodes();
  std::printf("particles %zu, unknowns %zu, GMRES %d, mu_eff %.10f\n", M, u.size(),
              res.gmres_iterations, res.mu_eff.value_or(0));

  // One full product.
  std::vector<double> y(u.size());
  const auto plan = solver.fmm_plan();
  const double t_product = median_seconds(repeat, [&] { solver.apply(u, y); });
  std::printf("product (full accuracy): %.3f ms\n", 1e3 * t_product);

  // Each circle's exact series.
  std::vector<Series> series(M);
  const double t_series = median_seconds(3, [&] {
    for (std::size_t k = 0; k < M; ++k) {
      const std::size_t b = solver.particle_begin(k), e = solver.particle_end(k);
      const complex c(problem.particles[k].x, problem.particles[k].y);
      const complex z0(nodes[b][0], nodes[b][1]);
      series[k] = circle_series_exact(c, 1.0, std::arg(z0 - c), u.subspan(b, e - b));
    }
  });
  std::printf("series (naive DFT, O(n^2)): %.3f ms\n", 1e3 * t_series);

  // Check: the series against circle_weights' exact gradient on a few pairs.
  double worst = 0;
  for (std::size_t a = 0; a < M; a += 97) {
    std::size_t best = a == 0 ? 1 : 0;
    double dbest = 1e300;
    for (std::size_t k = 0; k < M; ++k) {
      const double d = std::hypot(problem.particles[k].x - problem.particles[a].x,
                                  problem.particles[k].y - problem.particles[a].y);
      if (k != a && d < dbest) dbest = d, best = k;
    }
    const std::size_t b = solver.particle_begin(best), n = solver.particle_end(best) - b;
    const complex c(problem.particles[best].x, problem.particles[best].y);
    const complex z0(nodes[b][0], nodes[b][1]);
    std::vector<double> pw(n);
    std::vector<complex> gw(n);
    for (std::size_t t = solver.particle_begin(a); t < solver.particle_end(a); ++t) {
      const complex z(nodes[t][0], nodes[t][1]);
      mrf::bem::circle_weights(c, 1.0, std::arg(z0 - c), int(n), z, -1, pw, gw);
      complex exact = 0;
      for (std::size_t j = 0; j < n; ++j) exact += gw[j] * u[b + j];
      double fr = 0, fi = 0, x = z.real(), yy = z.imag();
      m2p_gradient(series[best], int(n / 2), &x, &yy, 1, &fr, &fi);
      worst = std::max(worst, std::abs(std::conj(complex(fr, fi)) - exact) / std::abs(exact));
    }
  }
  std::printf("series against circle_weights: largest relative difference %.2e\n", worst);

  // The series over every near pair, truncated by distance.
  const double eps_fmm = eps_series > 0 ? eps_series : accuracy / std::sqrt(double(M)) / 10;
  std::printf("series truncated at accuracy %.3g\n", eps_fmm);

  // The series through the library's P2M (the circle's nodes as charges about its
  // centre, order n/2 + 1): what an evaluation would pay per product to form them.
  std::map<int, mrf::fmm::ExpansionTables> tables;
  std::vector<std::vector<complex>> multipole(M);
  {
    const auto ds = solver.weights();
    std::vector<double> q(u.size()), x(u.size()), yy(u.size());
    for (std::size_t i = 0; i < u.size(); ++i)
      q[i] = ds[i] * u[i] / (2 * std::numbers::pi), x[i] = nodes[i][0], yy[i] = nodes[i][1];
    for (std::size_t k = 0; k < M; ++k) {
      const int n = int(solver.particle_end(k) - solver.particle_begin(k));
      tables.try_emplace(n, n / 2 + 1);
      multipole[k].resize(n / 2 + 1);
    }
    const double t = median_seconds(repeat, [&] {
      for (std::size_t k = 0; k < M; ++k) {
        const std::size_t b = solver.particle_begin(k), e = solver.particle_end(k);
        std::fill(multipole[k].begin(), multipole[k].end(), 0.0);
        const mrf::fmm::SourceBlock src{std::span(x).subspan(b, e - b),
                                        std::span(yy).subspan(b, e - b),
                                        std::span(q).subspan(b, e - b),
                                        {},
                                        {}};
        mrf::fmm::p2m(tables.at(int(e - b)), src, problem.particles[k].x, problem.particles[k].y,
                      1.0, multipole[k]);
      }
    });
    std::printf("series by P2M at order n/2 + 1, every circle: %.3f ms (%.2f of the product)\n",
                1e3 * t, t / t_product);
    for (auto& m : multipole) m.back() *= 0.5;  // the interpolant's Nyquist term
  }
  std::vector<double> tx(u.size()), ty(u.size()), fr(u.size()), fi(u.size());
  for (std::size_t i = 0; i < u.size(); ++i) tx[i] = nodes[i][0], ty[i] = nodes[i][1];
  // Circle k's series at particle a's nodes, cut where the distance d allows; the terms.
  using Pairs = std::vector<std::vector<std::pair<std::uint32_t, int>>>;  // (circle, terms)
  auto add_pair = [&](Pairs& near, std::size_t a, std::size_t k, double d, std::size_t& pairs,
                      std::size_t& targets_terms) {
    const int K = std::min(series[k].n / 2, mrf::fmm::order_for(eps_fmm, 1.0 / (d - 1.0)));
    near[a].push_back({std::uint32_t(k), K});
    ++pairs;
    targets_terms += std::size_t(K) * (solver.particle_end(a) - solver.particle_begin(a));
    return std::size_t(K);
  };
  auto time_pairs = [&](const Pairs& near) {
    return median_seconds(repeat, [&] {
      for (std::size_t i = 0; i < M; ++i) {
        const std::size_t b = solver.particle_begin(i), e = solver.particle_end(i);
        for (const auto& [k, K] : near[i])
          m2p_gradient(series[k], K, &tx[b], &ty[b], int(e - b), &fr[b], &fi[b]);
      }
    });
  };
  // The same through the library's kernel (fmm::m2p, gradient only, terms 0..K).
  auto time_pairs_library = [&](const Pairs& near) {
    return median_seconds(repeat, [&] {
      for (std::size_t i = 0; i < M; ++i) {
        const std::size_t b = solver.particle_begin(i), e = solver.particle_end(i);
        for (const auto& [k, K] : near[i])
          mrf::fmm::m2p(tables.at(series[k].n), multipole[k], K + 1, problem.particles[k].x,
                        problem.particles[k].y, 1.0, std::span(tx).subspan(b, e - b),
                        std::span(ty).subspan(b, e - b), {}, std::span(fr).subspan(b, e - b),
                        std::span(fi).subspan(b, e - b));
      }
    });
  };
  for (double cut : cuts) {
    Pairs near(M);
    std::size_t pairs = 0, terms = 0, targets_terms = 0;
    for (std::size_t a = 0; a < M; ++a)
      for (std::size_t k = 0; k < M; ++k) {
        if (k == a) continue;
        const double d = std::hypot(problem.particles[k].x - problem.particles[a].x,
                                    problem.particles[k].y - problem.particles[a].y);
        if (d >= cut) continue;
        terms += add_pair(near, a, k, d, pairs, targets_terms);
      }
    const double t = time_pairs(near);
    std::printf(
        "cut %.1f R: %zu pairs (%.1f a particle), %.1f terms a pair, %.2e target-terms: "
        "%.3f ms (%.2f of the product), %.2f ns a target-term\n",
        cut, pairs, double(pairs) / double(M), double(terms) / double(pairs), double(targets_terms),
        1e3 * t, t / t_product, 1e9 * t / double(targets_terms));
  }
  // Today's particle P2P, as the plan runs it: each leaf's near leaves as runs of the
  // tree's arrays, charges (the single layers, ds u / 2 pi) only, the gradient only.
  {
    const auto& tree = plan->tree();
    const auto& lists = plan->lists();
    const auto ds = solver.weights();
    std::vector<double> q(tree.n_src(), 0.0), gx(tree.n_tgt()), gy(tree.n_tgt());
    const std::size_t np = solver.particle_end(M - 1);
    for (std::size_t t = 0; t < tree.n_src(); ++t) {
      const std::size_t i = tree.src_index[t];
      if (i < np) q[t] = ds[i] * u[i] / (2 * std::numbers::pi);
    }
    std::size_t interactions = 0, particle_leaves = 0;
    std::vector<std::vector<mrf::fmm::SourceRange>> ranges(tree.cells.size());
    for (std::size_t c = 0; c < tree.cells.size(); ++c) {
      const auto& C = tree.cells[c];
      if (!C.is_leaf() || C.n_tgt() == 0) continue;
      ++particle_leaves;
      for (const std::int32_t* sp = lists.p2p.begin(c); sp != lists.p2p.end(c); ++sp) {
        const auto& S = tree.cells[*sp];
        ranges[c].push_back({std::uint32_t(S.src_begin), std::uint32_t(S.src_end)});
        interactions += std::size_t(S.n_src()) * C.n_tgt();
      }
    }
    const mrf::fmm::SourceBlock all{tree.src_x, tree.src_y, q, {}, {}};
    const double t = median_seconds(repeat, [&] {
      for (std::size_t c = 0; c < tree.cells.size(); ++c) {
        const auto& C = tree.cells[c];
        if (ranges[c].empty()) continue;
        const std::size_t b = C.tgt_begin, n = C.n_tgt();
        mrf::fmm::p2p_gradient(all, ranges[c], std::span(tree.target_x()).subspan(b, n),
                               std::span(tree.target_y()).subspan(b, n),
                               std::span(gx).subspan(b, n), std::span(gy).subspan(b, n));
      }
    });
    std::printf(
        "today's P2P (all leaves, charges, gradient): %zu leaves, %.2e interactions, %.3f ms "
        "(%.2f of the product), %.3f ns each; M2L pairs %zu\n",
        particle_leaves, double(interactions), 1e3 * t, t / t_product,
        1e9 * t / double(interactions), lists.m2l.items.size());
  }

  // A tree over the particles' centres instead (a leaf holds whole circles; radii grown
  // by R so that they bound the nodes): its M2L pairs, and its near circle pairs by series.
  std::vector<double> cx(M), cy(M);
  for (std::size_t k = 0; k < M; ++k)
    cx[k] = problem.particles[k].x, cy[k] = problem.particles[k].y;
  for (int leaf : {1, 2, 4, 8}) {
    auto tree = mrf::fmm::build_quadtree({cx, cy}, {}, leaf);
    for (auto& C : tree.cells) C.src_radius += 1.0, C.tgt_radius += 1.0;
    const auto lists = mrf::fmm::build_interaction_lists(tree, 0.5);
    Pairs near(M);
    std::size_t pairs = 0, targets_terms = 0;
    for (std::size_t c = 0; c < tree.cells.size(); ++c) {
      const auto& T = tree.cells[c];
      for (const std::int32_t* sp = lists.p2p.begin(c); sp != lists.p2p.end(c); ++sp) {
        const auto& S = tree.cells[*sp];
        for (std::int32_t i = T.src_begin; i < T.src_end; ++i)
          for (std::int32_t j = S.src_begin; j < S.src_end; ++j) {
            const std::size_t a = tree.src_index[i], k = tree.src_index[j];
            if (a == k) continue;
            const double d = std::hypot(cx[k] - cx[a], cy[k] - cy[a]);
            add_pair(near, a, k, d, pairs, targets_terms);
          }
      }
    }
    const double t = time_pairs(near);
    std::printf(
        "centre tree, leaf %d: %zu cells, M2L pairs %zu, near circle pairs %zu (%.1f a "
        "particle), %.2e target-terms: series %.3f ms (%.2f of the product), by fmm::m2p "
        "%.3f ms\n",
        leaf, tree.cells.size(), lists.m2l.items.size(), pairs, double(pairs) / double(M),
        double(targets_terms), 1e3 * t, t / t_product, 1e3 * time_pairs_library(near));
  }
  return 0;
}

// FMM benchmark: setup and evaluation times, throughput, and measured error against a
// direct sum on 200 random targets. Prints one JSON object (--json) or a short table.
//
//   build/bin/fmm_bench --n 1000000 --eps 1e-6 --threads 2 --dist uniform --repeat 3 --json
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iostream>
#include <mrfluid/engine/fmm_evaluator.hpp>
#include <mrfluid/fmm/p2p.hpp>
#include <nlohmann/json.hpp>
#include <random>

#include "point_sets.hpp"

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"mrfluid FMM benchmark"};
  std::size_t n = 100000;
  double eps = 1e-6;
  int threads = 1, repeat = 3, order = 0, leaf = 0, cells_per_task = 0;
  double theta = 0;
  std::string dist = "uniform", kind = "charge", trace_file, dot_file;
  bool json = false, no_check = false;
  app.add_option("--n", n, "number of points")->check(CLI::PositiveNumber);
  app.add_option("--eps", eps, "requested relative accuracy");
  app.add_option("--threads", threads, "worker threads (0: all cores)");
  app.add_option("--dist", dist, "uniform|circles|clusters|line|elongated");
  app.add_option("--kind", kind, "charge|dipole|both");
  app.add_option("--repeat", repeat, "repetitions (medians are reported)")
      ->check(CLI::PositiveNumber);
  app.add_option("--order", order, "override the expansion order");
  app.add_option("--leaf", leaf, "override the leaf size");
  app.add_option("--theta", theta, "override the acceptance parameter");
  app.add_option("--cells-per-task", cells_per_task, "task granularity");
  app.add_option("--trace", trace_file, "write a Chrome trace of the last evaluation");
  app.add_option("--dot", dot_file, "write the task graph as DOT");
  app.add_flag("--json", json, "print one JSON object");
  app.add_flag("--no-check", no_check, "skip the direct-sum error check (for profiling)");
  CLI11_PARSE(app, argc, argv);

  const auto pts = mrf::testing::make_points(dist, n, 12345);
  n = pts.size();
  std::mt19937_64 rng(777);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  std::vector<double> q;
  std::vector<std::complex<double>> d;
  if (kind == "charge" || kind == "both") {
    q.resize(n);
    for (auto& v : q) v = U(rng);
  }
  if (kind == "dipole" || kind == "both") {
    d.resize(n);
    for (auto& v : d) v = {U(rng), U(rng)};
  }
  if (q.empty() && d.empty()) {
    std::cerr << "fmm_bench: --kind must be charge, dipole or both\n";
    return 2;
  }

  mrf::FmmOptions opt{eps, threads, order, leaf, theta, cells_per_task};
  std::vector<double> setup, evals, t_tree, t_lists, t_graph;
  std::vector<double> u(n);
  std::vector<std::complex<double>> g(n);
  std::vector<mrf::engine::PassTime> passes;
  mrf::fmm::Parameters prm;
  std::size_t cells = 0, tasks = 0, edges = 0;
  double m2l_per_cell = 0, p2p_sources_per_target = 0;
  for (int r = 0; r < repeat; ++r) {
    auto t0 = Clock::now();
    mrf::FmmEvaluator fmm({pts.x, pts.y}, opt);
    setup.push_back(since(t0));
    const auto st = fmm.setup_times();
    t_tree.push_back(st.tree);
    t_lists.push_back(st.lists);
    t_graph.push_back(st.graph);
    const bool last = r + 1 == repeat;
    if (last && !trace_file.empty()) fmm.graph().set_tracing(true);
    // Evaluations on the same plan, as GMRES uses it.
    for (int e = 0; e < (r == 0 ? 1 : 2); ++e) {
      if (last) fmm.graph().clear_trace();
      t0 = Clock::now();
      fmm.evaluate({q, d}, u, g);
      evals.push_back(since(t0));
    }
    if (last) {
      passes = fmm.graph().pass_times();
      prm = fmm.parameters();
      cells = fmm.tree().cells.size();
      // Work per pass: M2L translations per target cell, P2P sources per target point.
      const auto& tr = fmm.tree();
      const auto& li = fmm.lists();
      double pairs = 0;
      std::size_t with_targets = 0;
      for (std::int32_t c = 0; c < static_cast<std::int32_t>(tr.cells.size()); ++c) {
        with_targets += tr.cells[c].n_tgt() > 0;
        for (auto s = li.p2p.begin(c); s != li.p2p.end(c); ++s)
          pairs += static_cast<double>(tr.cells[c].n_tgt()) * tr.cells[*s].n_src();
      }
      m2l_per_cell =
          static_cast<double>(li.m2l.items.size()) / std::max<std::size_t>(1, with_targets);
      p2p_sources_per_target = pairs / static_cast<double>(n);
      tasks = fmm.graph().size();
      edges = fmm.graph().edges();
      if (!trace_file.empty()) std::ofstream(trace_file) << fmm.graph().trace_json();
      if (!dot_file.empty()) std::ofstream(dot_file) << fmm.graph().dot();
    }
  }

  // Error on 200 random targets against the reference direct sum.
  const std::size_t m = no_check ? 1 : std::min<std::size_t>(200, n);
  std::vector<std::size_t> pick(n);
  for (std::size_t i = 0; i < n; ++i) pick[i] = i;
  std::shuffle(pick.begin(), pick.end(), rng);
  pick.resize(m);
  std::vector<double> tx(m), ty(m), ud(m);
  std::vector<std::complex<double>> gd(m);
  for (std::size_t i = 0; i < m; ++i) {
    tx[i] = pts.x[pick[i]];
    ty[i] = pts.y[pick[i]];
  }
  mrf::fmm::direct_sum({pts.x, pts.y}, {q, d}, {tx, ty}, ud, gd);
  double eu = 0, eg = 0, mu = 0, mg = 0;
  for (std::size_t i = 0; i < m; ++i) {
    eu = std::max(eu, std::abs(u[pick[i]] - ud[i]));
    eg = std::max(eg, std::abs(g[pick[i]] - gd[i]));
    mu = std::max(mu, std::abs(ud[i]));
    mg = std::max(mg, std::abs(gd[i]));
  }

  // Direct-sum cost estimate: the vectorised near-field kernel over all sources for a
  // few targets, scaled to n targets (single thread).
  std::vector<double> dx, dy;
  for (const auto& v : d) {
    dx.push_back(v.real());
    dy.push_back(v.imag());
  }
  const std::size_t md =
      std::max<std::size_t>(1, std::min<std::size_t>(n, 2000000 / std::max<std::size_t>(n, 1) + 1));
  std::vector<double> p0(md), gx0(md), gy0(md);
  auto t0 = Clock::now();
  mrf::fmm::p2p({pts.x, pts.y, q, dx, dy}, std::span(tx).first(std::min(md, m)),
                std::span(ty).first(std::min(md, m)), p0, gx0, gy0);
  const double direct_est = since(t0) / std::min(md, m) * static_cast<double>(n);

  const double s_med = median(setup), e_med = median(evals);
  nlohmann::json out = {
      {"n", n},
      {"eps", eps},
      {"threads", threads},
      {"dist", dist},
      {"kind", kind},
      {"order", prm.order},
      {"leaf_size", prm.leaf_size},
      {"theta", prm.theta},
      {"cells", cells},
      {"m2l_per_cell", m2l_per_cell},
      {"p2p_sources_per_target", p2p_sources_per_target},
      {"tasks", tasks},
      {"edges", edges},
      {"setup_seconds", s_med},
      {"setup_tree_seconds", median(t_tree)},
      {"setup_lists_seconds", median(t_lists)},
      {"setup_graph_seconds", median(t_graph)},
      {"eval_seconds", e_med},
      {"points_per_second", n / (s_med + e_med)},
      {"eval_points_per_second", n / e_med},
      {"max_rel_err_potential", mu > 0 ? eu / mu : eu},
      {"max_rel_err_gradient", mg > 0 ? eg / mg : eg},
      {"direct_seconds_estimate", direct_est},
  };
  nlohmann::json pj = nlohmann::json::object();
  for (const auto& p : passes) pj[p.pass] = {{"seconds", p.seconds}, {"tasks", p.tasks}};
  out["pass_seconds"] = pj;
  if (json)
    std::cout << out.dump() << "\n";
  else
    std::cout << out.dump(2) << "\n";
  return 0;
}

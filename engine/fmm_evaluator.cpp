#include <mrfluid/engine/fmm_evaluator.hpp>

#include <oneapi/tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

#include <mrfluid/fmm/expansions.hpp>
#include <mrfluid/fmm/p2p.hpp>

namespace mrf {
namespace {

using fmm::complex;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Default task granularity, chosen by measurement (perf/RESULTS.md).
constexpr int default_cells_per_task = 32;

struct Group {
  int level;
  std::int32_t begin, end;  // cells
  int index_in_level;
};

}  // namespace

struct FmmEvaluator::Plan {
  std::shared_ptr<engine::Scheduler> scheduler;
  fmm::Parameters prm;
  fmm::Quadtree tree;
  fmm::InteractionLists lists;
  std::unique_ptr<fmm::ExpansionTables> tables;
  std::unique_ptr<engine::TaskGraph> graph;
  FmmSetupTimes times;

  std::vector<Group> groups;
  std::vector<std::int32_t> group_of;  // cell -> group

  // Per evaluation, in tree order.
  std::vector<double> charge, dipole_x, dipole_y;
  bool has_charge = false, has_dipole = false;
  std::vector<complex> multipole, local;  // cells x order
  std::vector<double> pot, gx, gy;        // targets
  std::span<double> out_pot;
  std::span<complex> out_grad;

  std::span<complex> mp(std::int32_t c) {
    return {multipole.data() + static_cast<std::size_t>(c) * prm.order,
            static_cast<std::size_t>(prm.order)};
  }
  std::span<complex> lc(std::int32_t c) {
    return {local.data() + static_cast<std::size_t>(c) * prm.order,
            static_cast<std::size_t>(prm.order)};
  }
  static complex centre(const fmm::Cell& c) { return {c.cx, c.cy}; }

  fmm::SourceBlock sources(const fmm::Cell& c) const {
    const auto b = static_cast<std::size_t>(c.src_begin);
    const auto n = static_cast<std::size_t>(c.n_src());
    fmm::SourceBlock s{std::span(tree.src_x).subspan(b, n), std::span(tree.src_y).subspan(b, n),
                       {}, {}, {}};
    if (has_charge) s.charge = std::span(charge).subspan(b, n);
    if (has_dipole) {
      s.dipole_x = std::span(dipole_x).subspan(b, n);
      s.dipole_y = std::span(dipole_y).subspan(b, n);
    }
    return s;
  }

  // ---- The passes, one group of cells at a time. Each only writes its own cells. ----

  void p2m(const Group& g) {
    for (std::int32_t c = g.begin; c < g.end; ++c) {
      const fmm::Cell& cell = tree.cells[c];
      if (!cell.is_leaf()) continue;
      auto a = mp(c);
      std::fill(a.begin(), a.end(), complex(0));
      if (cell.n_src() > 0) fmm::p2m(*tables, sources(cell), cell.cx, cell.cy, cell.half, a);
    }
  }
  void m2m(const Group& g) {
    for (std::int32_t c = g.begin; c < g.end; ++c) {
      const fmm::Cell& cell = tree.cells[c];
      if (cell.is_leaf()) continue;
      auto a = mp(c);
      std::fill(a.begin(), a.end(), complex(0));
      for (std::int32_t k = cell.child_begin; k < cell.child_end; ++k) {
        const fmm::Cell& ch = tree.cells[k];
        if (ch.n_src() > 0) fmm::m2m(*tables, mp(k), centre(ch), ch.half, centre(cell), cell.half, a);
      }
    }
  }
  void m2l(const Group& g) {
    for (std::int32_t c = g.begin; c < g.end; ++c) {
      const fmm::Cell& cell = tree.cells[c];
      auto b = lc(c);
      std::fill(b.begin(), b.end(), complex(0));
      for (const std::int32_t* s = lists.m2l.begin(c); s != lists.m2l.end(c); ++s) {
        const fmm::Cell& src = tree.cells[*s];
        fmm::m2l(*tables, mp(*s), centre(src), src.half, centre(cell), cell.half, b);
      }
    }
  }
  void l2l(const Group& g) {
    for (std::int32_t c = g.begin; c < g.end; ++c) {
      const fmm::Cell& cell = tree.cells[c];
      if (cell.parent < 0 || cell.n_tgt() == 0) continue;
      const fmm::Cell& par = tree.cells[cell.parent];
      fmm::l2l(*tables, lc(cell.parent), centre(par), par.half, centre(cell), cell.half, lc(c));
    }
  }
  void p2p(const Group& g) {
    const auto& tx = tree.target_x();
    const auto& ty = tree.target_y();
    for (std::int32_t c = g.begin; c < g.end; ++c) {
      const fmm::Cell& cell = tree.cells[c];
      if (!cell.is_leaf() || cell.n_tgt() == 0) continue;
      const auto b = static_cast<std::size_t>(cell.tgt_begin);
      const auto n = static_cast<std::size_t>(cell.n_tgt());
      std::fill_n(pot.begin() + b, n, 0.0);
      std::fill_n(gx.begin() + b, n, 0.0);
      std::fill_n(gy.begin() + b, n, 0.0);
      for (const std::int32_t* s = lists.p2p.begin(c); s != lists.p2p.end(c); ++s)
        fmm::p2p(sources(tree.cells[*s]), std::span(tx).subspan(b, n), std::span(ty).subspan(b, n),
                 std::span(pot).subspan(b, n), std::span(gx).subspan(b, n),
                 std::span(gy).subspan(b, n));
    }
  }
  void l2p(const Group& g) {
    const auto& tx = tree.target_x();
    const auto& ty = tree.target_y();
    const auto& index = tree.self ? tree.src_index : tree.tgt_index;
    for (std::int32_t c = g.begin; c < g.end; ++c) {
      const fmm::Cell& cell = tree.cells[c];
      if (!cell.is_leaf() || cell.n_tgt() == 0) continue;
      const auto b = static_cast<std::size_t>(cell.tgt_begin);
      const auto n = static_cast<std::size_t>(cell.n_tgt());
      fmm::l2p(*tables, lc(c), cell.cx, cell.cy, cell.half, std::span(tx).subspan(b, n),
               std::span(ty).subspan(b, n), std::span(pot).subspan(b, n),
               std::span(gx).subspan(b, n), std::span(gy).subspan(b, n));
      for (std::size_t i = b; i < b + n; ++i) {
        if (!out_pot.empty()) out_pot[index[i]] = pot[i];
        if (!out_grad.empty()) out_grad[index[i]] = complex(gx[i], gy[i]);
      }
    }
  }

  // ---- The task graph, built in one place from the table of passes. ----

  // Groups whose cells are the cells [begin, end) (contiguous within one level).
  void groups_of_range(std::int32_t begin, std::int32_t end, std::vector<std::int32_t>& out) const {
    if (begin >= end) return;
    for (std::int32_t g = group_of[begin]; g <= group_of[end - 1]; ++g) out.push_back(g);
  }

  void build_groups(int cells_per_task) {
    group_of.assign(tree.cells.size(), 0);
    for (int l = 0; l < tree.levels(); ++l) {
      int k = 0;
      for (std::int32_t b = tree.level_begin[l]; b < tree.level_begin[l + 1]; b += cells_per_task) {
        const std::int32_t e = std::min(b + cells_per_task, tree.level_begin[l + 1]);
        for (std::int32_t c = b; c < e; ++c) group_of[c] = static_cast<std::int32_t>(groups.size());
        groups.push_back({l, b, e, k++});
      }
    }
  }

  void build_graph() {
    graph = std::make_unique<engine::TaskGraph>(scheduler);
    engine::TaskGraph& G = *graph;
    auto MP = [&](std::int32_t g) { return G.block("multipole", g); };
    auto LC = [&](std::int32_t g) { return G.block("local", g); };
    auto NEAR = [&](std::int32_t g) { return G.block("near", g); };
    auto OUT = [&](std::int32_t g) { return G.block("output", g); };

    auto has = [&](const Group& g, auto pred) {
      for (std::int32_t c = g.begin; c < g.end; ++c)
        if (pred(tree.cells[c])) return true;
      return false;
    };
    auto leaf = [](const fmm::Cell& c) { return c.is_leaf(); };
    auto inner = [](const fmm::Cell& c) { return !c.is_leaf(); };
    auto leaf_target = [](const fmm::Cell& c) { return c.is_leaf() && c.n_tgt() > 0; };
    auto target = [](const fmm::Cell& c) { return c.n_tgt() > 0; };

    // Blocks each pass touches, per group.
    using Blocks = std::vector<engine::Block>;
    auto child_multipoles = [&](const Group& g) {
      std::vector<std::int32_t> gs;
      for (std::int32_t c = g.begin; c < g.end; ++c) {
        const fmm::Cell& cell = tree.cells[c];
        if (!cell.is_leaf()) groups_of_range(cell.child_begin, cell.child_end, gs);
      }
      Blocks out;
      for (auto s : gs) out.push_back(MP(s));
      return out;
    };
    auto source_multipoles = [&](const Group& g) {
      Blocks out;
      for (std::int32_t c = g.begin; c < g.end; ++c)
        for (const std::int32_t* s = lists.m2l.begin(c); s != lists.m2l.end(c); ++s)
          out.push_back(MP(group_of[*s]));
      return out;
    };
    auto parent_locals = [&](const Group& g) {
      Blocks out;
      for (std::int32_t c = g.begin; c < g.end; ++c)
        if (tree.cells[c].parent >= 0) out.push_back(LC(group_of[tree.cells[c].parent]));
      return out;
    };
    auto nothing = [](const Group&, std::int32_t) { return Blocks{}; };

    using Pass = void (Plan::*)(const Group&);
    struct PassRow {
      const char* name;
      int priority;  // the upward pass and M2L are the critical path; P2P is filler
      bool (*applies)(const fmm::Cell&);
      std::function<Blocks(const Group&, std::int32_t)> reads, writes;
      Pass body;
      bool bottom_up;  // visit levels from the leaves up
    };
    // clang-format off
    const PassRow table[] = {
      {"p2m", 3, leaf,        nothing,
                              [&](const Group&, std::int32_t g) { return Blocks{MP(g)}; },
                              &Plan::p2m, true},
      {"m2m", 3, inner,       [&](const Group& g, std::int32_t) { return child_multipoles(g); },
                              [&](const Group&, std::int32_t g) { return Blocks{MP(g)}; },
                              &Plan::m2m, true},
      {"m2l", 2, target,      [&](const Group& g, std::int32_t) { return source_multipoles(g); },
                              [&](const Group&, std::int32_t g) { return Blocks{LC(g)}; },
                              &Plan::m2l, false},
      {"l2l", 1, target,      [&](const Group& g, std::int32_t) { return parent_locals(g); },
                              [&](const Group&, std::int32_t g) { return Blocks{LC(g)}; },
                              &Plan::l2l, false},
      {"p2p", 0, leaf_target, nothing,
                              [&](const Group&, std::int32_t g) { return Blocks{NEAR(g)}; },
                              &Plan::p2p, false},
      {"l2p", 1, leaf_target, [&](const Group&, std::int32_t g) { return Blocks{LC(g), NEAR(g)}; },
                              [&](const Group&, std::int32_t g) { return Blocks{NEAR(g), OUT(g)}; },
                              &Plan::l2p, false},
    };
    // clang-format on

    // Program order: pass by pass (table order); within a pass, level by level. The
    // passes that go up run from the deepest level; the rest from the root.
    for (const PassRow& row : table) {
      for (int li = 0; li < tree.levels(); ++li) {
        const int level = row.bottom_up ? tree.levels() - 1 - li : li;
        for (std::int32_t gi = 0; gi < static_cast<std::int32_t>(groups.size()); ++gi) {
          const Group& g = groups[gi];
          if (g.level != level || !has(g, row.applies)) continue;
          if (row.body == &Plan::l2l && level == 0) continue;  // the root has no parent
          Blocks reads = row.reads(g, gi);
          std::sort(reads.begin(), reads.end(), [](auto& a, auto& b) {
            return a.kind != b.kind ? a.kind < b.kind : a.index < b.index;
          });
          reads.erase(std::unique(reads.begin(), reads.end()), reads.end());
          const std::string name = std::string(row.name) + " l" + std::to_string(level) + " g" +
                                   std::to_string(g.index_in_level);
          G.add(name, row.name, row.priority, reads, row.writes(g, gi),
                [this, body = row.body, gi] { (this->*body)(groups[gi]); });
        }
      }
    }
  }
};

FmmEvaluator::FmmEvaluator(fmm::PointsView sources, FmmOptions options)
    : FmmEvaluator(std::make_shared<engine::Scheduler>(options.threads), sources, {}, options) {}

FmmEvaluator::FmmEvaluator(fmm::PointsView sources, fmm::PointsView targets, FmmOptions options)
    : FmmEvaluator(std::make_shared<engine::Scheduler>(options.threads), sources, targets,
                   options) {}

FmmEvaluator::FmmEvaluator(std::shared_ptr<engine::Scheduler> scheduler, fmm::PointsView sources,
                           fmm::PointsView targets, FmmOptions options)
    : plan_(std::make_unique<Plan>()) {
  Plan& P = *plan_;
  if (!(options.eps > 0) || !std::isfinite(options.eps))
    throw std::invalid_argument("fmm: eps must be a positive number, got " +
                                std::to_string(options.eps));
  P.scheduler = std::move(scheduler);
  P.prm = fmm::parameters_for(options.eps);
  if (options.order > 0) P.prm.order = options.order;
  if (options.leaf_size > 0) P.prm.leaf_size = options.leaf_size;
  if (options.theta > 0) P.prm.theta = options.theta;
  if (P.prm.order > 128) throw std::invalid_argument("fmm: order must be at most 128");
  const int cpt = options.cells_per_task > 0 ? options.cells_per_task : default_cells_per_task;

  P.scheduler->execute([&] {
    auto t0 = Clock::now();
    P.tree = fmm::build_quadtree(sources, targets, P.prm.leaf_size);
    P.times.tree = seconds_since(t0);
    t0 = Clock::now();
    P.lists = fmm::build_interaction_lists(P.tree, P.prm.theta);
    P.times.lists = seconds_since(t0);
  });
  const auto t0 = Clock::now();
  P.tables = std::make_unique<fmm::ExpansionTables>(P.prm.order);
  const std::size_t coeffs = P.tree.cells.size() * static_cast<std::size_t>(P.prm.order);
  P.multipole.resize(coeffs);
  P.local.resize(coeffs);
  P.pot.resize(P.tree.n_tgt());
  P.gx.resize(P.tree.n_tgt());
  P.gy.resize(P.tree.n_tgt());
  P.build_groups(cpt);
  P.build_graph();
  P.times.graph = seconds_since(t0);
}

FmmEvaluator::~FmmEvaluator() = default;

void FmmEvaluator::evaluate(fmm::StrengthsView s, std::span<double> potential,
                            std::span<complex> gradient) {
  Plan& P = *plan_;
  const std::size_t ns = P.tree.n_src(), nt = P.tree.n_tgt();
  auto check_size = [&](std::size_t got, std::size_t want, const char* what) {
    if (got != 0 && got != want)
      throw std::invalid_argument(std::string("fmm: ") + what + " has " + std::to_string(got) +
                                  " entries, expected " + std::to_string(want));
  };
  check_size(s.charge.size(), ns, "charge");
  check_size(s.dipole.size(), ns, "dipole");
  check_size(potential.size(), nt, "potential output");
  check_size(gradient.size(), nt, "gradient output");
  P.has_charge = !s.charge.empty();
  P.has_dipole = !s.dipole.empty();
  P.out_pot = potential;
  P.out_grad = gradient;
  std::fill(potential.begin(), potential.end(), 0.0);
  std::fill(gradient.begin(), gradient.end(), complex(0));
  if (ns == 0 || nt == 0 || (!P.has_charge && !P.has_dipole)) return;

  P.charge.resize(P.has_charge ? ns : 0);
  P.dipole_x.resize(P.has_dipole ? ns : 0);
  P.dipole_y.resize(P.has_dipole ? ns : 0);
  P.scheduler->execute([&] {
    // Strengths into tree order, checked on the way (the first bad index is reported).
    std::atomic<std::size_t> bad{ns};
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, ns, 4096), [&](const auto& r) {
      for (std::size_t i = r.begin(); i < r.end(); ++i) {
        const std::size_t j = static_cast<std::size_t>(P.tree.src_index[i]);
        bool ok = true;
        if (P.has_charge) {
          P.charge[i] = s.charge[j];
          ok = ok && std::isfinite(s.charge[j]);
        }
        if (P.has_dipole) {
          P.dipole_x[i] = s.dipole[j].real();
          P.dipole_y[i] = s.dipole[j].imag();
          ok = ok && std::isfinite(s.dipole[j].real()) && std::isfinite(s.dipole[j].imag());
        }
        if (!ok) {
          std::size_t cur = bad.load();
          while (j < cur && !bad.compare_exchange_weak(cur, j)) {
          }
        }
      }
    });
    if (bad.load() < ns)
      throw std::invalid_argument("fmm: source " + std::to_string(bad.load()) +
                                  " has a non-finite strength");
  });
  P.graph->run();
}

std::size_t FmmEvaluator::n_sources() const { return plan_->tree.n_src(); }
std::size_t FmmEvaluator::n_targets() const { return plan_->tree.n_tgt(); }
const fmm::Parameters& FmmEvaluator::parameters() const { return plan_->prm; }
const fmm::Quadtree& FmmEvaluator::tree() const { return plan_->tree; }
const fmm::InteractionLists& FmmEvaluator::lists() const { return plan_->lists; }
FmmSetupTimes FmmEvaluator::setup_times() const { return plan_->times; }
engine::TaskGraph& FmmEvaluator::graph() { return *plan_->graph; }

}  // namespace mrf

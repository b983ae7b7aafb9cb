#include <oneapi/tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <mrfluid/engine/detail/buffer.hpp>
#include <mrfluid/engine/fmm_evaluator.hpp>
#include <mrfluid/engine/fmm_graph.hpp>
#include <mrfluid/fmm/expansions.hpp>
#include <mrfluid/fmm/p2p.hpp>
#include <stdexcept>
#include <string>
#include <utility>

namespace mrf {
namespace {

// A call's per-point array must have one entry per point.
void check_count(const char* call, std::size_t got, std::size_t want, const char* entries) {
  if (got != want)
    throw std::invalid_argument(std::string("fmm: ") + call + " has " + std::to_string(got) + " " +
                                entries + ", expected " + std::to_string(want));
}

using fmm::complex;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Default task granularity, chosen by measurement (perf/RESULTS.md).
constexpr int default_cells_per_task = 64;

}  // namespace

struct FmmEvaluator::Plan {
  std::shared_ptr<engine::Scheduler> scheduler;
  fmm::Parameters prm;
  fmm::Quadtree tree;
  fmm::InteractionLists lists;
  // Tables for every order up to prm.order, built when first asked for; `tables` is
  // the one the passes use in the running evaluation. The coefficient buffers keep
  // prm.order terms per cell, of which a looser evaluation uses the first few.
  std::vector<std::unique_ptr<fmm::ExpansionTables>> tables_of_order;
  const fmm::ExpansionTables* tables = nullptr;
  std::unique_ptr<engine::TaskGraph> graph;
  FmmSetupTimes times;
  int cells_per_task = default_cells_per_task;
  // The tasks added with add_after / add_alongside, to add again when the graph is
  // built anew for new lists (move_points).
  struct Added {
    std::string name;
    bool after;
    std::function<void()> fn;
  };
  std::vector<Added> added;

  engine::FmmGroups groups;

  // Circles (FmmCircles; the tree's source groups, in the caller's circle order): radius,
  // series terms (n/2 + 1) and where each circle's series is kept; the circles of each
  // leaf, [leaf_circles[2c], leaf_circles[2c + 1]) of circle_order; and each leaf's free
  // sources (on no circle) as runs, [free_offset[2c], free_offset[2c + 1]) of free_runs.
  std::vector<double> circle_radius;
  std::vector<int> circle_terms;
  std::vector<std::size_t> series_at;
  std::vector<std::int32_t> circle_order, leaf_circles;
  std::vector<std::uint32_t> free_offset;
  std::vector<fmm::SourceRange> free_runs;
  std::vector<std::unique_ptr<fmm::ExpansionTables>> series_tables;  // by terms
  std::vector<std::unique_ptr<fmm::CircleTable>> circle_tables;      // by nodes
  engine::detail::Buffer<complex> series;
  double eps = 0, eval_eps = 0;  // the plan's accuracy, and this evaluation's
  double eval_log = 0;           // fmm::order_log(eval_eps)
  bool on_circles() const { return !tree.groups.empty(); }
  std::span<complex> series_of(std::int32_t k) {
    return {series.data() + series_at[k], static_cast<std::size_t>(circle_terms[k])};
  }
  // Calls f(run) for the sources of leaf s that lie on no circle, in tree order.
  template <class F>
  void free_sources(std::int32_t s, F&& f) const {
    const fmm::Cell& cell = tree.cells[s];
    if (!on_circles()) {
      f(fmm::SourceRange{std::uint32_t(cell.src_begin), std::uint32_t(cell.src_end)});
      return;
    }
    for (std::uint32_t k = free_offset[2 * s]; k < free_offset[2 * s + 1]; ++k) f(free_runs[k]);
  }
  void set_up_circles(const FmmCircles& circles);

  // Per evaluation, in tree order.
  std::vector<double> charge, dipole_x, dipole_y;
  bool has_charge = false, has_dipole = false;
  engine::detail::Buffer<complex> multipole, local;  // cells x order
  engine::detail::Buffer<double> pot, gx, gy;        // targets
  std::span<double> out_pot;
  std::span<complex> out_grad;
  // The outputs wanted at each target (tree order; FmmEvaluator::potential_output |
  // gradient_output) and whether a leaf's targets want different ones; empty: both everywhere.
  std::vector<std::uint8_t> target_outputs, leaf_outputs;
  static constexpr std::uint8_t mixed_outputs = 4;
  std::uint8_t outputs_of(std::size_t target) const {
    return target_outputs.empty() ? potential_output | gradient_output : target_outputs[target];
  }
  // Per leaf and evaluation: bit 0 some charge is non-zero, bit 1 some dipole is.
  std::vector<std::uint8_t> leaf_strengths;
  static constexpr std::uint8_t with_charge = 1, with_dipole = 2;
  // strengths_at(): the tree positions that may carry a charge and a dipole (ascending),
  // and per leaf which kinds its sources may carry. Empty `declared`: every source both.
  bool declared = false;
  std::vector<std::uint8_t> kinds;  // as declared, caller order
  std::vector<std::int32_t> charge_slots, dipole_slots;
  std::vector<std::uint8_t> leaf_kinds;
  // With declared kinds a leaf's near sources as runs of the tree's arrays (p2p_in_place)
  // are the same in every evaluation that passes the same kinds of strengths (`present`,
  // 1..3), so they are found once: leaf c's runs of kind k in
  // ranges[offset[3c + k - 1], offset[3c + k]). Dropped when the declaration or the lists
  // change.
  struct LeafRanges {
    std::vector<std::uint32_t> offset;
    std::vector<fmm::SourceRange> ranges;
  };
  std::array<LeafRanges, 4> leaf_ranges;
  std::uint8_t present = with_charge | with_dipole;  // this evaluation's kinds of strengths
  void forget_leaf_ranges() {
    for (auto& r : leaf_ranges) r = {};
  }
  // Calls f(kind, range) for the near source runs of leaf c in order, kind by kind, each
  // run merging the leaves adjacent in the tree's arrays. `kind_of` gives a source leaf's
  // kind (0: skipped).
  template <class KindOf, class F>
  void near_runs(std::int32_t c, KindOf&& kind_of, F&& f) const {
    for (std::uint8_t kind = 1; kind < 4; ++kind) {
      fmm::SourceRange run{0, 0};
      bool open = false;
      for (const std::int32_t* s = lists.p2p.begin(c); s != lists.p2p.end(c); ++s) {
        if (kind_of(*s) != kind) continue;
        free_sources(*s, [&](fmm::SourceRange src) {
          if (open && run.end == src.begin) {
            run.end = src.end;
            return;
          }
          if (open) f(kind, run);
          run = src, open = true;
        });
      }
      if (open) f(kind, run);
    }
  }
  const LeafRanges& ranges_for(std::uint8_t mask) {
    LeafRanges& r = leaf_ranges[mask];
    if (!r.offset.empty()) return r;
    const std::size_t nc = tree.cells.size();
    r.offset.assign(3 * nc + 1, 0);
    auto kind_of = [&](std::int32_t s) { return std::uint8_t(leaf_kinds[s] & mask); };
    tbb::parallel_for(std::size_t{0}, nc, [&](std::size_t c) {
      if (!tree.cells[c].is_leaf()) return;
      near_runs(std::int32_t(c), kind_of,
                [&](std::uint8_t kind, fmm::SourceRange) { ++r.offset[3 * c + kind]; });
    });
    for (std::size_t i = 1; i <= 3 * nc; ++i) r.offset[i] += r.offset[i - 1];
    r.ranges.resize(r.offset.back());
    tbb::parallel_for(std::size_t{0}, nc, [&](std::size_t c) {
      if (!tree.cells[c].is_leaf()) return;
      std::uint32_t next[4] = {0, r.offset[3 * c], r.offset[3 * c + 1], r.offset[3 * c + 2]};
      near_runs(std::int32_t(c), kind_of,
                [&](std::uint8_t kind, fmm::SourceRange run) { r.ranges[next[kind]++] = run; });
    });
    return r;
  }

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
    fmm::SourceBlock s{
        std::span(tree.src_x).subspan(b, n), std::span(tree.src_y).subspan(b, n), {}, {}, {}};
    if (has_charge) s.charge = std::span(charge).subspan(b, n);
    if (has_dipole) {
      s.dipole_x = std::span(dipole_x).subspan(b, n);
      s.dipole_y = std::span(dipole_y).subspan(b, n);
    }
    return s;
  }

  // ---- The Laplace kernel of the passes (see fmm_graph.hpp), one cell at a time. ----

  void p2m(std::int32_t c) {
    const fmm::Cell& cell = tree.cells[c];
    auto a = mp(c);
    std::fill(a.begin(), a.end(), complex(0));
    if (cell.n_src() == 0) return;
    // Only the kinds the leaf carries: a particles' leaf has no dipoles to expand.
    fmm::SourceBlock src = sources(cell);
    const std::uint8_t kind = leaf_strengths[static_cast<std::size_t>(c)];
    if (!(kind & with_charge)) src.charge = {};
    if (!(kind & with_dipole)) src.dipole_x = src.dipole_y = {};
    fmm::p2m(*tables, src, cell.cx, cell.cy, cell.half, a);
    if (on_circles()) circle_series(c);
  }
  // Each circle's own multipole about its centre at n/2 + 1 terms, the last halved: the
  // exact field of the interpolant of its charges (FmmCircles).
  void circle_series(std::int32_t c) {
    for (std::int32_t i = leaf_circles[2 * c]; i < leaf_circles[2 * c + 1]; ++i) {
      const std::int32_t k = circle_order[i];
      const fmm::TreeGroup& G = tree.groups[k];
      auto a = series_of(k);
      std::fill(a.begin(), a.end(), complex(0));
      if (!has_charge || G.src_end <= G.src_begin) continue;
      const auto b = static_cast<std::size_t>(G.src_begin);
      const auto n = static_cast<std::size_t>(G.src_end - G.src_begin);
      // The nodes in the caller's order, equally spaced from the first one's angle.
      const double theta0 = std::atan2(tree.src_y[b] - G.y, tree.src_x[b] - G.x);
      fmm::circle_p2m(*circle_tables[n], std::span(charge).subspan(b, n), theta0, a);
      a.back() *= 0.5;
    }
  }
  void m2m(std::int32_t c) {
    const fmm::Cell& cell = tree.cells[c];
    auto a = mp(c);
    std::fill(a.begin(), a.end(), complex(0));
    for (std::int32_t k = cell.child_begin; k < cell.child_end; ++k) {
      const fmm::Cell& ch = tree.cells[k];
      if (ch.n_src() > 0) fmm::m2m(*tables, mp(k), centre(ch), ch.half, centre(cell), cell.half, a);
    }
  }
  void m2l(std::int32_t c) {
    thread_local std::vector<fmm::M2LSource> batch;
    batch.clear();
    for (const std::int32_t* s = lists.m2l.begin(c); s != lists.m2l.end(c); ++s) {
      const fmm::Cell& src = tree.cells[*s];
      batch.push_back({mp(*s).data(), centre(src), src.half});
    }
    const fmm::Cell& cell = tree.cells[c];
    auto b = lc(c);
    std::fill(b.begin(), b.end(), complex(0));
    fmm::m2l_gather(*tables, batch, centre(cell), cell.half, b);
  }
  void l2l(std::int32_t c) {
    const fmm::Cell& cell = tree.cells[c];
    const fmm::Cell& par = tree.cells[cell.parent];
    fmm::l2l(*tables, lc(cell.parent), centre(par), par.half, centre(cell), cell.half, lc(c));
  }
  // The near sources of a leaf are gathered into contiguous blocks first: leaves hold
  // tens of points and the near field hundreds, so the vectorised loop runs long. One
  // block per kind of source leaf (charges, dipoles, both: particles, walls, leaves that
  // hold both), so that no kernel multiplies zeros.
  struct NearBlock {
    std::vector<double> x, y, q, dx, dy;
    void clear() {
      for (auto* v : {&x, &y, &q, &dx, &dy}) v->clear();
    }
  };
  // The targets of leaf c, [b, b + n) in tree order, their sums set to zero.
  std::pair<std::size_t, std::size_t> cleared_targets(std::int32_t c) {
    const fmm::Cell& cell = tree.cells[c];
    const auto b = static_cast<std::size_t>(cell.tgt_begin);
    const auto n = static_cast<std::size_t>(cell.n_tgt());
    std::fill_n(pot.begin() + b, n, 0.0);
    std::fill_n(gx.begin() + b, n, 0.0);
    std::fill_n(gy.begin() + b, n, 0.0);
    return {b, n};
  }
  // Leaves that want gradients alone (the particles' nodes, most of the work) read their
  // near sources in place, as runs of the tree's arrays (fmm::p2p_gradient): in a tree
  // ordered along a space-filling curve neighbouring leaves are often adjacent there.
  // Gathering them was 8 % of the 30 % case's dense phase (perf/RESULTS.md).
  void p2p_in_place(std::int32_t c) {
    const auto [b, n] = cleared_targets(c);
    auto run_kind = [&](std::uint8_t kind, std::span<const fmm::SourceRange> ranges) {
      if (ranges.empty()) return;
      fmm::SourceBlock all{tree.src_x, tree.src_y, {}, {}, {}};
      if (kind & with_charge) all.charge = charge;
      if (kind & with_dipole) all.dipole_x = dipole_x, all.dipole_y = dipole_y;
      fmm::p2p_gradient(all, ranges, std::span(tree.target_x()).subspan(b, n),
                        std::span(tree.target_y()).subspan(b, n),
                        std::span<double>(gx).subspan(b, n), std::span<double>(gy).subspan(b, n));
    };
    if (declared) {
      const LeafRanges& r = leaf_ranges[present];  // found by evaluate(), before the passes
      const auto at = static_cast<std::size_t>(3 * c);
      for (std::uint8_t kind = 1; kind < 4; ++kind)
        run_kind(kind, std::span(r.ranges).subspan(r.offset[at + kind - 1],
                                                   r.offset[at + kind] - r.offset[at + kind - 1]));
      return;
    }
    thread_local std::vector<fmm::SourceRange> ranges[4];
    for (auto& r : ranges) r.clear();
    near_runs(
        c, [&](std::int32_t s) { return leaf_strengths[s]; },
        [&](std::uint8_t kind, fmm::SourceRange run) { ranges[kind].push_back(run); });
    for (std::uint8_t kind = 1; kind < 4; ++kind) run_kind(kind, ranges[kind]);
  }
  // Calls f(i, m, want) for the runs [i, i + m) of leaf c's targets [b, b + n) that want
  // the same outputs (a leaf where a wall meets particles holds both kinds).
  template <class F>
  void output_runs(std::size_t b, std::size_t n, std::uint8_t leaf, F&& f) const {
    for (std::size_t i = b, j; i < b + n; i = j) {
      const std::uint8_t want = leaf & mixed_outputs ? outputs_of(i) : leaf;
      j = leaf & mixed_outputs ? i + 1 : b + n;
      while (j < b + n && outputs_of(j) == want) ++j;
      if (want) f(i, j - i, want);
    }
  }
  void p2p(std::int32_t c) {
    const std::uint8_t leaf =
        leaf_outputs.empty() ? potential_output | gradient_output : leaf_outputs[c];
    point_p2p(c, leaf);
    if (on_circles()) near_circles(c, leaf);
  }
  // The circles of leaf c's near leaves by their series (fmm::m2p), each cut to the
  // terms the evaluation's accuracy needs at the leaf's nearest target; a circle's own
  // nodes are skipped.
  void near_circles(std::int32_t c, std::uint8_t leaf) {
    const fmm::Cell& T = tree.cells[c];
    const auto& tx = tree.target_x();
    const auto& ty = tree.target_y();
    for (const std::int32_t* s = lists.p2p.begin(c); s != lists.p2p.end(c); ++s)
      for (std::int32_t i = leaf_circles[2 * *s]; i < leaf_circles[2 * *s + 1]; ++i) {
        const std::int32_t k = circle_order[i];
        const fmm::TreeGroup& G = tree.groups[k];
        const double R = circle_radius[k];
        int terms = circle_terms[k];
        const double dx = G.x - T.cx, dy = G.y - T.cy;
        const double gap = std::sqrt(dx * dx + dy * dy) - T.tgt_radius;
        if (gap > R) terms = std::min(terms, fmm::order_for_log(eval_log, R / gap) + 1);
        auto apply = [&](std::size_t b, std::size_t n) {
          output_runs(b, n, leaf, [&](std::size_t j, std::size_t m, std::uint8_t want) {
            fmm::m2p(*series_tables[std::size_t(circle_terms[k])], series_of(k), terms, G.x, G.y, R,
                     std::span(tx).subspan(j, m), std::span(ty).subspan(j, m),
                     want & potential_output ? std::span<double>(pot).subspan(j, m)
                                             : std::span<double>{},
                     std::span<double>(gx).subspan(j, m), std::span<double>(gy).subspan(j, m));
          });
        };
        const auto tb = static_cast<std::size_t>(T.tgt_begin),
                   te = static_cast<std::size_t>(T.tgt_end);
        if (*s == c) {  // the circle's own nodes are targets of this leaf: not them
          apply(tb, static_cast<std::size_t>(G.src_begin) - tb);
          apply(static_cast<std::size_t>(G.src_end), te - static_cast<std::size_t>(G.src_end));
        } else {
          apply(tb, te - tb);
        }
      }
  }
  void point_p2p(std::int32_t c, std::uint8_t leaf) {
    if (leaf == gradient_output) return p2p_in_place(c);
    thread_local NearBlock blocks[4];
    for (auto& b : blocks) b.clear();
    auto append = [](std::vector<double>& to, const std::vector<double>& from, fmm::SourceRange r) {
      to.insert(to.end(), from.begin() + r.begin, from.begin() + r.end);
    };
    for (const std::int32_t* s = lists.p2p.begin(c); s != lists.p2p.end(c); ++s) {
      const std::uint8_t kind = leaf_strengths[*s];
      if (kind == 0) continue;
      NearBlock& blk = blocks[kind];
      free_sources(*s, [&](fmm::SourceRange r) {
        append(blk.x, tree.src_x, r);
        append(blk.y, tree.src_y, r);
        if (kind & with_charge) append(blk.q, charge, r);
        if (kind & with_dipole) {
          append(blk.dx, dipole_x, r);
          append(blk.dy, dipole_y, r);
        }
      });
    }
    const auto [b, n] = cleared_targets(c);
    // Each run of targets with the kernel that computes only what it wants.
    output_runs(b, n, leaf, [&](std::size_t i, std::size_t m, std::uint8_t want) {
      const auto some = [&](auto& v, std::uint8_t bit) {
        return want & bit ? std::span<double>(v).subspan(i, m) : std::span<double>{};
      };
      for (const NearBlock& blk : blocks)
        if (!blk.x.empty())
          fmm::p2p({blk.x, blk.y, blk.q, blk.dx, blk.dy}, std::span(tree.target_x()).subspan(i, m),
                   std::span(tree.target_y()).subspan(i, m), some(pot, potential_output),
                   some(gx, gradient_output), some(gy, gradient_output));
    });
  }
  void l2p(std::int32_t c) {
    const fmm::Cell& cell = tree.cells[c];
    const auto& index = tree.self ? tree.src_index : tree.tgt_index;
    const auto b = static_cast<std::size_t>(cell.tgt_begin);
    const auto n = static_cast<std::size_t>(cell.n_tgt());
    // A leaf that wants the gradient alone (the particles' nodes) skips the potential.
    const bool gradient_only = !leaf_outputs.empty() && leaf_outputs[c] == gradient_output;
    fmm::l2p(*tables, lc(c), cell.cx, cell.cy, cell.half, std::span(tree.target_x()).subspan(b, n),
             std::span(tree.target_y()).subspan(b, n),
             gradient_only ? std::span<double>{} : std::span<double>(pot).subspan(b, n),
             std::span<double>(gx).subspan(b, n), std::span<double>(gy).subspan(b, n));
    // Results go straight to the caller's order.
    for (std::size_t i = b; i < b + n; ++i) {
      const std::uint8_t want = outputs_of(i);
      if (!out_pot.empty())
        out_pot[index[i]] = want & potential_output ? pot[i] : fmm::nan_potential;
      if (!out_grad.empty())
        out_grad[index[i]] = want & gradient_output
                                 ? complex(gx[i], gy[i])
                                 : complex(fmm::nan_potential, fmm::nan_potential);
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
  plan_->scheduler = std::move(scheduler);
  build_plan(sources, targets, {}, options);
}

FmmEvaluator::FmmEvaluator(OnCircles, std::shared_ptr<engine::Scheduler> scheduler,
                           fmm::PointsView sources, const FmmCircles& circles, FmmOptions options)
    : plan_(std::make_unique<Plan>()) {
  plan_->scheduler = std::move(scheduler);
  build_plan(sources, {}, circles, options);
}

namespace {
// The circles as the tree's source groups: key point the centre.
fmm::SourceGroups groups_of(const FmmCircles& c) {
  return {c.begin, c.x, c.y, c.zone};
}
}  // namespace

void FmmEvaluator::build_plan(fmm::PointsView sources, fmm::PointsView targets,
                              const FmmCircles& circles, const FmmOptions& options) {
  Plan& P = *plan_;
  if (!(options.eps > 0) || !std::isfinite(options.eps))
    throw std::invalid_argument("fmm: eps must be a positive number, got " +
                                std::to_string(options.eps));
  P.eps = P.eval_eps = options.eps;
  P.prm = fmm::parameters_for(options.eps);
  if (options.order > 0) P.prm.order = options.order;
  if (options.leaf_size > 0) P.prm.leaf_size = options.leaf_size;
  if (options.theta > 0) P.prm.theta = options.theta;
  if (P.prm.order > 128) throw std::invalid_argument("fmm: order must be at most 128");
  P.cells_per_task = options.cells_per_task > 0 ? options.cells_per_task : default_cells_per_task;
  P.scheduler->execute([&] {
    auto t0 = Clock::now();
    P.tree = fmm::build_quadtree(sources, targets, P.prm.leaf_size, groups_of(circles));
    P.times.tree = seconds_since(t0);
    t0 = Clock::now();
    P.lists = fmm::build_interaction_lists(P.tree, P.prm.theta);
    P.times.lists = seconds_since(t0);
  });
  const auto t0 = Clock::now();
  if (circles.size() > 0) P.set_up_circles(circles);
  P.tables_of_order.resize(static_cast<std::size_t>(P.prm.order) + 1);
  P.tables_of_order.back() = std::make_unique<fmm::ExpansionTables>(P.prm.order);
  P.tables = P.tables_of_order.back().get();
  const std::size_t coeffs = P.tree.cells.size() * static_cast<std::size_t>(P.prm.order);
  P.scheduler->execute([&] {
    P.multipole.assign(coeffs);
    P.local.assign(coeffs);
    P.pot.assign(P.tree.n_tgt());
    P.gx.assign(P.tree.n_tgt());
    P.gy.assign(P.tree.n_tgt());
  });
  build_graph();
  P.times.graph = seconds_since(t0);
}

void FmmEvaluator::Plan::set_up_circles(const FmmCircles& circles) {
  const std::size_t nc = circles.size();
  if (circles.radius.size() != nc)
    throw std::invalid_argument("fmm: " + std::to_string(nc) + " circles need as many radii");
  circle_radius.assign(circles.radius.begin(), circles.radius.end());
  circle_terms.resize(nc);
  series_at.assign(nc + 1, 0);
  for (std::size_t k = 0; k < nc; ++k) {
    const std::uint32_t n = circles.begin[k + 1] - circles.begin[k];
    if (n < 2 || n % 2 != 0 || n > 1022 || !(circle_radius[k] > 0))
      throw std::invalid_argument("fmm: circle " + std::to_string(k) + " has " + std::to_string(n) +
                                  " sources and radius " + std::to_string(circle_radius[k]) +
                                  "; a circle needs an even number of them, 2 to 1022, and a "
                                  "radius > 0");
    circle_terms[k] = int(n / 2 + 1);
    series_at[k + 1] = series_at[k] + std::size_t(circle_terms[k]);
  }
  series.assign(series_at.back());
  series_tables.resize(513);  // terms n / 2 + 1 <= 512
  circle_tables.resize(1023);
  for (int t : circle_terms) {
    if (!series_tables[std::size_t(t)])
      series_tables[std::size_t(t)] = std::make_unique<fmm::ExpansionTables>(t);
    const auto n = std::size_t(2 * (t - 1));
    if (!circle_tables[n]) circle_tables[n] = std::make_unique<fmm::CircleTable>(int(n), t);
  }
  // The circles by their place in the tree, and each leaf's share of them and of the
  // free sources.
  circle_order.resize(nc);
  for (std::size_t k = 0; k < nc; ++k) circle_order[k] = std::int32_t(k);
  std::stable_sort(circle_order.begin(), circle_order.end(), [&](std::int32_t a, std::int32_t b) {
    return tree.groups[a].src_begin < tree.groups[b].src_begin;
  });
  const std::size_t ncell = tree.cells.size();
  leaf_circles.assign(2 * ncell, 0);
  free_offset.assign(2 * ncell, 0);
  free_runs.clear();
  for (std::size_t c = 0; c < ncell; ++c) {
    const fmm::Cell& cell = tree.cells[c];
    free_offset[2 * c] = free_offset[2 * c + 1] = std::uint32_t(free_runs.size());
    if (!cell.is_leaf()) continue;
    auto next =
        std::int32_t(std::lower_bound(circle_order.begin(), circle_order.end(), cell.src_begin,
                                      [&](std::int32_t k, std::int32_t at) {
                                        return tree.groups[k].src_begin < at;
                                      }) -
                     circle_order.begin());
    leaf_circles[2 * c] = next;
    // Circles are contiguous runs of the tree's arrays; what lies between them is free.
    std::int32_t at = cell.src_begin;
    while (at < cell.src_end) {
      const std::int32_t g = tree.group_of[at];
      if (g >= 0) {
        at = tree.groups[g].src_end;
        ++next;
        continue;
      }
      std::int32_t end = at;
      while (end < cell.src_end && tree.group_of[end] < 0) ++end;
      free_runs.push_back({std::uint32_t(at), std::uint32_t(end)});
      at = end;
    }
    leaf_circles[2 * c + 1] = next;
    free_offset[2 * c + 1] = std::uint32_t(free_runs.size());
  }
}

void FmmEvaluator::build_graph() {
  Plan& P = *plan_;
  P.groups = engine::make_fmm_groups(P.tree, P.cells_per_task);
  P.graph = std::make_unique<engine::TaskGraph>(P.scheduler);
  engine::add_fmm_passes(*P.graph, P.tree, P.lists, P.groups, P);
  for (const auto& a : P.added) add_task(a.name, a.after, a.fn);
  P.graph->prepare();
}

bool FmmEvaluator::move_points(fmm::PointsView sources, fmm::PointsView targets) {
  return move_plan(sources, targets, {});
}

bool FmmEvaluator::move_points(fmm::PointsView sources, const FmmCircles& circles) {
  Plan& P = *plan_;
  if (circles.size() != P.circle_radius.size() || circles.radius.size() != circles.size())
    throw std::invalid_argument("fmm: move_points needs the plan's " +
                                std::to_string(P.circle_radius.size()) + " circles, got " +
                                std::to_string(circles.size()));
  for (std::size_t k = 0; k < circles.size(); ++k)
    if (circles.begin[k + 1] - circles.begin[k] != std::uint32_t(2 * (P.circle_terms[k] - 1)) ||
        !(circles.radius[k] > 0))
      throw std::invalid_argument("fmm: move_points: circle " + std::to_string(k) +
                                  " changed its sources or has a radius that is not > 0");
  const bool kept = move_plan(sources, {}, circles);
  P.circle_radius.assign(circles.radius.begin(), circles.radius.end());
  return kept;
}

bool FmmEvaluator::move_plan(fmm::PointsView sources, fmm::PointsView targets,
                             const FmmCircles& circles) {
  Plan& P = *plan_;
  P.times = {};
  bool kept = false;
  P.scheduler->execute([&] {
    auto t0 = Clock::now();
    fmm::move_points(P.tree, sources, targets, groups_of(circles));
    P.times.tree = seconds_since(t0);
    t0 = Clock::now();
    kept = fmm::lists_still_accepted(P.tree, P.lists);
    if (!kept) {
      P.lists = fmm::build_interaction_lists(P.tree, P.prm.theta);
      P.forget_leaf_ranges();
    }
    P.times.lists = seconds_since(t0);
  });
  if (!kept) {
    const auto t0 = Clock::now();
    build_graph();
    P.times.graph = seconds_since(t0);
  }
  return kept;
}

FmmEvaluator::~FmmEvaluator() = default;

int FmmEvaluator::order_for(double eps) const {
  const Plan& P = *plan_;
  if (!(eps > 0)) return P.prm.order;
  // The plan's own theta: the tree and lists stay, only the expansions are cut.
  return std::min(fmm::order_for(eps, P.prm.theta), P.prm.order);
}

void FmmEvaluator::evaluate(fmm::StrengthsView s, std::span<double> potential,
                            std::span<complex> gradient, double eps) {
  Plan& P = *plan_;
  last_order_ = order_for(eps);
  P.eval_eps = std::max(eps, P.eps);
  P.eval_log = fmm::order_log(P.eval_eps);
  if (P.on_circles() && !s.dipole.empty() && !P.declared)
    throw std::invalid_argument(
        "fmm: a plan on circles takes dipoles only where strengths_at() declares them (the "
        "circles carry charges)");
  auto& tables = P.tables_of_order[static_cast<std::size_t>(last_order_)];
  if (!tables) tables = std::make_unique<fmm::ExpansionTables>(last_order_);
  P.tables = tables.get();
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
  if (ns == 0 || nt == 0 || (!P.has_charge && !P.has_dipole)) {
    std::fill(potential.begin(), potential.end(), 0.0);
    std::fill(gradient.begin(), gradient.end(), complex(0));
    return;
  }
  // Otherwise L2P writes every target's result.

  // The tree-order arrays keep their size once made, so that the zeros strengths_at()
  // leaves at the positions it skips stay.
  if (P.has_charge && P.charge.size() != ns) P.charge.assign(ns, 0.0);
  if (P.has_dipole && P.dipole_x.size() != ns)
    P.dipole_x.assign(ns, 0.0), P.dipole_y.assign(ns, 0.0);
  P.scheduler->execute([&] {
    // Strengths into tree order through local pointers (through P, each store could
    // alias the index and the arrays, and every element reloaded them), each value's
    // exponent tested as it passes; only a bad one searches for the first bad caller
    // index, the one reported. With strengths_at() only the declared positions are read:
    // a boundary-integral matvec's charges are on the particles and its dipoles on the
    // walls, and the full gathers spent most of their time on the zeros.
    const std::int32_t* index = P.tree.src_index.data();
    const double* q = s.charge.data();
    const complex* d = s.dipole.data();
    double* __restrict cq = P.charge.data();
    double* __restrict dx = P.dipole_x.data();
    double* __restrict dy = P.dipole_y.data();
    constexpr std::uint64_t exponent = 0x7ff0000000000000ULL;
    auto bad_bits = [](double v) {
      std::uint64_t bits;
      std::memcpy(&bits, &v, sizeof bits);
      return (bits & exponent) == exponent;
    };
    std::atomic<bool> any_bad{false};
    // Over the declared positions `slots`, or every position.
    auto gather = [&](const std::vector<std::int32_t>& slots, auto move) {
      const std::int32_t* at = slots.data();
      const std::size_t count = P.declared ? slots.size() : ns;
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count, 4096), [&](const auto& r) {
        bool seen = false;
        if (P.declared)
          for (std::size_t k = r.begin(); k < r.end(); ++k) seen |= move(std::size_t(at[k]));
        else
          for (std::size_t k = r.begin(); k < r.end(); ++k) seen |= move(k);
        if (seen) any_bad = true;
      });
    };
    if (P.has_charge)
      gather(P.charge_slots, [&](std::size_t i) { return bad_bits(cq[i] = q[index[i]]); });
    if (P.has_dipole)
      gather(P.dipole_slots, [&](std::size_t i) {
        const complex v = d[index[i]];
        dx[i] = v.real(), dy[i] = v.imag();
        return bad_bits(v.real()) | bad_bits(v.imag());
      });
    if (any_bad.load()) {
      // Among the declared strengths only: the others may hold anything.
      auto may = [&](std::size_t j, std::uint8_t kind) {
        return !P.declared || (P.kinds[j] & kind);
      };
      std::size_t bad = ns;
      for (std::size_t j = 0; j < ns && bad == ns; ++j)
        if ((P.has_charge && may(j, charge_source) && !std::isfinite(q[j])) ||
            (P.has_dipole && may(j, dipole_source) &&
             !(std::isfinite(d[j].real()) && std::isfinite(d[j].imag()))))
          bad = j;
      throw std::invalid_argument("fmm: source " + std::to_string(bad) +
                                  " has a non-finite strength");
    }
    // Which leaves carry charges, dipoles or both, for the near field: as declared, or
    // found from the values.
    const std::uint8_t present = P.present =
        (P.has_charge ? Plan::with_charge : 0) | (P.has_dipole ? Plan::with_dipole : 0);
    if (P.declared) P.ranges_for(present);
    P.leaf_strengths.assign(P.tree.cells.size(), 0);
    tbb::parallel_for(std::size_t{0}, P.tree.cells.size(), [&](std::size_t c) {
      const fmm::Cell& cell = P.tree.cells[c];
      if (!cell.is_leaf()) return;
      if (P.declared) {
        P.leaf_strengths[c] = P.leaf_kinds[c] & present;
        return;
      }
      std::uint8_t kind = 0;
      for (auto i = static_cast<std::size_t>(cell.src_begin); i < std::size_t(cell.src_end); ++i) {
        if (P.has_charge && P.charge[i] != 0) kind |= Plan::with_charge;
        if (P.has_dipole && (P.dipole_x[i] != 0 || P.dipole_y[i] != 0)) kind |= Plan::with_dipole;
      }
      P.leaf_strengths[c] = kind;
    });
  });
  P.graph->run();
}

void FmmEvaluator::outputs_at(std::span<const std::uint8_t> wanted) {
  Plan& P = *plan_;
  const std::size_t nt = P.tree.n_tgt();
  check_count("outputs_at", wanted.size(), nt, "masks");
  const auto& index = P.tree.self ? P.tree.src_index : P.tree.tgt_index;
  P.target_outputs.assign(nt, 0);
  for (std::size_t i = 0; i < nt; ++i)
    P.target_outputs[i] =
        wanted[static_cast<std::size_t>(index[i])] & (potential_output | gradient_output);
  P.leaf_outputs.assign(P.tree.cells.size(), 0);
  for (std::size_t c = 0; c < P.tree.cells.size(); ++c) {
    const fmm::Cell& cell = P.tree.cells[c];
    if (!cell.is_leaf() || cell.n_tgt() == 0) continue;
    const auto b = static_cast<std::size_t>(cell.tgt_begin);
    std::uint8_t& leaf = P.leaf_outputs[c];
    leaf = P.target_outputs[b];
    for (std::size_t i = b + 1; i < std::size_t(cell.tgt_end); ++i)
      if (P.target_outputs[i] != P.target_outputs[b]) leaf = Plan::mixed_outputs;
  }
}

void FmmEvaluator::strengths_at(std::span<const std::uint8_t> kinds) {
  Plan& P = *plan_;
  const std::size_t ns = P.tree.n_src();
  check_count("strengths_at", kinds.size(), ns, "masks");
  // The same declaration again (a solve switching its outputs) keeps what was found.
  if (P.declared && std::equal(kinds.begin(), kinds.end(), P.kinds.begin(), P.kinds.end())) return;
  const auto& index = P.tree.src_index;
  for (std::size_t i = 0; i < P.tree.group_of.size(); ++i)
    if (P.tree.group_of[i] >= 0 && (kinds[std::size_t(index[i])] & dipole_source))
      throw std::invalid_argument("fmm: source " + std::to_string(index[i]) +
                                  " lies on a circle, which carries charges only");
  P.kinds.assign(kinds.begin(), kinds.end());
  P.charge_slots.clear(), P.dipole_slots.clear();
  for (std::size_t i = 0; i < ns; ++i) {
    const std::uint8_t k = kinds[static_cast<std::size_t>(index[i])];
    if (k & charge_source) P.charge_slots.push_back(std::int32_t(i));
    if (k & dipole_source) P.dipole_slots.push_back(std::int32_t(i));
  }
  P.leaf_kinds.assign(P.tree.cells.size(), 0);
  for (std::size_t c = 0; c < P.tree.cells.size(); ++c) {
    const fmm::Cell& cell = P.tree.cells[c];
    if (!cell.is_leaf()) continue;
    std::uint8_t& leaf = P.leaf_kinds[c];
    for (auto i = static_cast<std::size_t>(cell.src_begin); i < std::size_t(cell.src_end); ++i)
      leaf |= kinds[static_cast<std::size_t>(index[i])] & (charge_source | dipole_source);
  }
  static_assert(charge_source == Plan::with_charge && dipole_source == Plan::with_dipole);
  P.forget_leaf_ranges();
  // The positions no longer declared hold zeros from now on.
  std::fill(P.charge.begin(), P.charge.end(), 0.0);
  std::fill(P.dipole_x.begin(), P.dipole_x.end(), 0.0);
  std::fill(P.dipole_y.begin(), P.dipole_y.end(), 0.0);
  P.declared = true;
}

void FmmEvaluator::potential_only_at(std::span<const std::uint8_t> wanted) {
  const std::size_t nt = plan_->tree.n_tgt();
  check_count("potential_only_at", wanted.size(), nt, "flags");
  std::vector<std::uint8_t> mask(nt);
  for (std::size_t i = 0; i < nt; ++i)
    mask[i] = gradient_output | (wanted[i] ? potential_output : 0);
  outputs_at(mask);
}

int FmmEvaluator::add_after(std::string name, std::function<void()> fn) {
  plan_->added.push_back({name, true, fn});
  return add_task(std::move(name), true, std::move(fn));
}

int FmmEvaluator::add_alongside(std::string name, std::function<void()> fn) {
  plan_->added.push_back({name, false, fn});
  return add_task(std::move(name), false, std::move(fn));
}

int FmmEvaluator::add_task(std::string name, bool after, std::function<void()> fn) {
  engine::TaskGraph& G = *plan_->graph;
  if (!after) return G.add(std::move(name), "alongside", 0, {}, {}, std::move(fn));
  const engine::FmmBlocks B(G);
  std::vector<engine::Block> reads;
  for (std::size_t g = 0; g < plan_->groups.groups.size(); ++g)
    reads.push_back(B.output(static_cast<std::int32_t>(g)));
  return G.add(std::move(name), "after", 0, reads, {}, std::move(fn));
}

std::size_t FmmEvaluator::n_sources() const {
  return plan_->tree.n_src();
}
std::size_t FmmEvaluator::n_targets() const {
  return plan_->tree.n_tgt();
}
const fmm::Parameters& FmmEvaluator::parameters() const {
  return plan_->prm;
}
const std::shared_ptr<engine::Scheduler>& FmmEvaluator::scheduler() const {
  return plan_->scheduler;
}
const fmm::Quadtree& FmmEvaluator::tree() const {
  return plan_->tree;
}
const fmm::InteractionLists& FmmEvaluator::lists() const {
  return plan_->lists;
}
FmmSetupTimes FmmEvaluator::setup_times() const {
  return plan_->times;
}
engine::TaskGraph& FmmEvaluator::graph() {
  return *plan_->graph;
}

}  // namespace mrf

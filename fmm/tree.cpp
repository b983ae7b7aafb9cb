#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/parallel_reduce.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <mrfluid/fmm/tree.hpp>
#include <stdexcept>
#include <string>
#include <utility>

namespace mrf::fmm {
namespace {

// Spreads the low 32 bits of v so that bit i lands on bit 2i (Morton interleave).
std::uint64_t spread_bits(std::uint64_t v) {
  v &= 0xffffffffULL;
  v = (v | (v << 16)) & 0x0000ffff0000ffffULL;
  v = (v | (v << 8)) & 0x00ff00ff00ff00ffULL;
  v = (v | (v << 4)) & 0x0f0f0f0f0f0f0f0fULL;
  v = (v | (v << 2)) & 0x3333333333333333ULL;
  v = (v | (v << 1)) & 0x5555555555555555ULL;
  return v;
}

std::uint64_t compact_bits(std::uint64_t v) {
  v &= 0x5555555555555555ULL;
  v = (v | (v >> 1)) & 0x3333333333333333ULL;
  v = (v | (v >> 2)) & 0x0f0f0f0f0f0f0f0fULL;
  v = (v | (v >> 4)) & 0x00ff00ff00ff00ffULL;
  v = (v | (v >> 8)) & 0x0000ffff0000ffffULL;
  v = (v | (v >> 16)) & 0x00000000ffffffffULL;
  return v;
}

double squared(double dx, double dy) {
  return dx * dx + dy * dy;
}

// Stable LSD radix sort of 64-bit keys with an index payload, 11 bits a pass. Chunk
// boundaries are fixed by n alone, so the work split, like the result, does not depend
// on the number of threads. Passes whose digit is the same for every key are skipped.
void radix_sort(std::vector<std::uint64_t>& key, std::vector<std::int32_t>& idx) {
  constexpr int bits = 8, buckets = 1 << bits;
  const std::size_t n = key.size();
  const std::size_t chunks = std::clamp<std::size_t>(n / 32768, 1, 64);
  const std::size_t len = (n + chunks - 1) / chunks;
  std::vector<std::uint64_t> key2(n);
  std::vector<std::int32_t> idx2(n);
  std::vector<std::size_t> count(chunks * buckets);
  for (int shift = 0; shift < 64; shift += bits) {
    std::fill(count.begin(), count.end(), 0);
    tbb::parallel_for(std::size_t{0}, chunks, [&](std::size_t c) {
      std::size_t* h = &count[c * buckets];
      for (std::size_t i = c * len; i < std::min(n, (c + 1) * len); ++i)
        ++h[(key[i] >> shift) & (buckets - 1)];
    });
    // Exclusive prefix in (digit, chunk) order: the position of each chunk's first key
    // of each digit.
    std::size_t total = 0, used = 0;
    for (int d = 0; d < buckets; ++d) {
      std::size_t in_digit = 0;
      for (std::size_t c = 0; c < chunks; ++c) {
        const std::size_t k = count[c * buckets + d];
        count[c * buckets + d] = total;
        total += k;
        in_digit += k;
      }
      used += in_digit > 0;
    }
    if (used <= 1) continue;  // every key has this digit: nothing moves
    tbb::parallel_for(std::size_t{0}, chunks, [&](std::size_t c) {
      std::size_t* pos = &count[c * buckets];
      for (std::size_t i = c * len; i < std::min(n, (c + 1) * len); ++i) {
        const std::size_t at = pos[(key[i] >> shift) & (buckets - 1)]++;
        key2[at] = key[i];
        idx2[at] = idx[i];
      }
    });
    key.swap(key2);
    idx.swap(idx2);
  }
}

struct Box {
  double xmin = std::numeric_limits<double>::infinity();
  double xmax = -std::numeric_limits<double>::infinity();
  double ymin = std::numeric_limits<double>::infinity();
  double ymax = -std::numeric_limits<double>::infinity();
  void add(const Box& o) {
    xmin = std::min(xmin, o.xmin);
    xmax = std::max(xmax, o.xmax);
    ymin = std::min(ymin, o.ymin);
    ymax = std::max(ymax, o.ymax);
  }
};

void check_finite(PointsView p, const char* what) {
  if (p.y.size() != p.x.size())
    throw std::invalid_argument(std::string("fmm: ") + what + " x and y have different lengths");
  const std::size_t bad = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, p.size(), 4096), p.size(),
      [&](const tbb::blocked_range<std::size_t>& r, std::size_t first) {
        for (std::size_t i = r.begin(); i < r.end() && i < first; ++i)
          if (!std::isfinite(p.x[i]) || !std::isfinite(p.y[i])) return i;
        return first;
      },
      [](std::size_t a, std::size_t b) { return std::min(a, b); });
  if (bad < p.size())
    throw std::invalid_argument(std::string("fmm: ") + what + " point " + std::to_string(bad) +
                                " has a non-finite coordinate (" + std::to_string(p.x[bad]) + ", " +
                                std::to_string(p.y[bad]) + ")");
}

Box bounding_box(PointsView p) {
  return tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, p.size(), 4096), Box{},
      [&](const tbb::blocked_range<std::size_t>& r, Box b) {
        for (std::size_t i = r.begin(); i < r.end(); ++i) {
          b.xmin = std::min(b.xmin, p.x[i]);
          b.xmax = std::max(b.xmax, p.x[i]);
          b.ymin = std::min(b.ymin, p.y[i]);
          b.ymax = std::max(b.ymax, p.y[i]);
        }
        return b;
      },
      [](Box a, const Box& b) {
        a.add(b);
        return a;
      });
}

struct Frame {
  double x0, y0, side;  // lower-left corner and side of the root square
};

// The points in tree order: (xs, ys)[i] = p[index[i]].
void gather_points(PointsView p, const std::vector<std::int32_t>& index, std::vector<double>& xs,
                   std::vector<double>& ys) {
  xs.resize(p.size());
  ys.resize(p.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, p.size(), 4096), [&](const auto& r) {
    for (std::size_t i = r.begin(); i < r.end(); ++i) {
      xs[i] = p.x[static_cast<std::size_t>(index[i])];
      ys[i] = p.y[static_cast<std::size_t>(index[i])];
    }
  });
}

// Sorts points by the Morton keys of `keys` (the points themselves, or their groups' key
// points; ties in input order); returns the keys in sorted order and fills the sorted
// coordinates of `p` and the permutation.
std::vector<std::uint64_t> sort_points(PointsView p, PointsView keys_at, const Frame& f,
                                       std::vector<double>& xs, std::vector<double>& ys,
                                       std::vector<std::int32_t>& index) {
  const std::size_t n = p.size();
  std::vector<std::uint64_t> keys(n);
  index.resize(n);
  const double scale = static_cast<double>(1ULL << max_tree_level) / f.side;
  const double top = static_cast<double>((1ULL << max_tree_level) - 1);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const auto& r) {
    for (std::size_t i = r.begin(); i < r.end(); ++i) {
      const double qx = std::clamp(std::floor((keys_at.x[i] - f.x0) * scale), 0.0, top);
      const double qy = std::clamp(std::floor((keys_at.y[i] - f.y0) * scale), 0.0, top);
      const auto ix = static_cast<std::uint64_t>(qx), iy = static_cast<std::uint64_t>(qy);
      keys[i] = spread_bits(ix) | (spread_bits(iy) << 1);
      index[i] = static_cast<std::int32_t>(i);
    }
  });
  radix_sort(keys, index);
  gather_points(p, index, xs, ys);
  return keys;
}

// First position in [begin, end) of `keys` whose key is >= k.
std::int32_t lower(const std::vector<std::uint64_t>& keys, std::int32_t begin, std::int32_t end,
                   std::uint64_t k) {
  return static_cast<std::int32_t>(std::lower_bound(keys.begin() + begin, keys.begin() + end, k) -
                                   keys.begin());
}

// Cell::src_reach: for a leaf the farthest zone of its groups from its centre, for a
// parent the bound through its children.
double group_reach(const Quadtree& t, const Cell& cell) {
  if (t.group_of.empty()) return 0;
  double reach = 0;
  if (cell.is_leaf()) {
    for (std::int32_t i = cell.src_begin; i < cell.src_end;) {
      const std::int32_t g = t.group_of[i];
      if (g < 0) {
        ++i;
        continue;
      }
      const TreeGroup& G = t.groups[g];
      reach = std::max(reach, std::hypot(G.x - cell.cx, G.y - cell.cy) + G.zone);
      i = G.src_end;
    }
    return reach;
  }
  for (std::int32_t k = cell.child_begin; k < cell.child_end; ++k) {
    const Cell& ch = t.cells[k];
    if (ch.src_reach > 0)
      reach = std::max(reach, std::hypot(ch.cx - cell.cx, ch.cy - cell.cy) + ch.src_reach);
  }
  return reach;
}

// The groups' key points and zones, checked and stored in tree order.
void set_group_keys(Quadtree& t, const SourceGroups& g) {
  if (g.x.size() != g.size() || g.y.size() != g.size() || g.zone.size() != g.size())
    throw std::invalid_argument("fmm: " + std::to_string(g.size()) +
                                " source groups need as many key points and zones");
  for (std::size_t k = 0; k < g.size(); ++k) {
    if (!std::isfinite(g.x[k]) || !std::isfinite(g.y[k]) || !(g.zone[k] >= 0))
      throw std::invalid_argument("fmm: source group " + std::to_string(k) +
                                  " has a non-finite key point or a zone that is not >= 0");
    t.groups[k].x = g.x[k], t.groups[k].y = g.y[k], t.groups[k].zone = g.zone[k];
  }
}

// Radii, bottom-up: exact for leaves, for a parent the tighter of the bound through its
// children and the half-diagonal of its square. The half-diagonal bounds only points
// inside the square, which build_quadtree puts there but move_points may not: a cell
// takes it only while all its points are inside (to 1e-12 of its side, rounding).
void set_radii(Quadtree& t) {
  const auto& tx = t.target_x();
  const auto& ty = t.target_y();
  std::vector<std::uint8_t> inside(t.cells.size(), 1);
  for (int level = t.levels() - 1; level >= 0; --level) {
    tbb::parallel_for(
        tbb::blocked_range<std::int32_t>(t.level_begin[level], t.level_begin[level + 1], 64),
        [&](const auto& r) {
          for (std::int32_t c = r.begin(); c < r.end(); ++c) {
            Cell& cell = t.cells[c];
            double rs = 0, rt = 0;
            if (cell.is_leaf()) {
              const double h = cell.half * (1 + 1e-12);
              bool in = true;
              auto add = [&](double x, double y, double& r2) {
                const double dx = x - cell.cx, dy = y - cell.cy;
                r2 = std::max(r2, squared(dx, dy));
                in = in && std::abs(dx) <= h && std::abs(dy) <= h;
              };
              for (std::int32_t i = cell.src_begin; i < cell.src_end; ++i)
                add(t.src_x[i], t.src_y[i], rs);
              for (std::int32_t i = cell.tgt_begin; i < cell.tgt_end; ++i) add(tx[i], ty[i], rt);
              rs = std::sqrt(rs);
              rt = std::sqrt(rt);
              inside[c] = in;
            } else {
              bool in = true;
              for (std::int32_t k = cell.child_begin; k < cell.child_end; ++k) {
                const Cell& ch = t.cells[k];
                const double d = std::sqrt(squared(ch.cx - cell.cx, ch.cy - cell.cy));
                if (ch.n_src() > 0) rs = std::max(rs, d + ch.src_radius);
                if (ch.n_tgt() > 0) rt = std::max(rt, d + ch.tgt_radius);
                in = in && inside[k];
              }
              if (in) {
                const double diag = cell.half * std::sqrt(2.0);
                rs = std::min(rs, diag);
                rt = std::min(rt, diag);
              }
              inside[c] = in;
            }
            cell.src_radius = rs;
            cell.tgt_radius = rt;
            cell.src_reach = group_reach(t, cell);
          }
        });
  }
}

}  // namespace

Quadtree build_quadtree(PointsView sources, PointsView targets, int leaf_size,
                        const SourceGroups& groups) {
  if (leaf_size < 1) throw std::invalid_argument("fmm: leaf_size must be at least 1");
  if (sources.size() > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max()) ||
      targets.size() > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max()))
    throw std::invalid_argument("fmm: more than 2^31 points");
  check_finite(sources, "source");
  check_finite(targets, "target");

  Quadtree t;
  t.self = targets.size() == 0;
  t.leaf_size = leaf_size;

  Box box = bounding_box(sources);
  if (!t.self) box.add(bounding_box(targets));
  Frame f{0.0, 0.0, 2.0};
  if (box.xmin <= box.xmax) {
    const double cx = 0.5 * (box.xmin + box.xmax), cy = 0.5 * (box.ymin + box.ymax);
    double side = std::max(box.xmax - box.xmin, box.ymax - box.ymin);
    // Pad so that every point quantises strictly inside; a degenerate box (one point,
    // or all coincident) gets a unit side scaled to the coordinates' magnitude.
    const double mag = std::max({std::abs(cx), std::abs(cy), 1e-300});
    if (side <= 1e-12 * mag) side = std::max(mag, 1.0);
    side *= 1.0 + 1e-9;
    f = {cx - 0.5 * side, cy - 0.5 * side, side};
  }

  // A group's sources sort by its key point: they share one Morton key.
  const std::size_t ng = groups.size();
  std::vector<double> kx, ky;
  PointsView source_keys = sources;
  if (ng > 0) {
    if (!t.self) throw std::invalid_argument("fmm: source groups need self-interaction");
    const auto& b = groups.begin;
    for (std::size_t k = 0; k < ng; ++k)
      if (b[k] > b[k + 1]) throw std::invalid_argument("fmm: source group offsets must ascend");
    if (b.back() > sources.size())
      throw std::invalid_argument("fmm: source groups reach past the " +
                                  std::to_string(sources.size()) + " sources");
    t.groups.resize(ng);
    set_group_keys(t, groups);
    kx.assign(sources.x.begin(), sources.x.end());
    ky.assign(sources.y.begin(), sources.y.end());
    for (std::size_t k = 0; k < ng; ++k)
      for (std::uint32_t i = b[k]; i < b[k + 1]; ++i) kx[i] = groups.x[k], ky[i] = groups.y[k];
    source_keys = {kx, ky};
  }
  const std::vector<std::uint64_t> skeys =
      sort_points(sources, source_keys, f, t.src_x, t.src_y, t.src_index);
  std::vector<std::uint64_t> tkeys;
  if (!t.self) tkeys = sort_points(targets, targets, f, t.tgt_x, t.tgt_y, t.tgt_index);
  if (ng > 0) {
    // Each source's group in tree order, and each group's (contiguous) run there.
    t.group_of.assign(t.src_x.size(), -1);
    for (auto& G : t.groups) G.src_begin = std::numeric_limits<std::int32_t>::max(), G.src_end = 0;
    for (std::size_t i = 0; i < t.src_x.size(); ++i) {
      const auto j = static_cast<std::uint32_t>(t.src_index[i]);
      const auto it = std::upper_bound(groups.begin.begin(), groups.begin.end(), j);
      const auto g = static_cast<std::int32_t>(it - groups.begin.begin()) - 1;
      if (g < 0 || std::size_t(g) >= ng || j >= groups.begin[std::size_t(g) + 1]) continue;
      t.group_of[i] = g;
      TreeGroup& G = t.groups[std::size_t(g)];
      G.src_begin = std::min(G.src_begin, std::int32_t(i));
      G.src_end = std::max(G.src_end, std::int32_t(i) + 1);
    }
    for (auto& G : t.groups)
      if (G.src_end == 0) G.src_begin = 0;  // an empty group
  }
  const std::vector<std::uint64_t>& tk = t.self ? skeys : tkeys;

  // Level-by-level construction. prefix[c] is the Morton prefix of cell c at its level.
  std::vector<std::uint64_t> prefix;
  Cell root;
  root.cx = f.x0 + 0.5 * f.side;
  root.cy = f.y0 + 0.5 * f.side;
  root.half = 0.5 * f.side;
  root.src_end = static_cast<std::int32_t>(t.src_x.size());
  root.tgt_end = static_cast<std::int32_t>(t.self ? t.src_x.size() : t.tgt_x.size());
  t.cells.push_back(root);
  prefix.push_back(0);
  t.level_begin = {0, 1};

  for (int level = 0; level < max_tree_level; ++level) {
    const std::int32_t b = t.level_begin[level], e = t.level_begin[level + 1];
    const int shift = 2 * (max_tree_level - level - 1);
    // Each cell's four quadrants: source and target boundaries (5 each).
    std::vector<std::array<std::int32_t, 10>> split(e - b);
    tbb::parallel_for(tbb::blocked_range<std::int32_t>(b, e, 64), [&](const auto& r) {
      for (std::int32_t c = r.begin(); c < r.end(); ++c) {
        const Cell& cell = t.cells[c];
        auto& s = split[c - b];
        s.fill(-1);
        if (cell.n_src() <= leaf_size && cell.n_tgt() <= leaf_size) continue;
        // With groups, one key point left (a group, and whatever coincides with its key)
        // cannot be split.
        if (ng > 0 && cell.n_src() > 0 && skeys[cell.src_begin] == skeys[cell.src_end - 1])
          continue;
        for (int q = 0; q <= 4; ++q) {
          const std::uint64_t k = ((prefix[c] << 2) + q) << shift;
          s[q] = q == 4 ? cell.src_end : lower(skeys, cell.src_begin, cell.src_end, k);
          s[5 + q] = q == 4 ? cell.tgt_end : lower(tk, cell.tgt_begin, cell.tgt_end, k);
        }
      }
    });
    bool any = false;
    for (std::int32_t c = b; c < e; ++c) {
      const auto& s = split[c - b];
      if (s[0] < 0) continue;
      t.cells[c].child_begin = static_cast<std::int32_t>(t.cells.size());
      for (int q = 0; q < 4; ++q) {
        if (s[q + 1] == s[q] && s[6 + q] == s[5 + q]) continue;  // empty quadrant
        const std::uint64_t p = (prefix[c] << 2) + q;
        Cell ch;
        ch.level = level + 1;
        ch.parent = c;
        ch.half = 0.5 * t.cells[c].half;
        const auto ix = static_cast<double>(compact_bits(p));
        const auto iy = static_cast<double>(compact_bits(p >> 1));
        ch.cx = f.x0 + (ix + 0.5) * 2.0 * ch.half;
        ch.cy = f.y0 + (iy + 0.5) * 2.0 * ch.half;
        ch.src_begin = s[q];
        ch.src_end = s[q + 1];
        ch.tgt_begin = s[5 + q];
        ch.tgt_end = s[6 + q];
        t.cells.push_back(ch);
        prefix.push_back(p);
        any = true;
      }
      t.cells[c].child_end = static_cast<std::int32_t>(t.cells.size());
    }
    if (!any) break;
    t.level_begin.push_back(static_cast<std::int32_t>(t.cells.size()));
  }

  set_radii(t);
  return t;
}

void move_points(Quadtree& t, PointsView sources, PointsView targets, const SourceGroups& groups) {
  if (groups.size() != t.groups.size())
    throw std::invalid_argument("fmm: move_points needs the tree's " +
                                std::to_string(t.groups.size()) + " source groups, got " +
                                std::to_string(groups.size()));
  if (sources.size() != t.n_src() || (!t.self && targets.size() != t.n_tgt()) ||
      (t.self && targets.size() != 0))
    throw std::invalid_argument("fmm: move_points needs the points the tree was built on, " +
                                std::to_string(t.n_src()) + " sources and " +
                                std::to_string(t.self ? 0 : t.n_tgt()) + " separate targets");
  check_finite(sources, "source");
  check_finite(targets, "target");
  gather_points(sources, t.src_index, t.src_x, t.src_y);
  if (!t.self) gather_points(targets, t.tgt_index, t.tgt_x, t.tgt_y);
  if (!t.groups.empty()) set_group_keys(t, groups);
  set_radii(t);
}

}  // namespace mrf::fmm

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/parallel_reduce.h>

#include <algorithm>
#include <cmath>
#include <mrfluid/bem/gmres.hpp>
#include <mrfluid/fmm/detail/clones.hpp>
#include <utility>

namespace mrf::bem {

double dot(std::span<const double> a, std::span<const double> b) {
  return tbb::parallel_deterministic_reduce(
      tbb::blocked_range<std::size_t>(0, a.size(), 4096), 0.0,
      [&](const tbb::blocked_range<std::size_t>& r, double s) {
        for (std::size_t i = r.begin(); i != r.end(); ++i) s += a[i] * b[i];
        return s;
      },
      [](double x, double y) { return x + y; });
}

double norm(std::span<const double> a) {
  return std::sqrt(dot(a, a));
}

namespace {

void axpy(double alpha, std::span<const double> x, std::span<double> y) {
  for (std::size_t i = 0; i < x.size(); ++i) y[i] += alpha * x[i];
}

// Rows per block of the Gram-Schmidt passes: a block of w and of every basis vector
// stays in cache while it is used, and the fixed blocking makes the sums independent
// of the thread count.
constexpr std::size_t gs_block = 2048;

}  // namespace

namespace {

using fmm::detail::lanes;
using fmm::detail::sum_lanes;
using fmm::detail::v8;

// out[i] = v_i . w over one block of rows, four columns against each load of w, in 8-lane
// accumulators: a plain loop is one scalar sum, which the compiler may not reorder and
// so runs at the adder's latency (Gram-Schmidt was 8 % of the 30 % case's dense phase).
// The order of the sums is fixed, whatever the thread count.
MRF_KERNEL_CLONES void block_dots(const double* const* v, std::size_t cols, const double* w,
                                  std::size_t len, double* out) {
  const std::size_t len8 = len - len % 8;
  std::size_t i = 0;
  for (; i + 4 <= cols; i += 4) {
    v8 a0 = {}, a1 = {}, a2 = {}, a3 = {};
    for (std::size_t r = 0; r < len8; r += 8) {
      const v8 x = lanes(w + r);
      a0 += lanes(v[i] + r) * x, a1 += lanes(v[i + 1] + r) * x;
      a2 += lanes(v[i + 2] + r) * x, a3 += lanes(v[i + 3] + r) * x;
    }
    out[i] = sum_lanes(a0), out[i + 1] = sum_lanes(a1);
    out[i + 2] = sum_lanes(a2), out[i + 3] = sum_lanes(a3);
  }
  for (; i < cols; ++i) {
    v8 a = {};
    for (std::size_t r = 0; r < len8; r += 8) a += lanes(v[i] + r) * lanes(w + r);
    out[i] = sum_lanes(a);
  }
  for (i = 0; i < cols; ++i)
    for (std::size_t r = len8; r < len; ++r) out[i] += v[i][r] * w[r];
}

// w -= sum_i c_i v_i over one block of rows, each 8 rows of w in a register across the
// columns (the order of the subtractions is the columns', as one column at a time).
MRF_KERNEL_CLONES void block_update(const double* const* v, std::size_t cols, const double* c,
                                    double* w, std::size_t len) {
  const std::size_t len8 = len - len % 8;
  for (std::size_t r = 0; r < len8; r += 8) {
    v8 x = lanes(w + r);
    for (std::size_t i = 0; i < cols; ++i) x -= c[i] * lanes(v[i] + r);
    lanes(w + r) = x;
  }
  for (std::size_t r = len8; r < len; ++r)
    for (std::size_t i = 0; i < cols; ++i) w[r] -= c[i] * v[i][r];
}

}  // namespace

// Classical Gram-Schmidt, repeated for the loss of orthogonality that
// high-contrast, near-contact systems provoke, is as orthogonal as modified
// Gram-Schmidt repeated and reads the basis in three sweeps per iteration instead of
// 4(k + 1) sweeps of dot products and updates, each a reduction of its own: the first
// pass's update of a block of rows and the second pass's dot products over it go
// together once the first pass's coefficients are summed, and so do the second update
// and the squares of the norm.
double orthogonalise(const std::vector<std::vector<double>>& V, int k, std::span<double> w,
                     std::span<double> h) {
  const std::size_t n = w.size(), blocks = (n + gs_block - 1) / gs_block;
  const std::size_t cols = std::size_t(k) + 1;
  std::vector<const double*> v(cols);
  for (std::size_t i = 0; i < cols; ++i) v[i] = V[i].data();
  std::vector<double> partial(blocks * (cols + 1)), c(cols), c_next(cols);
  // In block order whatever the thread count: deterministic sums.
  auto sum_blocks = [&](std::span<double> out, std::size_t count) {
    std::fill(out.begin(), out.end(), 0.0);
    for (std::size_t blk = 0; blk < blocks; ++blk)
      for (std::size_t i = 0; i < count; ++i) out[i] += partial[blk * (cols + 1) + i];
  };
  // body(rows of block b of every basis vector, b, its length, the block's partial sums)
  auto sweep = [&](auto&& body) {
    tbb::parallel_for(std::size_t{0}, blocks, [&](std::size_t blk) {
      const std::size_t b = blk * gs_block, len = std::min(n, b + gs_block) - b;
      // The block's rows of every basis vector, without a heap allocation per block.
      constexpr std::size_t on_stack = 64;
      const double* stack_rows[on_stack];
      std::vector<const double*> heap_rows(cols > on_stack ? cols : 0);
      const double** rows = cols > on_stack ? heap_rows.data() : stack_rows;
      for (std::size_t i = 0; i < cols; ++i) rows[i] = v[i] + b;
      body(rows, w.data() + b, len, &partial[blk * (cols + 1)]);
    });
  };
  sweep([&](const double* const* rows, double* x, std::size_t len, double* out) {
    block_dots(rows, cols, x, len, out);
  });
  sum_blocks(c, cols);
  sweep([&](const double* const* rows, double* x, std::size_t len, double* out) {
    block_update(rows, cols, c.data(), x, len);
    block_dots(rows, cols, x, len, out);
  });
  sum_blocks(c_next, cols);
  sweep([&](const double* const* rows, double* x, std::size_t len, double* out) {
    block_update(rows, cols, c_next.data(), x, len);
    const double* self = x;
    block_dots(&self, 1, x, len, out);
  });
  std::vector<double> squares(1);
  sum_blocks(squares, 1);
  for (std::size_t i = 0; i < cols; ++i) h[i] += c[i] + c_next[i];
  return std::sqrt(squares[0]);
}

namespace {

// The Krylov vectors and work vectors of a solve, kept per thread for the next one: a
// time step makes thousands of solves of the same size, and fresh vectors cost a
// zero-fill and the page faults of newly mapped memory on every Krylov vector (4-5 % of
// a solve). A solve takes the spare set and hands it back when done, so one started on
// the same thread meanwhile (a nested task of another run) finds none and allocates its
// own. Old contents are harmless: every vector is written before it is read.
struct Workspace {
  std::vector<std::vector<double>> V;
  std::vector<double> H, z, w;
};

Workspace& spare_workspace() {
  thread_local Workspace spare;
  return spare;
}

// n-vector from the spare set where it has one, without clearing what it held.
void take_vector(std::vector<std::vector<double>>& spare, std::vector<double>& v, std::size_t n) {
  if (!spare.empty()) {
    v = std::move(spare.back());
    spare.pop_back();
  }
  v.resize(n);
}

}  // namespace

GmresResult gmres(const LinearMap& A, const LinearMap& precondition, std::span<const double> b,
                  std::span<double> x, const GmresOptions& options) {
  return gmres([&](std::span<const double> in, std::span<double> out, double) { A(in, out); },
               precondition, b, x, options);
}

GmresResult gmres(const RelaxedMap& A, const LinearMap& precondition, std::span<const double> b,
                  std::span<double> x, const GmresOptions& options) {
  const std::size_t n = b.size();
  const int m = std::max(1, options.restart);
  GmresResult result;
  const double bnorm = norm(b);
  if (bnorm == 0) {
    std::fill(x.begin(), x.end(), 0.0);
    result.converged = true;
    return result;
  }
  // Krylov vectors grow on demand: most solves stop long before the restart length.
  Workspace ws = std::exchange(spare_workspace(), {});
  std::vector<std::vector<double>> spare = std::move(ws.V), V(1);
  auto next_vector = [&] {
    V.emplace_back();
    take_vector(spare, V.back(), n);
  };
  take_vector(spare, V[0], n);
  ws.z.resize(n);
  ws.w.resize(n);
  std::vector<double>&H = ws.H, &z = ws.z, &w = ws.w;
  std::vector<double> cs(m), sn(m), g(m + 1);
  auto h = [&](int i, int j) -> double& { return H[std::size_t(j) * (m + 1) + i]; };
  auto apply_M = [&](std::span<const double> in, std::span<double> out) {
    if (precondition)
      precondition(in, out);
    else
      std::copy(in.begin(), in.end(), out.begin());
  };
  auto residual = [&](std::span<double> r) {
    if (std::all_of(x.begin(), x.end(), [](double v) { return v == 0; })) {
      std::copy(b.begin(), b.end(), r.begin());
      return;
    }
    A(x, r, 1.0);
    ++result.products;
    for (std::size_t i = 0; i < n; ++i) r[i] = b[i] - r[i];
  };

  residual(V[0]);
  double beta = norm(V[0]);
  int false_convergences = 0;
  bool relax = options.relax;
  while (true) {
    if (beta / bnorm <= options.tolerance || result.iterations >= options.max_iterations) break;
    for (auto& v : V[0]) v /= beta;
    std::fill(g.begin(), g.end(), 0.0);
    g[0] = beta;
    int k = 0;
    for (; k < m && result.iterations < options.max_iterations; ++k) {
      if (V.size() < std::size_t(k) + 2) next_vector();
      if (H.size() < std::size_t(k + 1) * (m + 1)) H.resize(std::size_t(k + 1) * (m + 1));
      apply_M(V[k], z);
      // |g[k]| is the residual before this product (gmres.hpp).
      const double slack =
          relax ? 1.0 / (std::max(std::abs(g[k]) / bnorm, options.tolerance) * (k + 1)) : 1.0;
      result.slack.push_back(std::max(1.0, slack));
      A(z, V[k + 1], result.slack.back());
      ++result.products;
      std::span<double> column(&h(0, k), std::size_t(k) + 1);
      std::fill(column.begin(), column.end(), 0.0);  // a restart reuses H
      h(k + 1, k) = orthogonalise(V, k, V[k + 1], column);
      if (h(k + 1, k) > 0)
        for (auto& v : V[k + 1]) v /= h(k + 1, k);
      for (int i = 0; i < k; ++i) {  // previous Givens rotations
        const double t = cs[i] * h(i, k) + sn[i] * h(i + 1, k);
        h(i + 1, k) = -sn[i] * h(i, k) + cs[i] * h(i + 1, k);
        h(i, k) = t;
      }
      const double r = std::hypot(h(k, k), h(k + 1, k));
      cs[k] = h(k, k) / r, sn[k] = h(k + 1, k) / r;
      h(k, k) = r, h(k + 1, k) = 0;
      g[k + 1] = -sn[k] * g[k];
      g[k] = cs[k] * g[k];
      ++result.iterations;
      result.history.push_back(std::abs(g[k + 1]) / bnorm);
      if (std::abs(g[k + 1]) / bnorm <= options.tolerance) {
        ++k;
        break;
      }
    }
    // x += M^{-1} V_k y, with H y = g solved by back substitution.
    std::vector<double> y(k);
    for (int i = k - 1; i >= 0; --i) {
      double s = g[i];
      for (int j = i + 1; j < k; ++j) s -= h(i, j) * y[j];
      y[i] = s / h(i, i);
    }
    std::fill(w.begin(), w.end(), 0.0);
    for (int j = 0; j < k; ++j) axpy(y[j], V[j], w);
    apply_M(w, z);
    axpy(1.0, z, x);
    residual(V[0]);
    beta = norm(V[0]);
    // When the recurrence's estimate said converged but the true residual (held up by
    // the FMM's accuracy) does not follow, more restarts will not help beyond a couple.
    if (result.history.back() <= options.tolerance && beta / bnorm > options.tolerance) {
      relax = false;  // the relaxed products may be what holds it up
      if (++false_convergences > 2) break;
    }
  }
  result.residual = beta / bnorm;
  result.converged = result.residual <= options.tolerance;
  for (auto& v : V) spare.push_back(std::move(v));
  ws.V = std::move(spare);
  spare_workspace() = std::move(ws);
  return result;
}

}  // namespace mrf::bem

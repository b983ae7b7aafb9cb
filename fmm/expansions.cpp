#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <mrfluid/fmm/detail/clones.hpp>
#include <mrfluid/fmm/detail/scratch.hpp>
#include <mrfluid/fmm/expansions.hpp>
#include <numbers>
#include <type_traits>

namespace mrf::fmm {

namespace {

// out[k] = a[k] r^k, k = 0 .. p-1: the rescaling every translation starts with.
void times_powers(std::span<const complex> a, complex r, int p, complex* out) {
  complex pw = 1.0;
  for (int k = 0; k < p; ++k) {
    out[k] = a[k] * pw;
    pw *= r;
  }
}

}  // namespace

ExpansionTables::ExpansionTables(int order)
    : p(order), m2l(order * order, 0.0), m2m(order * order, 0.0), l2l(order * order, 0.0) {
  // Pascal's triangle up to row 2p.
  const int n = 2 * order + 1;
  std::vector<double> C(n * n, 0.0);
  for (int i = 0; i < n; ++i) {
    C[i * n] = 1;
    for (int j = 1; j <= i; ++j) C[i * n + j] = C[(i - 1) * n + j - 1] + C[(i - 1) * n + j];
  }
  auto binom = [&](int a, int b) { return (b < 0 || b > a) ? 0.0 : C[a * n + b]; };
  for (int l = 0; l < order; ++l)
    for (int k = 0; k < order; ++k) {
      if (k >= 1) m2l[l * order + k] = binom(l + k - 1, k - 1);
      if (k >= 1 && k <= l) m2m[l * order + k] = binom(l - 1, k - 1);
      if (k >= l) l2l[l * order + k] = binom(k, l);
    }
}

// Lemma 2.1: a_0 = sum c_j; a_k = sum [ -c_j (w_j - c)^k / k + d_j (w_j - c)^(k-1) ].
// In scaled form with rho = (w - c)/s: â_k = sum [ -c rho^k / k + (d/s) rho^(k-1) ].
// The sources of a batch advance their powers of rho side by side, so that the loop over
// them vectorises and each â_k is a sum across the batch (one source at a time, the
// recurrence in k was 10 % of a solve, scalar).
namespace {
template <bool charges, bool dipoles>
MRF_KERNEL_CLONES void p2m_batched(int p, const SourceBlock& src, double cx, double cy, double s,
                                   std::span<complex> a) {
  constexpr std::size_t batch = 64;
  alignas(64) double rr[batch], ri[batch], pr[batch], pi[batch], q[batch], dr[batch], di[batch];
  const double inv_s = 1.0 / s;
  for (std::size_t first = 0; first < src.x.size(); first += batch) {
    const std::size_t n = std::min(batch, src.x.size() - first);
    double a0 = 0;
    for (std::size_t j = 0; j < n; ++j) {
      rr[j] = (src.x[first + j] - cx) * inv_s;
      ri[j] = (src.y[first + j] - cy) * inv_s;
      pr[j] = 1.0;  // rho^(k-1)
      pi[j] = 0.0;
      q[j] = charges ? src.charge[first + j] : 0.0;
      dr[j] = dipoles ? src.dipole_x[first + j] * inv_s : 0.0;
      di[j] = dipoles ? src.dipole_y[first + j] * inv_s : 0.0;
      a0 += q[j];
    }
    a[0] += a0;
    for (int k = 1; k < p; ++k) {
      const double inv_k = 1.0 / k;
      double sr = 0, si = 0;
      for (std::size_t j = 0; j < n; ++j) {
        if constexpr (dipoles) {
          sr += dr[j] * pr[j] - di[j] * pi[j];
          si += dr[j] * pi[j] + di[j] * pr[j];
        }
        const double nr = pr[j] * rr[j] - pi[j] * ri[j];
        const double ni = pr[j] * ri[j] + pi[j] * rr[j];
        pr[j] = nr;
        pi[j] = ni;
        if constexpr (charges) {
          sr -= q[j] * inv_k * nr;
          si -= q[j] * inv_k * ni;
        }
      }
      a[k] += complex(sr, si);
    }
  }
}
}  // namespace

void p2m(const ExpansionTables& t, const SourceBlock& src, double cx, double cy, double s,
         std::span<complex> a) {
  const bool charges = !src.charge.empty(), dipoles = !src.dipole_x.empty();
  if (charges && dipoles)
    p2m_batched<true, true>(t.p, src, cx, cy, s, a);
  else if (charges)
    p2m_batched<true, false>(t.p, src, cx, cy, s, a);
  else if (dipoles)
    p2m_batched<false, true>(t.p, src, cx, cy, s, a);
}

// Lemma 2.2 with z0 = c_child - c_parent:
//   a'_l = -a_0 z0^l / l + sum_{k=1}^{l} a_k z0^(l-k) C(l-1, k-1);
// scaled: â'_l = (z0/s_P)^l [ -a_0/l + sum_k C(l-1,k-1) â_k (s_C/z0)^k ].
void m2m(const ExpansionTables& t, std::span<const complex> a, complex cc, double sc, complex cp,
         double sp, std::span<complex> out) {
  const int p = t.p;
  const complex z0 = cc - cp;
  const complex r = sc / z0, up = z0 / sp;
  detail::ComplexScratch<128> beta_scratch;
  complex* beta = beta_scratch.data();
  assert(p <= 128);
  times_powers(a, r, p, beta);
  out[0] += a[0];
  complex upl = 1.0;
  for (int l = 1; l < p; ++l) {
    upl *= up;
    complex sum = -a[0] / static_cast<double>(l);
    const double* row = &t.m2m[l * p];
    for (int k = 1; k <= l; ++k) sum += row[k] * beta[k];
    out[l] += upl * sum;
  }
}

// Lemma 2.3 with z0 = c_src - c_tgt:
//   b_0 = a_0 log(-z0) + sum_k a_k (-1/z0)^k,
//   b_l = -a_0 / (l z0^l) + z0^(-l) sum_k C(l+k-1, k-1) a_k (-1/z0)^k;
// scaled with alpha_k = â_k (-s_S/z0)^k: b̂_l = (s_T/z0)^l [ -a_0/l + sum_k C(..) alpha_k ].
void m2l(const ExpansionTables& t, std::span<const complex> a, complex cs, double ss, complex ct,
         double st, std::span<complex> b) {
  const int p = t.p;
  const complex z0 = cs - ct;
  const complex r = -ss / z0, down = st / z0;
  detail::ComplexScratch<128> alpha_scratch;
  complex* alpha = alpha_scratch.data();
  assert(p <= 128);
  times_powers(a, r, p, alpha);
  complex b0 = a[0].real() * std::log(-z0);
  for (int k = 1; k < p; ++k) b0 += alpha[k];
  b[0] += b0;
  complex dl = 1.0;
  for (int l = 1; l < p; ++l) {
    dl *= down;
    complex sum = -a[0] / static_cast<double>(l);
    const double* row = &t.m2l[l * p];
    for (int k = 1; k < p; ++k) sum += row[k] * alpha[k];
    b[l] += dl * sum;
  }
}

// m2l() for a batch of sources, every loop running across the batch so that it
// vectorises: with alpha_k of the batch's sources in the lanes of AR[k], AI[k] (real and
// imaginary parts), the sums sum_k C(l+k-1, k-1) alpha_k are the real product B = M A.
// Only Re b_0 matters (the potential is Re F and F' does not involve b_0), so the
// log term is a0 log|z0|.
namespace {

using detail::sum_lanes;
using detail::v8;

// f(std::integral_constant<int, NV>{}) for the vector count NV = ceil(n / 8), 1 <= NV <= Max:
// the batch kernels are compiled for each count.
template <int Max, int NV = 1, class F>
void with_vectors(std::size_t n, F&& f) {
  if constexpr (NV < Max)
    if (n > 8 * NV) return with_vectors<Max, NV + 1>(n, f);
  f(std::integral_constant<int, NV>{});
}

// One batch of up to 8 NV sources. Each row of B stays in 2 NV registers while k runs
// and is consumed at once (b_l += (s_T/z0)^l (B_l - a0/l), summed over the lanes): with
// B kept in memory, every multiply-add also loaded and stored its row, and the loop ran
// at the store port's pace (perf/RESULTS.md, "M2L rows in registers").
template <int NV>
MRF_KERNEL_CLONES void m2l_batch(const ExpansionTables& t, const M2LSource* sources, int n,
                                 complex ct, double st, complex* b) {
  const int p = t.p;
  constexpr int W = 8 * NV;
  alignas(64) double rr[W], ri[W], dr[W], di[W], a0[W], r2[W];
  alignas(64) v8 AR[128][NV], AI[128][NV];
  for (int j = 0; j < W; ++j) {
    const bool pad = j >= n;
    const complex z0 = pad ? complex(1, 0) : sources[j].centre - ct;
    const complex r = pad ? 0.0 : -sources[j].scale / z0, down = pad ? 0.0 : st / z0;
    rr[j] = r.real(), ri[j] = r.imag(), dr[j] = down.real(), di[j] = down.imag();
    a0[j] = pad ? 0.0 : sources[j].multipole[0].real();
    r2[j] = std::norm(z0);
  }
  // The logarithms in a loop of their own, which libmvec vectorises (one scalar log
  // per source was 2 % of a dynamics run).
  double b0 = 0;
  for (int j = 0; j < W; ++j) b0 += 0.5 * a0[j] * std::log(r2[j]);
  // alpha_k = â_k r^k, the multipoles transposed into lanes on the way.
  v8 vrr[NV], vri[NV], vdr[NV], vdi[NV], va0[NV], pr[NV], pi[NV];
  for (int v = 0; v < NV; ++v) {
    vrr[v] = detail::lanes(rr + 8 * v), vri[v] = detail::lanes(ri + 8 * v);
    vdr[v] = detail::lanes(dr + 8 * v), vdi[v] = detail::lanes(di + 8 * v);
    va0[v] = detail::lanes(a0 + 8 * v);
    pr[v] = vrr[v] * 0.0 + 1.0;
    pi[v] = vrr[v] * 0.0;
  }
  for (int k = 1; k < p; ++k)
    for (int v = 0; v < NV; ++v) {
      v8 mr = {}, mi = {};
      for (int i = 0; i < 8; ++i) {
        const int j = 8 * v + i;
        if (j < n) mr[i] = sources[j].multipole[k].real(), mi[i] = sources[j].multipole[k].imag();
      }
      const v8 qr = pr[v] * vrr[v] - pi[v] * vri[v];
      const v8 qi = pr[v] * vri[v] + pi[v] * vrr[v];
      pr[v] = qr, pi[v] = qi;
      AR[k][v] = mr * qr - mi * qi;
      AI[k][v] = mr * qi + mi * qr;
    }
  for (int v = 0; v < NV; ++v) pr[v] = vrr[v] * 0.0 + 1.0, pi[v] = vrr[v] * 0.0;
  for (int l = 0; l < p; ++l) {
    v8 br[NV] = {}, bi[NV] = {};
    const double* m = &t.m2l[l * p];
    for (int k = 1; k < p; ++k) {
      const double mk = m[k];
      for (int v = 0; v < NV; ++v) br[v] += mk * AR[k][v], bi[v] += mk * AI[k][v];
    }
    v8 sr = {}, si = {};
    if (l == 0) {
      for (int v = 0; v < NV; ++v) sr += br[v], si += bi[v];
    } else {
      const double inv_l = 1.0 / l;
      for (int v = 0; v < NV; ++v) {
        const v8 qr = pr[v] * vdr[v] - pi[v] * vdi[v];
        const v8 qi = pr[v] * vdi[v] + pi[v] * vdr[v];
        pr[v] = qr, pi[v] = qi;
        const v8 cr = br[v] - va0[v] * inv_l;
        sr += qr * cr - qi * bi[v];
        si += qr * bi[v] + qi * cr;
      }
    }
    b[l] += complex(sum_lanes(sr), sum_lanes(si));
  }
  b[0] += b0;
}

}  // namespace

void m2l_gather(const ExpansionTables& t, std::span<const M2LSource> sources, complex ct, double st,
                std::span<complex> b) {
  assert(t.p <= 128);
  constexpr std::size_t batch = 32;
  for (std::size_t first = 0; first < sources.size(); first += batch) {
    const int n = static_cast<int>(std::min<std::size_t>(batch, sources.size() - first));
    with_vectors<4>(n, [&](auto nv) {
      m2l_batch<decltype(nv)::value>(t, sources.data() + first, n, ct, st, b.data());
    });
  }
}

// Lemma 2.4 with z0 = c_child - c_parent: b'_l = sum_{k>=l} b_k C(k, l) z0^(k-l);
// scaled with gamma_k = b̂_k (z0/s_P)^k: b̂'_l = (s_C/z0)^l sum_{k>=l} C(k,l) gamma_k.
void l2l(const ExpansionTables& t, std::span<const complex> b, complex cp, double sp, complex cc,
         double sc, std::span<complex> out) {
  const int p = t.p;
  const complex z0 = cc - cp;
  const complex r = z0 / sp, down = sc / z0;
  detail::ComplexScratch<128> gamma_scratch;
  complex* gamma = gamma_scratch.data();
  assert(p <= 128);
  times_powers(b, r, p, gamma);
  complex dl = 1.0;
  for (int l = 0; l < p; ++l) {
    complex sum = 0;
    const double* row = &t.l2l[l * p];
    for (int k = l; k < p; ++k) sum += row[k] * gamma[k];
    out[l] += dl * sum;
    dl *= down;
  }
}

// F(z) = sum b̂_l rho^l, F'(z) = (1/s) sum l b̂_l rho^(l-1), rho = (z - c)/s (Horner),
// a batch of targets through each Horner step together, in registers: 8 NV targets'
// rho, F and F' stay there for all p steps (through arrays in memory, each step loaded and
// stored them all, and the loop ran at the load and store ports' pace).
namespace {
// With the potential, F and F' by one Horner each (F' reads F's running value); for the
// gradient alone, F' = sum_l (l + 1) b_(l+1) rho^l by one Horner on those coefficients
// (`b` then holds them): half the arithmetic, though the one chain's latency keeps the
// saving near a quarter at 1-5 vectors (perf/RESULTS.md).
template <int NV, bool Potential>
MRF_KERNEL_CLONES void l2p_batch(const complex* b, int p, double cx, double cy, double inv_s,
                                 const double* tx, const double* ty, std::size_t n, double* pot,
                                 double* gx, double* gy) {
  constexpr int W = 8 * NV;
  alignas(64) double x[W], y[W];
  for (int i = 0; i < W; ++i) {
    const std::size_t j = std::min<std::size_t>(i, n - 1);  // pad with the last
    x[i] = (tx[j] - cx) * inv_s, y[i] = (ty[j] - cy) * inv_s;
  }
  v8 rr[NV], ri[NV], fr[NV], fi[NV], dr[NV], di[NV];
  // The gradient alone: the derivative's coefficients, p - 1 of them, in fr, fi.
  const int top = Potential ? p - 1 : p - 2;
  for (int v = 0; v < NV; ++v) {
    std::memcpy(&rr[v], x + 8 * v, sizeof(v8));
    std::memcpy(&ri[v], y + 8 * v, sizeof(v8));
    fr[v] = rr[v] * 0.0 + b[top].real();
    fi[v] = rr[v] * 0.0 + b[top].imag();
    dr[v] = di[v] = rr[v] * 0.0;
  }
  for (int l = top - 1; l >= 0; --l) {
    const double br = b[l].real(), bi = b[l].imag();
    for (int v = 0; v < NV; ++v) {
      if constexpr (Potential) {
        const v8 ndr = dr[v] * rr[v] - di[v] * ri[v] + fr[v];
        const v8 ndi = dr[v] * ri[v] + di[v] * rr[v] + fi[v];
        dr[v] = ndr, di[v] = ndi;
      }
      const v8 nfr = fr[v] * rr[v] - fi[v] * ri[v] + br;
      const v8 nfi = fr[v] * ri[v] + fi[v] * rr[v] + bi;
      fr[v] = nfr, fi[v] = nfi;
    }
  }
  alignas(64) double u[W];
  for (int v = 0; v < NV; ++v) {
    if constexpr (Potential) {
      std::memcpy(u + 8 * v, &fr[v], sizeof(v8));
      std::memcpy(x + 8 * v, &dr[v], sizeof(v8));
      std::memcpy(y + 8 * v, &di[v], sizeof(v8));
    } else {
      std::memcpy(x + 8 * v, &fr[v], sizeof(v8));
      std::memcpy(y + 8 * v, &fi[v], sizeof(v8));
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    if constexpr (Potential) pot[i] += u[i];
    gx[i] += x[i] * inv_s;
    gy[i] -= y[i] * inv_s;
  }
}
}  // namespace

void l2p(const ExpansionTables& t, std::span<const complex> b, double cx, double cy, double s,
         std::span<const double> tx, std::span<const double> ty, std::span<double> pot,
         std::span<double> gx, std::span<double> gy) {
  constexpr std::size_t batch = 40;
  const int p = t.p;
  const double inv_s = 1.0 / s;
  const bool potential = !pot.empty();
  detail::ComplexScratch<128> scratch;  // (l + 1) b_(l+1), for the gradient alone
  complex* derivative = scratch.data();
  assert(p <= 128);
  if (!potential) {
    if (p < 2) return;  // a constant: no gradient
    for (int l = 0; l + 1 < p; ++l)
      derivative[l] = double(l + 1) * b[static_cast<std::size_t>(l + 1)];
  }
  for (std::size_t first = 0; first < tx.size(); first += batch) {
    const std::size_t n = std::min(batch, tx.size() - first);
    with_vectors<5>(n, [&](auto nv) {
      constexpr int NV = decltype(nv)::value;
      if (potential)
        l2p_batch<NV, true>(b.data(), p, cx, cy, inv_s, tx.data() + first, ty.data() + first, n,
                            pot.data() + first, gx.data() + first, gy.data() + first);
      else
        l2p_batch<NV, false>(derivative, p, cx, cy, inv_s, tx.data() + first, ty.data() + first, n,
                             nullptr, gx.data() + first, gy.data() + first);
    });
  }
}

CircleTable::CircleTable(int n_, int terms_)
    : n(n_), terms(terms_), re(std::size_t(n_) * terms_), im(std::size_t(n_) * terms_) {
  for (int k = 0; k < terms; ++k)
    for (int j = 0; j < n; ++j) {
      // The angle reduced to one turn first: jk up to 5e5 would lose digits in 2 pi jk/n.
      const double a = 2 * std::numbers::pi * double((std::int64_t(j) * k) % n) / n;
      re[std::size_t(k) * n + j] = std::cos(a), im[std::size_t(k) * n + j] = std::sin(a);
    }
}

MRF_KERNEL_CLONES void circle_p2m(const CircleTable& t, std::span<const double> q, double theta0,
                                  std::span<complex> a) {
  const int n = t.n;
  assert(q.size() == std::size_t(n) && a.size() >= std::size_t(t.terms));
  const double* __restrict qs = q.data();
  const complex turn = std::polar(1.0, theta0);
  complex rot = 1.0;  // e^{ik theta0}
  for (int k = 0; k < t.terms; ++k) {
    const double* __restrict c = t.re.data() + std::size_t(k) * n;
    const double* __restrict s = t.im.data() + std::size_t(k) * n;
    double sr = 0, si = 0;
#pragma omp simd reduction(+ : sr, si)
    for (int j = 0; j < n; ++j) sr += qs[j] * c[j], si += qs[j] * s[j];
    a[std::size_t(k)] = k == 0 ? complex(sr, 0.0) : -(1.0 / k) * rot * complex(sr, si);
    rot *= turn;
  }
}

// The multipole's series in zeta = s / (z - c), as l2p's in rho: F' = (zeta / s) (a_0 -
// zeta Q(zeta)) with Q = sum_{k>=1} k â_k zeta^(k-1), and for the potential G = zeta H,
// H = sum_{k>=1} â_k zeta^(k-1), beside it. NV vectors of 8 targets advance their chains
// side by side, so that the multiply-adds do not wait on one another.
namespace {
template <int NV, bool Potential>
MRF_KERNEL_CLONES void m2p_batch(const complex* a, const complex* ka, int terms, double cx,
                                 double cy, double s, const double* tx, const double* ty,
                                 std::size_t n, double* pot, double* gx, double* gy) {
  constexpr int W = 8 * NV;
  alignas(64) double x[W], y[W], lg[W];
  for (int i = 0; i < W; ++i) {
    const std::size_t j = std::min<std::size_t>(i, n - 1);  // pad with the last
    const double ex = tx[j] - cx, ey = ty[j] - cy, r2 = ex * ex + ey * ey;
    x[i] = s * ex / r2, y[i] = -s * ey / r2;  // zeta
    if constexpr (Potential) lg[i] = r2;
  }
  if constexpr (Potential) {
#pragma omp simd
    for (int i = 0; i < W; ++i) lg[i] = 0.5 * std::log(lg[i]);  // log |z - c|
  }
  v8 zr[NV], zi[NV], qr[NV], qi[NV], hr[NV], hi[NV];
  const int top = terms - 1;  // Q's and H's highest coefficient: k = terms - 1
  for (int v = 0; v < NV; ++v) {
    std::memcpy(&zr[v], x + 8 * v, sizeof(v8));
    std::memcpy(&zi[v], y + 8 * v, sizeof(v8));
    qr[v] = zr[v] * 0.0 + (top >= 1 ? ka[top].real() : 0.0);
    qi[v] = zr[v] * 0.0 + (top >= 1 ? ka[top].imag() : 0.0);
    hr[v] = zr[v] * 0.0 + (top >= 1 ? a[top].real() : 0.0);
    hi[v] = zr[v] * 0.0 + (top >= 1 ? a[top].imag() : 0.0);
  }
  for (int k = top - 1; k >= 1; --k) {
    const double kr = ka[k].real(), ki = ka[k].imag(), ar = a[k].real(), ai = a[k].imag();
    for (int v = 0; v < NV; ++v) {
      const v8 nqr = qr[v] * zr[v] - qi[v] * zi[v] + kr;
      qi[v] = qr[v] * zi[v] + qi[v] * zr[v] + ki;
      qr[v] = nqr;
      if constexpr (Potential) {
        const v8 nhr = hr[v] * zr[v] - hi[v] * zi[v] + ar;
        hi[v] = hr[v] * zi[v] + hi[v] * zr[v] + ai;
        hr[v] = nhr;
      }
    }
  }
  const double a0 = a[0].real(), inv_s = 1.0 / s;
  alignas(64) double fr[W], fi[W], u[W];
  for (int v = 0; v < NV; ++v) {
    // D = a_0 - zeta Q, F' = zeta D / s.
    const v8 dr = a0 - (zr[v] * qr[v] - zi[v] * qi[v]), di = -(zr[v] * qi[v] + zi[v] * qr[v]);
    const v8 gr = (zr[v] * dr - zi[v] * di) * inv_s, gi = (zr[v] * di + zi[v] * dr) * inv_s;
    std::memcpy(fr + 8 * v, &gr, sizeof(v8));
    std::memcpy(fi + 8 * v, &gi, sizeof(v8));
    if constexpr (Potential) {
      const v8 re = zr[v] * hr[v] - zi[v] * hi[v];  // Re(zeta H)
      std::memcpy(u + 8 * v, &re, sizeof(v8));
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    if constexpr (Potential) pot[i] += a0 * lg[i] + u[i];
    gx[i] += fr[i];
    gy[i] -= fi[i];  // grad = conj(F')
  }
}
}  // namespace

void m2p(const ExpansionTables& t, std::span<const complex> a, int terms, double cx, double cy,
         double s, std::span<const double> tx, std::span<const double> ty, std::span<double> pot,
         std::span<double> gx, std::span<double> gy) {
  // Batches of at most 32 targets, as even as whole vectors allow: 72 targets as three of
  // 24 (three chains each) rather than 32, 32 and 8, whose single chain waits on its own
  // multiply-adds (a fifth of the series' time in the 30 % case's profile).
  const std::size_t vectors = (tx.size() + 7) / 8, batches = (vectors + 3) / 4;
  const std::size_t batch = batches ? 8 * ((vectors + batches - 1) / batches) : 8;
  terms = std::clamp(terms, 1, t.p);
  // a_0 is the sources' total charge, real (p2m), so Re(a_0 log(z - c)) = a_0 log|z - c|.
  detail::ComplexScratch<512> scratch;  // k â_k
  complex* ka = scratch.data();
  assert(terms <= 512);
  for (int k = 0; k < terms; ++k) ka[k] = double(k) * a[static_cast<std::size_t>(k)];
  const bool potential = !pot.empty();
  for (std::size_t first = 0; first < tx.size(); first += batch) {
    const std::size_t n = std::min(batch, tx.size() - first);
    with_vectors<4>(n, [&](auto nv) {
      constexpr int NV = decltype(nv)::value;
      if (potential)
        m2p_batch<NV, true>(a.data(), ka, terms, cx, cy, s, tx.data() + first, ty.data() + first, n,
                            pot.data() + first, gx.data() + first, gy.data() + first);
      else
        m2p_batch<NV, false>(a.data(), ka, terms, cx, cy, s, tx.data() + first, ty.data() + first,
                             n, nullptr, gx.data() + first, gy.data() + first);
    });
  }
}

}  // namespace mrf::fmm

#include <algorithm>
#include <cassert>
#include <cmath>
#include <mrfluid/fmm/detail/clones.hpp>
#include <mrfluid/fmm/expansions.hpp>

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
  complex beta[128];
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
  complex alpha[128];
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
// vectorises: with alpha_k of source j stored as A[k][j] (real) and A[k][n + j]
// (imaginary), the sums sum_k C(l+k-1, k-1) alpha_k are the real product B = M A.
// Only Re b_0 matters (the potential is Re F and F' does not involve b_0), so the
// log term is a0 log|z0|.
MRF_KERNEL_CLONES void m2l_gather(const ExpansionTables& t, std::span<const M2LSource> sources,
                                  complex ct, double st, std::span<complex> b) {
  constexpr int batch = 32;
  const int p = t.p;
  assert(p <= 128);
  alignas(64) double MR[128][batch], MI[128][batch];  // multipoles, transposed
  alignas(64) double A[128][2 * batch], B[128][2 * batch];
  alignas(64) double rr[batch], ri[batch], dr[batch], di[batch], a0[batch];
  alignas(64) double pr[batch], pi[batch], r2[batch];
  double b0 = 0;
  for (std::size_t first = 0; first < sources.size(); first += batch) {
    const int n = static_cast<int>(std::min<std::size_t>(batch, sources.size() - first));
    for (int j = 0; j < n; ++j) {
      const M2LSource& src = sources[first + j];
      const complex z0 = src.centre - ct;
      const complex r = -src.scale / z0, down = st / z0;
      rr[j] = r.real();
      ri[j] = r.imag();
      dr[j] = down.real();
      di[j] = down.imag();
      a0[j] = src.multipole[0].real();
      r2[j] = std::norm(z0);
      for (int k = 1; k < p; ++k) {
        MR[k][j] = src.multipole[k].real();
        MI[k][j] = src.multipole[k].imag();
      }
    }
    // The logarithms in a loop of their own, which libmvec vectorises (one scalar log
    // per source was 2 % of a dynamics run).
    for (int j = 0; j < n; ++j) b0 += 0.5 * a0[j] * std::log(r2[j]);
    // alpha_k = â_k r^k
    for (int j = 0; j < n; ++j) {
      pr[j] = 1.0;
      pi[j] = 0.0;
    }
    for (int k = 1; k < p; ++k) {
      double* __restrict ar = A[k];
      double* __restrict ai = A[k] + n;
      for (int j = 0; j < n; ++j) {
        const double qr = pr[j] * rr[j] - pi[j] * ri[j];
        const double qi = pr[j] * ri[j] + pi[j] * rr[j];
        pr[j] = qr;
        pi[j] = qi;
        ar[j] = MR[k][j] * qr - MI[k][j] * qi;
        ai[j] = MR[k][j] * qi + MI[k][j] * qr;
      }
    }
    // B = M A
    const int w = 2 * n;
    for (int l = 0; l < p; ++l) {
      double* __restrict row = B[l];
      for (int i = 0; i < w; ++i) row[i] = 0.0;
      const double* m = &t.m2l[l * p];
      for (int k = 1; k < p; ++k) {
        const double mk = m[k];
        const double* __restrict a = A[k];
        for (int i = 0; i < w; ++i) row[i] += mk * a[i];
      }
    }
    // b_l += (s_T/z0)^l (B_l - a0/l), summed over the batch
    double sr = 0, si = 0;
    for (int j = 0; j < n; ++j) {
      sr += B[0][j];
      si += B[0][n + j];
      pr[j] = 1.0;
      pi[j] = 0.0;
    }
    b[0] += complex(sr, si);
    for (int l = 1; l < p; ++l) {
      const double inv_l = 1.0 / l;
      sr = 0;
      si = 0;
      for (int j = 0; j < n; ++j) {
        const double qr = pr[j] * dr[j] - pi[j] * di[j];
        const double qi = pr[j] * di[j] + pi[j] * dr[j];
        pr[j] = qr;
        pi[j] = qi;
        const double br = B[l][j] - a0[j] * inv_l, bi = B[l][n + j];
        sr += qr * br - qi * bi;
        si += qr * bi + qi * br;
      }
      b[l] += complex(sr, si);
    }
  }
  b[0] += b0;
}

// Lemma 2.4 with z0 = c_child - c_parent: b'_l = sum_{k>=l} b_k C(k, l) z0^(k-l);
// scaled with gamma_k = b̂_k (z0/s_P)^k: b̂'_l = (s_C/z0)^l sum_{k>=l} C(k,l) gamma_k.
void l2l(const ExpansionTables& t, std::span<const complex> b, complex cp, double sp, complex cc,
         double sc, std::span<complex> out) {
  const int p = t.p;
  const complex z0 = cc - cp;
  const complex r = z0 / sp, down = sc / z0;
  complex gamma[128];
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
// a batch of targets through each Horner step together so that the loop vectorises.
MRF_KERNEL_CLONES void l2p(const ExpansionTables& t, std::span<const complex> b, double cx,
                           double cy, double s, std::span<const double> tx,
                           std::span<const double> ty, std::span<double> pot, std::span<double> gx,
                           std::span<double> gy) {
  constexpr std::size_t batch = 64;
  alignas(64) double rr[batch], ri[batch], fr[batch], fi[batch], dr[batch], di[batch];
  const int p = t.p;
  const double inv_s = 1.0 / s;
  for (std::size_t first = 0; first < tx.size(); first += batch) {
    const std::size_t n = std::min(batch, tx.size() - first);
    for (std::size_t i = 0; i < n; ++i) {
      rr[i] = (tx[first + i] - cx) * inv_s;
      ri[i] = (ty[first + i] - cy) * inv_s;
      fr[i] = b[p - 1].real();
      fi[i] = b[p - 1].imag();
      dr[i] = 0.0;
      di[i] = 0.0;
    }
    for (int l = p - 2; l >= 0; --l) {
      const double br = b[l].real(), bi = b[l].imag();
      for (std::size_t i = 0; i < n; ++i) {
        const double ndr = dr[i] * rr[i] - di[i] * ri[i] + fr[i];
        const double ndi = dr[i] * ri[i] + di[i] * rr[i] + fi[i];
        const double nfr = fr[i] * rr[i] - fi[i] * ri[i] + br;
        const double nfi = fr[i] * ri[i] + fi[i] * rr[i] + bi;
        dr[i] = ndr;
        di[i] = ndi;
        fr[i] = nfr;
        fi[i] = nfi;
      }
    }
    for (std::size_t i = 0; i < n; ++i) {
      pot[first + i] += fr[i];
      gx[first + i] += dr[i] * inv_s;
      gy[first + i] -= di[i] * inv_s;
    }
  }
}

}  // namespace mrf::fmm

#include <algorithm>
#include <cmath>
#include <mrfluid/bem/gauss_legendre.hpp>
#include <mrfluid/bem/layer_weights.hpp>
#include <mrfluid/fmm/detail/clones.hpp>
#include <numbers>
#include <stdexcept>
#include <vector>

namespace mrf::bem {
namespace {

constexpr double inv_2pi = 0.5 / std::numbers::pi;
constexpr int max_q = 64;

// \int_{th1}^{th2} log|z - c - R e^{i theta}| R d theta, subdividing until each piece is
// shorter than half its distance to z, where 16 Gauss points are exact to rounding.
double arc_log_integral(complex d, double R, double th1, double th2, int depth) {
  static const GaussLegendre g16 = gauss_legendre(16);
  const double mid = 0.5 * (th1 + th2), half = 0.5 * (th2 - th1);
  const double dist = std::abs(d - std::polar(R, mid));
  if (depth < 40 && 2 * R * half > 0.5 * dist)
    return arc_log_integral(d, R, th1, mid, depth + 1) +
           arc_log_integral(d, R, mid, th2, depth + 1);
  double s = 0;
  for (int i = 0; i < 16; ++i)
    s += g16.w[i] * std::log(std::abs(d - std::polar(R, mid + half * g16.t[i])));
  return s * half * R;
}

}  // namespace

double bernstein_rho(complex u) {
  const complex s = std::sqrt(u - 1.0) * std::sqrt(u + 1.0);
  return std::max(std::abs(u + s), std::abs(u - s));
}

void arc_weights(complex c, double R, double th1, double th2, complex z, double* pot,
                 complex& grad) {
  const complex d = z - c;
  const complex z1 = std::polar(1.0, th1), z2 = std::polar(1.0, th2);
  // \int R d theta / (d - R zeta) = (R / (i d)) [i (th2 - th1) - log((d - R z2)/(d - R z1))];
  // the ratio's argument stays within (-pi, pi) for targets off the arc.
  const complex I =
      R / (complex(0, 1) * d) * (complex(0, th2 - th1) - std::log((d - R * z2) / (d - R * z1)));
  grad = std::conj(inv_2pi * I);
  if (pot) *pot = inv_2pi * arc_log_integral(d, R, th1, th2, 0);
}

namespace {

// The Legendre coefficients a_jk = (k + 1/2) w_j P_k(t_j) of the Lagrange basis of the
// q-point Gauss rule (discrete orthogonality), the same for every panel: tabulated once
// per q, row j. Null if (t, w) is not the rule gauss_legendre(q) makes.
const double* lagrange_legendre(std::span<const double> t, std::span<const double> w) {
  static const std::vector<std::vector<double>> table = [] {
    std::vector<std::vector<double>> all(max_q + 1);
    for (int q = 1; q <= max_q; ++q) {
      const GaussLegendre rule = gauss_legendre(q);
      all[q].resize(std::size_t(q) * std::size_t(q) + 2);
      double* a = all[q].data();
      for (int j = 0; j < q; ++j) {
        legendre_values(rule.t[j], q, a + j * q);
        for (int k = 0; k < q; ++k) a[j * q + k] *= 0.5 * (2 * k + 1) * rule.w[j];
      }
      a[q * q] = rule.t.front(), a[q * q + 1] = rule.w.front();  // to recognise the rule
    }
    return all;
  }();
  const std::size_t q = t.size();
  const std::vector<double>& a = table[q];
  return a[q * q] == t.front() && a[q * q + 1] == w.front() ? a.data() : nullptr;
}

}  // namespace

void segment_weights(complex a, complex b, std::span<const double> t, std::span<const double> w,
                     Layer layer, complex z, int on_node, std::span<double> pot,
                     std::span<complex> grad) {
  const int q = static_cast<int>(t.size());
  if (q < 1 || q > max_q) throw std::invalid_argument("segment_weights: 1 <= q <= 64");
  const complex h = 0.5 * (b - a), mid = 0.5 * (a + b);
  const double L = std::abs(h);
  // u: the target in the panel's own coordinate, the panel being [-1, 1].
  const complex u = on_node >= 0 ? complex(t[on_node], 0) : (z - mid) / h;

  // Q_k(u) = \int_{-1}^1 P_k(s) / (u - s) ds and its u-derivative, k = 0..q.
  complex Q[max_q + 2], dQ[max_q + 2];
  if (on_node >= 0) {
    const double x = u.real();  // principal value on the panel itself
    Q[0] = std::log((1 + x) / (1 - x));
    dQ[0] = 1 / (x + 1) - 1 / (x - 1);
  } else {
    Q[0] = std::log(u + 1.0) - std::log(u - 1.0);
    dQ[0] = 1.0 / (u + 1.0) - 1.0 / (u - 1.0);
  }
  if (on_node < 0 && bernstein_rho(u) > 1.5) {
    // Further out the forward recurrence loses ~rho^k digits; a 64-point Gauss rule is
    // exact to rounding there (its error ~rho^{-128}).
    static const GaussLegendre g64 = gauss_legendre(64);
    static const std::vector<double> P64 = [] {  // P_k(t_i), k < max_q + 2, row i
      std::vector<double> table(64 * (max_q + 2));
      for (int i = 0; i < 64; ++i) legendre_values(g64.t[i], max_q + 2, &table[i * (max_q + 2)]);
      return table;
    }();
    for (int k = 1; k <= q + 1; ++k) Q[k] = dQ[k] = 0;
    for (int i = 0; i < 64; ++i) {
      const double* P = &P64[i * (max_q + 2)];
      const complex inv = 1.0 / (u - g64.t[i]);
      for (int k = 1; k <= q + 1; ++k) {
        Q[k] += g64.w[i] * P[k] * inv;
        dQ[k] -= g64.w[i] * P[k] * inv * inv;
      }
    }
  } else {
    for (int k = 0; k <= q; ++k) {
      const complex ints = k == 0 ? 2.0 : 0.0;  // \int P_k
      Q[k + 1] = (double(2 * k + 1) * (u * Q[k] - ints) - double(k) * (k ? Q[k - 1] : 0.0)) /
                 double(k + 1);
      dQ[k + 1] = (double(2 * k + 1) * (Q[k] + u * dQ[k]) - double(k) * (k ? dQ[k - 1] : 0.0)) /
                  double(k + 1);
    }
  }
  // Re \int P_k(s) log(u - s) ds: closed form for k = 0, Legendre identities above.
  double logint[max_q + 1];
  {
    const complex up = u + 1.0, um = u - 1.0;
    logint[0] = (up * std::log(up)).real() - (um * std::log(um)).real() - 2;
    if (on_node >= 0) {
      const double x = u.real();
      logint[0] = (x + 1) * std::log(x + 1) - (x - 1) * std::log(1 - x) - 2;
    }
    for (int k = 1; k < q; ++k) logint[k] = (Q[k + 1] - Q[k - 1]).real() / (2 * k + 1);
  }

  double P[max_q];
  const double* coefficients = lagrange_legendre(t, w);
  const complex nu = complex(0, -1) * h / L;
  for (int j = 0; j < q; ++j) {
    const double* A = coefficients ? coefficients + j * q : P;
    if (!coefficients) {
      legendre_values(t[j], q, P);
      for (int k = 0; k < q; ++k) P[k] *= 0.5 * (2 * k + 1) * w[j];
    }
    complex sQ = 0, sdQ = 0;
    double sL = 0;
    for (int k = 0; k < q; ++k) {
      const double ak = A[k];  // Legendre coefficient of the Lagrange basis function e_j
      sQ += ak * Q[k];
      sdQ += ak * dQ[k];
      sL += ak * logint[k];
    }
    if (layer == Layer::single) {
      if (!pot.empty()) pot[j] = inv_2pi * L * (std::log(L) * w[j] + sL);
      if (!grad.empty()) grad[j] = std::conj(inv_2pi * (L / h) * sQ);
    } else {
      if (!pot.empty()) pot[j] = -inv_2pi * sQ.imag();
      if (!grad.empty()) grad[j] = std::conj(-inv_2pi * nu * (L / (h * h)) * sdQ);
    }
  }
}

void circle_weights(complex c, double R, double theta0, int n, complex z, int on_node,
                    std::span<double> pot, std::span<complex> grad, std::span<const complex> unit) {
  if (n < 2 || n % 2) throw std::invalid_argument("circle_weights: n must be even and >= 2");
  if (!unit.empty() && unit.size() != std::size_t(n))
    throw std::invalid_argument("circle_weights: unit has the wrong size");
  const int M = n / 2;
  const complex dz = z - c;
  const bool exterior = on_node >= 0 || std::abs(dz) >= R;
  const double step = 2 * std::numbers::pi / n;
  auto direction = [&](int j) {
    return unit.empty() ? std::polar(1.0, theta0 + step * j) : unit[std::size_t(j)];
  };
  const complex zeta = on_node >= 0 ? std::conj(direction(on_node)) : R / dz;
  const double logr = on_node >= 0 ? std::log(R) : std::log(std::abs(dz));
  const complex zeta_theta0_M = exterior ? std::pow(zeta * std::polar(1.0, theta0), M) : 0.0;
  if (exterior && !pot.empty()) {
    // Each node's interpolating trigonometric polynomial has coefficients
    // a_m = e^{-i m th} / n (|m| < M), half that at the Nyquist mode |m| = M, so the
    // potential is R/n (log r - sum_m a_m Re s^m / m) with s = zeta e^{i th}. The loop over
    // the nodes is the inner one: their powers are independent recurrences, which
    // vectorise, where one node's chain of M complex products waits on each product (a
    // wall node's weights near a chain's end particle were 4 % of the seed's 10 % case).
    thread_local std::vector<double> buffer;
    buffer.resize(5 * std::size_t(n));
    double* __restrict sr = buffer.data();
    double* __restrict si = sr + n;
    double* __restrict pr = si + n;
    double* __restrict pi = pr + n;
    double* __restrict sum_log = pi + n;
    for (int j = 0; j < n; ++j) {
      const complex s = zeta * direction(j);
      sr[j] = s.real(), si[j] = s.imag();
      pr[j] = 1, pi[j] = 0, sum_log[j] = 0;
    }
    for (int m = 1; m <= M; ++m) {
      const double cm = m == M ? 0.5 : 1.0;
      for (int j = 0; j < n; ++j) {
        const double re = pr[j] * sr[j] - pi[j] * si[j];
        pi[j] = pr[j] * si[j] + pi[j] * sr[j];
        pr[j] = re;
        sum_log[j] += cm * re / m;
      }
    }
    for (int j = 0; j < n; ++j) pot[std::size_t(j)] = R / n * (logr - sum_log[j]);
  }
  for (int j = 0; j < n; ++j) {
    const complex e_th = direction(j);  // e^{i th}
    if (exterior) {
      const complex s = zeta * e_th;
      if (!grad.empty()) {
        // sum_{m=1}^{M} s^m - s^M / 2 in closed form: the gradient, all a particle
        // target needs, in O(n) per element instead of O(n^2). s^M = (zeta e^{i theta0})^M
        // (-1)^j since M step = pi. Where 1 - s is small the quotient would lose digits
        // (|1 - s| >= 2 sin(pi / n) on the circle, about the gap off it), so the series
        // is summed there.
        const complex one_minus_s = 1.0 - s;
        complex sum;
        if (std::norm(one_minus_s) > 0.05 * 0.05) {
          const complex sM = (j % 2 ? -1.0 : 1.0) * zeta_theta0_M;
          sum = s * (1.0 - sM) / one_minus_s - 0.5 * sM;
        } else {
          complex sm = 1;
          sum = 0;
          for (int m = 1; m <= M; ++m) {
            sm *= s;
            sum += (m == M ? 0.5 : 1.0) * sm;
          }
        }
        complex g = std::conj(R / double(n) * (1.0 + sum) * zeta / R);
        if (j == on_node) g -= 0.5 * e_th;  // + side -> principal value
        grad[j] = g;
      }
    } else {
      const complex tt = dz / R * std::conj(e_th);
      complex tm = 1, sum = 0;
      double sum_log = 0;
      for (int m = 1; m <= M; ++m) {
        const double cm = m == M ? 0.5 : 1.0;
        sum += cm * tm;  // t^{m-1}
        tm *= tt;
        sum_log += cm * tm.real() / m;
      }
      if (!pot.empty()) pot[j] = R / n * (std::log(R) - sum_log);
      if (!grad.empty()) grad[j] = std::conj(-std::conj(e_th) * sum / double(n));
    }
  }
}

MRF_KERNEL_CLONES void circle_gradient_correction(complex c, double R,
                                                  std::span<const complex> unit, complex z,
                                                  std::span<complex> grad) {
  const std::size_t n = unit.size();
  if (n < 2 || n % 2 || grad.size() < n)
    throw std::invalid_argument("circle_gradient_correction: n must be even and >= 2");
  const complex zeta = R / (z - c);
  if (!(std::norm(zeta) < 1))
    throw std::invalid_argument("circle_gradient_correction: the point is not outside");
  // s_j^M = (zeta e^{i theta_0})^M (-1)^j, since M 2 pi / n = pi.
  const complex sM0 = std::pow(zeta * unit[0], int(n / 2));
  // In real arithmetic, one real division per node, eight nodes at a time: std::complex's
  // division and products do not vectorise, and a scalar loop waited on each division
  // (5.5 % of the 30 % case's late phase).
  const complex a = -zeta * sM0 / (2.0 * double(n));  // scale s_0^M
  const double zr = zeta.real(), zi = zeta.imag(), ar = a.real(), ai = a.imag();
  const double* __restrict u = reinterpret_cast<const double*>(unit.data());
  double* __restrict g = reinterpret_cast<double*>(grad.data());
  // (1 + s) / (1 - s) = (1 + s) conj(1 - s) / |1 - s|^2 = (1 - |s|^2 + 2 i Im s) / |1 - s|^2,
  // times (-1)^j a.
  auto node = [&](auto ur, auto ui, auto sign, auto& gr, auto& gi) {
    const auto sr = zr * ur - zi * ui, si = zr * ui + zi * ur;
    const auto inv = 1.0 / ((1 - sr) * (1 - sr) + si * si);
    const auto qr = (1 - sr * sr - si * si) * inv, qi = 2 * si * inv;
    gr = sign * (ar * qr - ai * qi), gi = -sign * (ar * qi + ai * qr);
  };
  using fmm::detail::v8;
  const v8 alternate = {1, -1, 1, -1, 1, -1, 1, -1};  // (-1)^j from a multiple of 8
  std::size_t j = 0;
  for (; j + 8 <= n; j += 8) {
    v8 ur, ui, gr, gi;
    for (int i = 0; i < 8; ++i) ur[i] = u[2 * (j + i)], ui[i] = u[2 * (j + i) + 1];
    node(ur, ui, alternate, gr, gi);
    for (int i = 0; i < 8; ++i) g[2 * (j + i)] = gr[i], g[2 * (j + i) + 1] = gi[i];
  }
  for (; j < n; ++j) node(u[2 * j], u[2 * j + 1], j % 2 ? -1.0 : 1.0, g[2 * j], g[2 * j + 1]);
}

namespace {

// A table per node count and thread, built on first use: a solve asks for the same few
// counts once per particle.
template <class Table>
const Table& table_for(std::size_t n) {
  thread_local std::vector<Table> tables;
  if (tables.size() <= n) tables.resize(n + 1);
  if (tables[n].empty()) tables[n] = Table(n);
  return tables[n];
}

// e^{2 pi i m / n} for m = 0 .. n/2, zeros beyond to a multiple of 8 (a sine and cosine
// per m and circle were 1 % of the late phase of the 30 % case).
struct Twiddles {
  std::vector<double> re, im;
  Twiddles() = default;
  explicit Twiddles(std::size_t n) : re((n / 2 + 1 + 7) / 8 * 8, 0.0), im(re.size(), 0.0) {
    for (std::size_t m = 0; m <= n / 2; ++m) {
      const double a = 2 * std::numbers::pi * double(m) / double(n);
      re[m] = std::cos(a), im[m] = std::sin(a);
    }
  }
  bool empty() const { return re.empty(); }
};

}  // namespace

MRF_KERNEL_CLONES CircleSeries circle_series(std::span<const double> u, complex unit0) {
  const int n = int(u.size()), h = n / 2;
  if (n < 2 || n % 2) throw std::invalid_argument("circle_series: n must be even and >= 2");
  CircleSeries s;
  s.n = n, s.unit0 = unit0;
  // D_m for m = 0 .. n/2 by the twiddles' recurrence (e^{2 pi i j m / n} advanced one j at
  // a time), every loop along m so that it vectorises; the rest are conjugates, u being
  // real: D_{n-m} = conj(D_m).
  const Twiddles& w = table_for<Twiddles>(std::size_t(n));
  const std::size_t W = w.re.size();  // n/2 + 1, padded to 8-lane vectors
  thread_local std::vector<double> dr, di, tr, ti;
  dr.assign(W, 0.0), di.assign(W, 0.0), tr.assign(W, 1.0), ti.assign(W, 0.0);
  using fmm::detail::lanes;
  using fmm::detail::v8;
  for (int j = 0; j < n; ++j)
    for (std::size_t v = 0; v < W; v += 8) {  // the vectors side by side: no latency chain
      v8 cr = lanes(tr.data() + v), ci = lanes(ti.data() + v);
      lanes(dr.data() + v) += u[j] * cr, lanes(di.data() + v) += u[j] * ci;
      const v8 wr = lanes(w.re.data() + v), wi = lanes(w.im.data() + v);
      lanes(tr.data() + v) = cr * wr - ci * wi, lanes(ti.data() + v) = cr * wi + ci * wr;
    }
  s.d_half = dr[h];
  const int L = (n + 7) / 8 * 8;
  s.re.assign(L, 0.0), s.im.assign(L, 0.0);
  for (int k = 0; k < n; ++k) {
    const int m = (k + 1 + h) % n;
    s.re[k] = m <= h ? dr[m] : dr[n - m];
    s.im[k] = m <= h ? di[m] : -di[n - m];
  }
  return s;
}

MRF_KERNEL_CLONES complex circle_gradient_correction_sum(const CircleSeries& s, complex c, double R,
                                                         complex z) {
  using fmm::detail::v8;
  const complex zeta = R / (z - c);
  if (!(std::norm(zeta) < 1))
    throw std::invalid_argument("circle_gradient_correction_sum: the point is not outside");
  const complex xi = zeta * s.unit0;
  // sum_k F_k xi^k (F_k = D_{k+1+n/2}) as eight Horner chains in y = xi^8, one per lane,
  // side by side: one chain of n steps ran at the multiply-adds' latency.
  alignas(64) double pr[8], pi[8];
  complex pw = 1.0;
  for (int r = 0; r < 8; ++r, pw *= xi) pr[r] = pw.real(), pi[r] = pw.imag();
  const complex y = pw;  // xi^8
  v8 ar = {}, ai = {};
  const double yr = y.real(), yi = y.imag();
  for (int i = int(s.re.size()) / 8 - 1; i >= 0; --i) {
    const v8 fr = fmm::detail::lanes(s.re.data() + 8 * i);
    const v8 fi = fmm::detail::lanes(s.im.data() + 8 * i);
    const v8 nr = ar * yr - ai * yi + fr;
    ai = ar * yi + ai * yr + fi;
    ar = nr;
  }
  v8 qr = ar * fmm::detail::lanes(pr) - ai * fmm::detail::lanes(pi);
  v8 qi = ar * fmm::detail::lanes(pi) + ai * fmm::detail::lanes(pr);
  const complex P = xi * complex(fmm::detail::sum_lanes(qr), fmm::detail::sum_lanes(qi));
  complex xM = 1.0, b = xi;  // xi^(n/2) by squaring
  for (int e = s.n / 2; e > 0; e >>= 1, b *= b)
    if (e & 1) xM *= b;
  const complex S = s.d_half + 2.0 * P / (1.0 - xM * xM);
  const complex a = -zeta * xM / (2.0 * double(s.n));
  return std::conj(a * S);
}

void point_weights(std::span<const complex> nodes, std::span<const double> ds,
                   std::span<const complex> nu, Layer layer, complex z, std::span<double> pot,
                   std::span<complex> grad) {
  for (std::size_t j = 0; j < nodes.size(); ++j) {
    const complex d = z - nodes[j];
    if (d == complex(0, 0)) {
      if (!pot.empty()) pot[j] = 0;
      if (!grad.empty()) grad[j] = 0;
      continue;
    }
    const double s = inv_2pi * ds[j];
    const double r2 = std::norm(d);
    const complex inv = std::conj(d) / r2;
    if (layer == Layer::single) {
      if (!pot.empty()) pot[j] = s * 0.5 * std::log(r2);
      if (!grad.empty()) grad[j] = std::conj(s * inv);
    } else {
      if (!pot.empty()) pot[j] = -s * (nu[j] * inv).real();
      if (!grad.empty()) grad[j] = std::conj(s * nu[j] * inv * inv);
    }
  }
}

}  // namespace mrf::bem

namespace mrf::bem {

namespace {

// The circulant weights of a circle's own n equispaced nodes, by offset d = 0 .. n - 1:
// cot(pi d / n) (0 at d = 0), and 1 / (n tan(pi (n - d) / n)) where n - d is odd (else 0).
// Kept per node count and thread: the tangents were a third of circle_point_self_sum.
struct CirculantTables {
  std::vector<double> cot, odd;
  CirculantTables() = default;
  explicit CirculantTables(std::size_t n) : cot(n, 0.0), odd(n, 0.0) {
    for (std::size_t d = 1; d < n; ++d) {
      cot[d] = 1 / std::tan(std::numbers::pi * double(d) / double(n));
      if ((n - d) % 2)
        odd[d] = 1 / (double(n) * std::tan(std::numbers::pi * double(n - d) / double(n)));
    }
  }
  bool empty() const { return cot.empty(); }
};
const CirculantTables& circulant_tables(std::size_t n) {
  return table_for<CirculantTables>(n);
}

// out[t] = sum_{d=1}^{n-1} w[d] eta[(t + d) mod n], on eta laid out twice (no index
// wraps), in four interleaved partial sums: one chain of adds waits on each add.
void circulant_sums(std::span<const double> w, std::span<const double> eta, double* out) {
  const std::size_t n = eta.size();
  thread_local std::vector<double> twice;
  twice.resize(2 * n);
  std::copy(eta.begin(), eta.end(), twice.begin());
  std::copy(eta.begin(), eta.end(), twice.begin() + std::ptrdiff_t(n));
  const double* __restrict wd = w.data();
  for (std::size_t t = 0; t < n; ++t) {
    const double* __restrict e = twice.data() + t;
    double s0 = 0, s1 = 0, s2 = 0, s3 = 0;
    std::size_t d = 1;
    for (; d + 3 < n; d += 4) {
      s0 += wd[d] * e[d], s1 += wd[d + 1] * e[d + 1];
      s2 += wd[d + 2] * e[d + 2], s3 += wd[d + 3] * e[d + 3];
    }
    for (; d < n; ++d) s0 += wd[d] * e[d];
    out[t] = (s0 + s1) + (s2 + s3);
  }
}

}  // namespace

void circle_self_gradient(double theta0, std::span<const double> eta, std::span<complex> grad) {
  const int n = int(eta.size());
  double mean = 0;
  for (double e : eta) mean += e;
  mean /= n;
  // Circulant kernel of the tangential part: (1/n) sum_{m=1}^{M-1} sin(2 pi m d / n),
  // which sums to cot(pi d / n) / n for odd d and to 0 for even d (M = n / 2), applied
  // as T_t = sum_j K[(t - j) mod n] eta_j = sum_d K[n - d] eta[(t + d) mod n].
  thread_local std::vector<double> T;
  T.resize(std::size_t(n));
  circulant_sums(circulant_tables(std::size_t(n)).odd, eta, T.data());
  for (int t = 0; t < n; ++t) {
    const complex nu = std::polar(1.0, theta0 + 2 * std::numbers::pi * t / n);
    grad[t] = nu * (0.5 * mean) + complex(0, 1) * nu * T[std::size_t(t)];
  }
}

void circle_point_self_sum(std::span<const complex> unit, std::span<const double> eta,
                           std::span<complex> grad) {
  const std::size_t n = unit.size();
  if (eta.size() != n || grad.size() < n)
    throw std::invalid_argument("circle_point_self_sum: sizes do not match");
  // z_t - z_j = R e_t (1 - w^(j - t)), w = e^{2 pi i / n}, and 1 / (1 - e^{i phi}) =
  // 1/2 + (i/2) cot(phi / 2): the sum is (e_t / n) ((S - eta_t) / 2 - (i/2) H_t) with
  // S the sum of eta and H_t = sum_{d != 0} eta_{t+d} cot(pi d / n).
  thread_local std::vector<double> H;
  H.resize(n);
  circulant_sums(circulant_tables(n).cot, eta, H.data());
  double S = 0;
  for (double e : eta) S += e;
  for (std::size_t t = 0; t < n; ++t)
    grad[t] = unit[t] / double(n) * complex(0.5 * (S - eta[t]), -0.5 * H[t]);
}

}  // namespace mrf::bem

namespace mrf::bem {

std::vector<complex> circle_coefficients(double theta0, std::span<const double> eta) {
  const int n = int(eta.size()), M = n / 2;
  std::vector<complex> a(M + 1, 0.0);
  for (int j = 0; j < n; ++j) {
    const complex step = std::polar(1.0, -(theta0 + 2 * std::numbers::pi * j / n));
    complex e = 1;
    for (int m = 0; m <= M; ++m, e *= step) a[m] += eta[j] * e;
  }
  // Only an even n has a Nyquist mode; with an odd n the top mode is a full one.
  for (int m = 0; m <= M; ++m) a[m] *= (m == M && n % 2 == 0 ? 0.5 : 1.0) / n;
  return a;
}

}  // namespace mrf::bem

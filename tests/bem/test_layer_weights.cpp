// The exact element integrals of bem/layer_weights against brute-force quadrature of
// the same interpolated densities with thousands of nodes, at targets from far to a
// hundredth of a radius (or panel length) off the boundary, on both sides.
#include <doctest/doctest.h>

#include <cmath>
#include <mrfluid/bem/gauss_legendre.hpp>
#include <mrfluid/bem/layer_weights.hpp>
#include <mrfluid/fmm/expansions.hpp>
#include <numbers>
#include <random>
#include <vector>

using namespace mrf::bem;
using std::numbers::pi;

namespace {

// Trigonometric interpolant of the nodal values e_j on n nodes, at angle th.
double trig_interp(int n, int j, double th) {
  double s = 1.0 / n;
  for (int m = 1; m <= n / 2; ++m)
    s += (m == n / 2 ? 1.0 : 2.0) / n * std::cos(m * (th - 2 * pi * j / n));
  return s;
}

// Lagrange basis at the Gauss nodes t, node j, at s.
double lagrange(const std::vector<double>& t, int j, double s) {
  double v = 1;
  for (std::size_t i = 0; i < t.size(); ++i)
    if (int(i) != j) v *= (s - t[i]) / (t[j] - t[i]);
  return v;
}

struct Ref {
  double pot;
  complex grad;
};

// Direct sum of point sources with brute-force weights.
Ref brute(const std::vector<complex>& q, const std::vector<double>& wq,
          const std::vector<complex>& nu, const std::vector<double>& rho, Layer layer, complex z) {
  Ref r{0, 0};
  for (std::size_t i = 0; i < q.size(); ++i) {
    const complex d = z - q[i];
    const double s = wq[i] * rho[i] / (2 * pi);
    if (layer == Layer::single) {
      r.pot += s * std::log(std::abs(d));
      r.grad += std::conj(s / d);
    } else {
      r.pot += -s * (nu[i] / d).real();
      r.grad += std::conj(s * nu[i] / (d * d));
    }
  }
  return r;
}

}  // namespace

TEST_CASE("circle_weights: exact multipole and local expansions of the interpolant") {
  const complex c(0.3, -0.7);
  const double R = 1.3;
  const int n = 24, N = 40000;
  std::vector<complex> q(N), nu(N);
  std::vector<double> wq(N, 2 * pi * R / N);
  for (int i = 0; i < N; ++i) nu[i] = std::polar(1.0, 2 * pi * i / N), q[i] = c + R * nu[i];
  for (double r : {5.0, 1.5, 1.05, 1.01, 0.99, 0.9, 0.3, 0.0}) {
    const complex z = c + r * R * std::polar(1.0, 0.37);
    std::vector<double> pot(n);
    std::vector<complex> grad(n);
    circle_weights(c, R, 0.0, n, z, -1, pot, grad);
    for (int j : {0, 5, 12}) {
      std::vector<double> rho(N);
      for (int i = 0; i < N; ++i) rho[i] = trig_interp(n, j, 2 * pi * i / N);
      const Ref ref = brute(q, wq, nu, rho, Layer::single, z);
      CAPTURE(r);
      CAPTURE(j);
      CHECK(pot[j] == doctest::Approx(ref.pot).epsilon(1e-10).scale(1));
      CHECK(std::abs(grad[j] - ref.grad) < 1e-9);
    }
  }
}

TEST_CASE("circle_weights: the nodes' own multipole, cut at n/2 with the last term halved") {
  // The interpolant's single layer outside the circle is the point multipole of its nodes
  // (charges ds u / 2 pi) about the centre, terms 0..n/2 with the n/2-th halved: the
  // point sum's higher terms are aliases. fmm::m2p of it is then the exact near field.
  const complex c(0.3, -0.7);
  const double R = 1.3, theta0 = 0.4;
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> U(-1, 1);
  for (int n : {8, 24, 72}) {
    CAPTURE(n);
    std::vector<double> x(n), y(n), q(n), u(n);
    for (int j = 0; j < n; ++j) {
      const complex w = c + R * std::polar(1.0, theta0 + 2 * pi * j / n);
      x[j] = w.real(), y[j] = w.imag(), u[j] = U(rng), q[j] = R * u[j] / n;
    }
    const int terms = n / 2 + 1;
    const mrf::fmm::ExpansionTables T(terms);
    std::vector<complex> a(terms);
    mrf::fmm::p2m(T, {x, y, q, {}, {}}, c.real(), c.imag(), R, a);
    a[n / 2] *= 0.5;
    for (double r : {5.0, 1.5, 1.05, 1.01, 1.001})
      for (double phi : {0.1, 2.0, 4.0}) {
        CAPTURE(r);
        const complex z = c + r * R * std::polar(1.0, phi);
        std::vector<double> pw(n);
        std::vector<complex> gw(n);
        circle_weights(c, R, theta0, n, z, -1, pw, gw);
        double pot = 0;
        complex grad = 0;
        for (int j = 0; j < n; ++j) pot += pw[j] * u[j], grad += gw[j] * u[j];
        std::vector<double> tx = {z.real()}, ty = {z.imag()}, mp(1, 0.0), mx(1, 0.0), my(1, 0.0);
        mrf::fmm::m2p(T, a, terms, c.real(), c.imag(), R, tx, ty, mp, mx, my);
        const double scale = std::abs(grad) + 1e-3;
        CHECK(std::abs(mp[0] - pot) <= 1e-13 * (std::abs(pot) + 1));
        CHECK(std::abs(complex(mx[0], my[0]) - grad) <= 1e-12 * scale);
      }
  }
}

TEST_CASE("circle_weights: the nodes' directions given or computed, the same weights") {
  const complex c(0.3, -0.7);
  const double R = 1.3, theta0 = 0.2;
  const int n = 40;
  std::vector<complex> unit(n);
  for (int j = 0; j < n; ++j) unit[j] = std::polar(1.0, theta0 + 2 * pi * j / n);
  for (double r : {3.0, 1.2, 1.0, 0.6}) {
    const int on = r == 1.0 ? 7 : -1;
    const complex z = on >= 0 ? c + R * unit[on] : c + r * R * std::polar(1.0, 0.37);
    std::vector<double> p1(n), p2(n);
    std::vector<complex> g1(n), g2(n);
    circle_weights(c, R, theta0, n, z, on, p1, g1);
    circle_weights(c, R, theta0, n, z, on, p2, g2, unit);
    CAPTURE(r);
    for (int j = 0; j < n; ++j) {
      CHECK(std::abs(p1[j] - p2[j]) < 1e-14);
      CHECK(std::abs(g1[j] - g2[j]) < 1e-14);
    }
  }
  std::vector<double> p(n);
  std::vector<complex> g(n);
  CHECK_THROWS_AS(circle_weights(c, R, theta0, n, c + 2.0, -1, p, g, std::span(unit).first(3)),
                  std::invalid_argument);
}

TEST_CASE("circle_gradient_correction: exact minus point weights in closed form") {
  const complex c(-0.4, 0.9);
  const double R = 0.7;
  for (int n : {16, 72}) {
    std::vector<complex> unit(n), nodes(n);
    std::vector<double> ds(n, 2 * pi * R / n);
    for (int j = 0; j < n; ++j)
      unit[j] = std::polar(1.0, 2 * pi * j / n), nodes[j] = c + R * unit[j];
    // From far out to a 1e-6 R gap, at angles on and between the nodes.
    for (double r : {3.0, 1.3, 1.04, 1.001, 1 + 1e-6})
      for (double angle : {0.0, pi / n, 1.234}) {
        const complex z = c + r * R * std::polar(1.0, angle);
        std::vector<double> p(n), pp(n);
        std::vector<complex> exact(n), point(n), corr(n);
        circle_weights(c, R, 0.0, n, z, -1, p, exact, unit);
        point_weights(nodes, ds, unit, Layer::single, z, pp, point);
        circle_gradient_correction(c, R, unit, z, corr);
        double scale = 0, err = 0;
        for (int j = 0; j < n; ++j) {
          scale = std::max(scale, std::abs(point[j]));
          err = std::max(err, std::abs(corr[j] - (exact[j] - point[j])));
        }
        CAPTURE(n);
        CAPTURE(r);
        CAPTURE(angle);
        // Both sides are conditioned by |1 - s| >= (r - 1) / r: rounding in z - w.
        CHECK(err <= 1e-14 * scale * (1 + r / (r - 1)));
      }
  }
  std::vector<complex> unit(8, 1.0), g(8);
  CHECK_THROWS_AS(circle_gradient_correction(0.0, 1.0, unit, 0.5, g), std::invalid_argument);
}

TEST_CASE("circle_gradient_correction_sum: the weights applied to a density, from its series") {
  // Smooth and rough densities (zero mean or not), node counts from 2 to more than one
  // 8-lane block, rotated nodes; targets from far out to a 1e-6 R gap.
  const complex c(0.3, -1.1);
  const double R = 1.3;
  for (int n : {2, 8, 10, 16, 78, 80, 202}) {
    for (double theta0 : {0.0, 0.77}) {
      std::vector<complex> unit(n);
      std::vector<double> u(n);
      for (int j = 0; j < n; ++j) {
        unit[j] = std::polar(1.0, theta0 + 2 * pi * j / n);
        u[j] = std::cos(2.0 * j * 2 * pi / n) + 0.3 * std::sin(5.1 * j) + (j == 1 ? 2.0 : 0.0);
      }
      const CircleSeries series = circle_series(u, unit[0]);
      double u_scale = 0;
      for (double x : u) u_scale += std::abs(x);
      for (double r : {4.0, 1.3, 1.04, 1.001, 1 + 1e-6})
        for (double angle : {0.1, pi / n, 2.5}) {
          CAPTURE(n);
          CAPTURE(theta0);
          CAPTURE(r);
          CAPTURE(angle);
          const complex z = c + r * R * std::polar(1.0, angle);
          std::vector<complex> w(n);
          circle_gradient_correction(c, R, unit, z, w);
          complex want = 0;
          double scale = 0;
          for (int j = 0; j < n; ++j) want += u[j] * w[j], scale = std::max(scale, std::abs(w[j]));
          const complex got = circle_gradient_correction_sum(series, c, R, z);
          // The weights' own rounding (as above), times the density's size.
          CHECK(std::abs(got - want) <= 1e-13 * scale * u_scale * (1 + r / (r - 1)));
        }
    }
  }
  CHECK_THROWS_AS(circle_gradient_correction_sum(circle_series(std::vector<double>(8, 1.0), 1.0),
                                                 0.0, 1.0, 0.5),
                  std::invalid_argument);
  CHECK_THROWS_AS(circle_series(std::vector<double>(7, 1.0), 1.0), std::invalid_argument);
}

TEST_CASE("circle_point_self_sum: the point sum of a circle's own nodes in closed form") {
  const complex c(0.2, -0.3);
  const double R = 1.7;
  for (int n : {8, 16, 72, 104}) {
    std::vector<complex> unit(n), nodes(n), sum(n);
    std::vector<double> ds(n, 2 * pi * R / n), eta(n);
    for (int j = 0; j < n; ++j) {
      unit[j] = std::polar(1.0, 0.3 + 2 * pi * j / n), nodes[j] = c + R * unit[j];
      eta[j] = std::cos(3.0 * j) + 0.2 * j;
    }
    circle_point_self_sum(unit, eta, sum);
    for (int t = 0; t < n; ++t) {
      std::vector<complex> gw(n);
      point_weights(nodes, ds, unit, Layer::single, nodes[t], {}, gw);
      complex ref = 0;
      for (int j = 0; j < n; ++j) ref += gw[j] * eta[j];
      CAPTURE(n);
      CAPTURE(t);
      CHECK(std::abs(sum[t] - ref) < 1e-12 * (1 + std::abs(ref)));
    }
  }
}

TEST_CASE("circle_weights on a node: principal value, and the self gradient formula") {
  for (int n : {16, 18, 72}) {  // 18, 72: the circulant's four-way sums and their tail
    CAPTURE(n);
    const double R = 0.8;
    std::vector<double> eta(n);
    for (int j = 0; j < n; ++j)
      eta[j] = std::cos(3 * 2 * pi * j / n) + 0.4 * std::sin(2 * pi * j / n);
    std::vector<complex> self(n);
    circle_self_gradient(0.0, eta, self);
    for (int t = 0; t < n; ++t) {
      std::vector<double> pot(n);
      std::vector<complex> grad(n);
      const complex z = R * std::polar(1.0, 2 * pi * t / n);
      circle_weights(0.0, R, 0.0, n, z, t, pot, grad);
      complex g = 0;
      for (int j = 0; j < n; ++j) g += grad[j] * eta[j];
      CHECK(std::abs(g - self[t]) < 1e-12);
      // Principal value = average of the two one-sided limits (approached along the normal).
      const complex nu = std::polar(1.0, 2 * pi * t / n);
      complex gi = 0, go = 0;
      std::vector<double> p2(n);
      std::vector<complex> g2(n);
      circle_weights(0.0, R, 0.0, n, z * (1 + 1e-9), -1, p2, g2);
      for (int j = 0; j < n; ++j) go += g2[j] * eta[j];
      circle_weights(0.0, R, 0.0, n, z * (1 - 1e-9), -1, p2, g2);
      for (int j = 0; j < n; ++j) gi += g2[j] * eta[j];
      CHECK(std::abs(0.5 * (gi + go) - g) < 1e-6);
      // The jump of the normal derivative is the density (SPEC §2.1).
      CHECK(((go - gi) * std::conj(nu)).real() == doctest::Approx(eta[t]).epsilon(1e-6));
    }
  }
}

TEST_CASE("segment_weights: product integration against brute force, both layers") {
  const complex a(0.2, 0.1), b(1.1, 0.5);
  for (int q : {1, 4, 16}) {
    const auto rule = gauss_legendre(q);
    const auto fine = gauss_legendre(40);
    const int pieces = 400;
    std::vector<complex> pts, nus;
    std::vector<double> ws, ss;
    const complex nu = complex(0, -1) * (b - a) / std::abs(b - a);
    for (int p = 0; p < pieces; ++p)
      for (int i = 0; i < 40; ++i) {
        const double s = -1 + (2.0 * p + 1 + fine.t[i]) / pieces;
        pts.push_back(0.5 * (a + b) + 0.5 * (b - a) * s);
        ws.push_back(fine.w[i] / pieces * 0.5 * std::abs(b - a));
        nus.push_back(nu);
        ss.push_back(s);
      }
    const complex h = 0.5 * (b - a), mid = 0.5 * (a + b);
    for (complex u : {complex(0.3, 2.0), complex(0.2, 0.05), complex(-0.7, -0.02),
                      complex(1.3, 0.1), complex(3.0, -1.0)}) {
      const complex z = mid + h * u;
      std::vector<double> pot(q);
      std::vector<complex> grad(q);
      for (Layer layer : {Layer::single, Layer::dipole}) {
        segment_weights(a, b, rule.t, rule.w, layer, z, -1, pot, grad);
        for (int j = 0; j < q; ++j) {
          std::vector<double> rho(ss.size());
          for (std::size_t i = 0; i < ss.size(); ++i) rho[i] = lagrange(rule.t, j, ss[i]);
          const Ref ref = brute(pts, ws, nus, rho, layer, z);
          CAPTURE(q);
          CAPTURE(u);
          CAPTURE(j);
          CHECK(std::abs(pot[j] - ref.pot) < 1e-10);
          CHECK(std::abs(grad[j] - ref.grad) < 1e-8);
        }
      }
    }
  }
}

// The fast kernels against their slow twins: the vectorised P2P against the complex
// reference sum, and the expansion chain P2M -> M2M -> M2L -> L2L -> L2P against the
// direct sum, with the geometric convergence in the order measured.
#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <mrfluid/fmm/expansions.hpp>
#include <mrfluid/fmm/p2p.hpp>
#include <random>

using namespace mrf::fmm;

namespace {

struct Cloud {
  std::vector<double> x, y, q, dx, dy;
  std::vector<complex> d;
};

Cloud disk(std::size_t n, double cx, double cy, double r, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(-1, 1);
  Cloud c;
  while (c.x.size() < n) {
    const double a = U(rng), b = U(rng);
    if (a * a + b * b > 1) continue;
    c.x.push_back(cx + r * a);
    c.y.push_back(cy + r * b);
    c.q.push_back(U(rng));
    c.d.emplace_back(U(rng), U(rng));
    c.dx.push_back(c.d.back().real());
    c.dy.push_back(c.d.back().imag());
  }
  return c;
}

double max_abs(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

// The reference sum of the sources of `s` (all of them, charges c and dipoles d as asked)
// at the targets of `t`.
void reference(const Cloud& s, bool c, bool d, const Cloud& t, std::vector<double>& u,
               std::vector<complex>& grad) {
  u.resize(t.x.size()), grad.resize(t.x.size());
  direct_sum({s.x, s.y},
             {c ? std::span<const double>(s.q) : std::span<const double>(),
              d ? std::span<const complex>(s.d) : std::span<const complex>()},
             {t.x, t.y}, u, grad);
}

double max_abs(const std::vector<complex>& v) {
  double m = 0;
  for (auto x : v) m = std::max(m, std::abs(x));
  return m;
}

}  // namespace

TEST_CASE("p2p matches the reference sum, coincident points excluded") {
  Cloud s = disk(300, 0, 0, 1, 1), t = disk(200, 0.2, -0.1, 1.5, 2);
  t.x[5] = s.x[7];  // a target on top of a source
  t.y[5] = s.y[7];
  for (int mode = 0; mode < 3; ++mode) {
    CAPTURE(mode);
    const bool c = mode != 1, d = mode != 0;
    SourceBlock blk{s.x, s.y, {}, {}, {}};
    if (c) blk.charge = s.q;
    if (d) {
      blk.dipole_x = s.dx;
      blk.dipole_y = s.dy;
    }
    std::vector<double> u(200, 0), gx(200, 0), gy(200, 0), ur;
    std::vector<complex> gr;
    p2p(blk, t.x, t.y, u, gx, gy);
    reference(s, c, d, t, ur, gr);
    const double gmax = max_abs(gr);
    for (std::size_t i = 0; i < 200; ++i) {
      CHECK(std::isfinite(u[i]));
      CHECK(std::abs(u[i] - ur[i]) <= 1e-12 * max_abs(ur));
      CHECK(std::abs(complex(gx[i], gy[i]) - gr[i]) <= 1e-12 * gmax);
    }
  }
}

TEST_CASE("p2p_gradient over ranges matches the reference sum of those sources") {
  // Sources in four ranges of a larger array (the rest must not count), target counts
  // from 1 to past 40 (the group width), coincident points excluded.
  Cloud s = disk(400, 0, 0, 1, 3);
  const std::vector<SourceRange> ranges = {{0, 37}, {60, 61}, {100, 180}, {250, 400}};
  Cloud in;
  for (auto r : ranges)
    for (std::uint32_t j = r.begin; j < r.end; ++j) {
      in.x.push_back(s.x[j]), in.y.push_back(s.y[j]), in.q.push_back(s.q[j]);
      in.d.push_back(s.d[j]);
    }
  for (std::size_t nt : {1, 7, 8, 9, 23, 40, 41, 97}) {
    Cloud t = disk(nt, 0.1, 0.2, 1.2, 10 + nt);
    t.x[0] = s.x[120], t.y[0] = s.y[120];  // on a source in a range
    for (int mode = 0; mode < 3; ++mode) {
      CAPTURE(nt);
      CAPTURE(mode);
      const bool c = mode != 1, d = mode != 0;
      SourceBlock all{s.x, s.y, {}, {}, {}};
      if (c) all.charge = s.q;
      if (d) all.dipole_x = s.dx, all.dipole_y = s.dy;
      std::vector<double> gx(nt, 0.5), gy(nt, -0.25), ur;  // added to what is there
      std::vector<complex> gr;
      p2p_gradient(all, ranges, t.x, t.y, gx, gy);
      reference(in, c, d, t, ur, gr);
      const double gmax = max_abs(gr);
      for (std::size_t i = 0; i < nt; ++i)
        CHECK(std::abs(complex(gx[i] - 0.5, gy[i] + 0.25) - gr[i]) <= 1e-12 * gmax);
    }
  }
}

TEST_CASE("p2p: the gradient is the derivative of the potential") {
  Cloud s = disk(50, 0, 0, 1, 9);
  const double x0 = 2.3, y0 = 0.7, h = 1e-5;
  auto u_at = [&](double x, double y) {
    double u = 0, gx = 0, gy = 0;
    p2p({s.x, s.y, s.q, s.dx, s.dy}, std::span(&x, 1), std::span(&y, 1), std::span(&u, 1),
        std::span(&gx, 1), std::span(&gy, 1));
    return std::array<double, 3>{u, gx, gy};
  };
  const auto c = u_at(x0, y0);
  const double dudx = (u_at(x0 + h, y0)[0] - u_at(x0 - h, y0)[0]) / (2 * h);
  const double dudy = (u_at(x0, y0 + h)[0] - u_at(x0, y0 - h)[0]) / (2 * h);
  CHECK(c[1] == doctest::Approx(dudx).epsilon(1e-7));
  CHECK(c[2] == doctest::Approx(dudy).epsilon(1e-7));
}

TEST_CASE("expansions: P2M-M2M-M2L-L2L-L2P converges geometrically in the order") {
  // Sources in a child cell of a source parent, targets in a child of a target parent.
  const double h = 0.5;  // parent half-size; child half-size h/2
  const complex cps(0, 0), ccs(h / 2, -h / 2), cpt(4, 1), cct(4 - h / 2, 1 + h / 2);
  // 200 sources and 100 targets: the kernels' batches of 64 end in a partial one.
  // P2M takes sources with charges, dipoles or both (missing kinds as empty spans).
  // Round-off of the 200-term sums, relative to their largest value: 200 ulp of 1 (4.4e-14).
  // The order of those sums, and so the error at p = 24-30 (3e-15 to 1.1e-14 measured),
  // depends on the build: batched across SIMD lanes or not, sanitizers or not.
  const double round_off = 200 * std::numeric_limits<double>::epsilon();
  for (int kind : {0, 1, 2}) {
    const bool charges = kind != 1, dipoles = kind != 0;
    CAPTURE(kind);
    Cloud s = disk(200, ccs.real(), ccs.imag(), h / 2, 3);
    Cloud t = disk(100, cct.real(), cct.imag(), h / 2, 4);
    if (!charges) std::fill(s.q.begin(), s.q.end(), 0.0);
    if (!dipoles) std::fill(s.d.begin(), s.d.end(), complex(0));
    const SourceBlock src{s.x, s.y,
                          charges ? std::span<const double>(s.q) : std::span<const double>{},
                          dipoles ? std::span<const double>(s.dx) : std::span<const double>{},
                          dipoles ? std::span<const double>(s.dy) : std::span<const double>{}};
    std::vector<double> ur(100);
    std::vector<complex> gr(100);
    direct_sum({s.x, s.y}, {s.q, s.d}, {t.x, t.y}, ur, gr);
    double prev = 1e300, gprev = 1e300;
    for (int p : {6, 12, 18, 24, 30}) {
      CAPTURE(p);
      ExpansionTables T(p);
      std::vector<complex> a(p), A(p), B(p), b(p);
      p2m(T, src, ccs.real(), ccs.imag(), h / 2, a);
      m2m(T, a, ccs, h / 2, cps, h, A);
      m2l(T, A, cps, h, cpt, h, B);
      l2l(T, B, cpt, h, cct, h / 2, b);
      std::vector<double> u(100, 0), gx(100, 0), gy(100, 0);
      l2p(T, b, cct.real(), cct.imag(), h / 2, t.x, t.y, u, gx, gy);
      double err = 0, gerr = 0, gmax = 0;
      for (std::size_t i = 0; i < 100; ++i) {
        err = std::max(err, std::abs(u[i] - ur[i]));
        gerr = std::max(gerr, std::abs(complex(gx[i], gy[i]) - gr[i]));
        gmax = std::max(gmax, std::abs(gr[i]));
      }
      err /= max_abs(ur);
      gerr /= gmax;
      MESSAGE("p = " << p << ": potential error " << err << ", gradient error " << gerr);
      // Convergence ratio r_S / (d - r_T) = 0.71 / 3.41 ~ 0.21: six more terms gain about
      // 0.21^6 ~ 1e-4; ask for a factor 50 per step until round-off. The gradient series
      // converges at the same rate, one power behind.
      CHECK(err <= std::max(prev * 2e-2, round_off));
      CHECK(gerr <= std::max(gprev * 2e-2, round_off));
      prev = err;
      gprev = gerr;
    }
    CHECK(prev < round_off);
  }
}

TEST_CASE("l2p equals the local expansion summed one target at a time") {
  // Every count of 8-lane vectors, padded or not, and more than one batch of 40.
  const int p = 15;
  ExpansionTables T(p);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> U(-1, 1);
  std::vector<complex> b(p);
  for (int l = 0; l < p; ++l) b[l] = complex(U(rng), U(rng)) * std::pow(0.7, l);
  const double cx = 0.3, cy = -0.1, s = 0.25;
  for (std::size_t n : {1, 7, 8, 9, 16, 25, 32, 33, 40, 41, 70}) {
    CAPTURE(n);
    std::vector<double> tx(n), ty(n), u(n, 1.0), gx(n, 2.0), gy(n, 3.0);
    for (std::size_t i = 0; i < n; ++i) tx[i] = cx + s * U(rng), ty[i] = cy + s * U(rng);
    l2p(T, b, cx, cy, s, tx, ty, u, gx, gy);
    for (std::size_t i = 0; i < n; ++i) {
      // F = sum b_l rho^l and F' = (1/s) sum l b_l rho^(l-1) by a scalar Horner, added to
      // what the outputs held.
      const complex rho = (complex(tx[i], ty[i]) - complex(cx, cy)) / s;
      complex Fh = 0, dFh = 0;
      for (int l = p - 1; l >= 0; --l) {
        dFh = dFh * rho + Fh;
        Fh = Fh * rho + b[l];
      }
      CHECK(std::abs(u[i] - 1.0 - Fh.real()) <= 1e-14);
      CHECK(std::abs(gx[i] - 2.0 - dFh.real() / s) <= 1e-13);
      CHECK(std::abs(gy[i] - 3.0 + dFh.imag() / s) <= 1e-13);
    }
    // The gradient alone (no potential output): the same F', by its own Horner.
    std::vector<double> hx(n, 2.0), hy(n, 3.0);
    l2p(T, b, cx, cy, s, tx, ty, {}, hx, hy);
    for (std::size_t i = 0; i < n; ++i) {
      CHECK(std::abs(hx[i] - gx[i]) <= 1e-13);
      CHECK(std::abs(hy[i] - gy[i]) <= 1e-13);
    }
  }
  // Orders 1 and 2: no gradient, and a constant one.
  for (int q : {1, 2}) {
    ExpansionTables Tq(q);
    std::vector<complex> c = {complex(0.5, 0.2), complex(-0.3, 0.7)};
    std::vector<double> tx = {0.1, 0.2}, ty = {-0.1, 0.05}, hx(2, 1.0), hy(2, 1.0);
    l2p(Tq, std::span(c).first(std::size_t(q)), 0.0, 0.0, 0.5, tx, ty, {}, hx, hy);
    for (std::size_t i = 0; i < 2; ++i) {
      CHECK(hx[i] == doctest::Approx(q == 1 ? 1.0 : 1.0 + c[1].real() / 0.5));
      CHECK(hy[i] == doctest::Approx(q == 1 ? 1.0 : 1.0 - c[1].imag() / 0.5));
    }
  }
}

TEST_CASE("m2l_gather equals the sum of single m2l translations") {
  // Up to 45 sources around one target cell: one lane to more than one batch of 32, every
  // count of 8-lane vectors with and without padded lanes.
  const int p = 17;
  ExpansionTables T(p);
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> U(-1, 1);
  std::vector<std::vector<complex>> mps;
  std::vector<M2LSource> all;
  for (int j = 0; j < 45; ++j) {
    std::vector<complex> a(p);
    a[0] = U(rng);
    for (int k = 1; k < p; ++k) a[k] = complex(U(rng), U(rng)) * std::pow(0.5, k);
    mps.push_back(a);
  }
  for (int j = 0; j < 45; ++j) {
    const double ang = 0.4 * j;
    all.push_back({mps[j].data(), complex((3 + j % 4) * std::cos(ang), (3 + j % 4) * std::sin(ang)),
                   0.25 + 0.01 * j});
  }
  const complex ct(0.1, -0.2);
  for (std::size_t count : {1, 7, 8, 9, 16, 17, 25, 32, 33, 45}) {
    CAPTURE(count);
    const std::span<const M2LSource> srcs(all.data(), count);
    std::vector<complex> ref(p), got(p);
    for (const auto& s : srcs)
      m2l(T, {s.multipole, static_cast<std::size_t>(p)}, s.centre, s.scale, ct, 0.5, ref);
    m2l_gather(T, srcs, ct, 0.5, got);
    double scale = 0;
    for (auto v : ref) scale = std::max(scale, std::abs(v));
    CHECK(std::abs(got[0].real() - ref[0].real()) <= 1e-13 * scale);  // only Re b_0 is used
    for (int l = 1; l < p; ++l) CHECK(std::abs(got[l] - ref[l]) <= 1e-13 * scale);
  }
}

TEST_CASE("m2p equals the multipole expansion summed one target at a time and the direct sum") {
  // Every count of 8-lane vectors, padded or not, more than one batch of 32, and cut
  // series; then the whole series against the sources' direct sum.
  const int p = 30;
  ExpansionTables T(p);
  const double cx = 0.3, cy = -0.1, s = 0.25;
  const Cloud src = disk(50, cx, cy, s, 6);
  std::vector<complex> a(p);
  p2m(T, {src.x, src.y, src.q, {}, {}}, cx, cy, s, a);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> U(-1, 1);
  for (std::size_t n : {1, 7, 8, 9, 16, 25, 32, 33, 40, 70}) {
    for (int terms : {1, 2, 9, 30}) {
      CAPTURE(n);
      CAPTURE(terms);
      std::vector<double> tx(n), ty(n), u(n, 1.0), gx(n, 2.0), gy(n, 3.0);
      for (std::size_t i = 0; i < n; ++i) {
        const double r = s * (2 + 0.5 * U(rng)), phi = 3.2 * U(rng);  // outside the disc
        tx[i] = cx + r * std::cos(phi), ty[i] = cy + r * std::sin(phi);
      }
      m2p(T, a, terms, cx, cy, s, tx, ty, u, gx, gy);
      for (std::size_t i = 0; i < n; ++i) {
        // F = a_0 log(z - c) + sum_k a_k zeta^k and F' = -(1/(z - c)) sum_k k a_k zeta^k
        // + a_0 / (z - c), one term at a time, added to what the outputs held.
        const complex w = complex(tx[i], ty[i]) - complex(cx, cy), zeta = s / w;
        complex F = a[0] * std::log(w), dF = a[0] / w, pw = 1.0;
        for (int k = 1; k < terms; ++k) {
          pw *= zeta;
          F += a[k] * pw;
          dF -= double(k) * a[k] * pw / w;
        }
        const double scale = 1 + std::abs(dF);
        CHECK(std::abs(u[i] - 1.0 - F.real()) <= 1e-13 * (1 + std::abs(F)));
        CHECK(std::abs(gx[i] - 2.0 - dF.real()) <= 1e-13 * scale);
        CHECK(std::abs(gy[i] - 3.0 + dF.imag()) <= 1e-13 * scale);
      }
      // The gradient alone: the same F' by the one chain.
      std::vector<double> hx(n, 2.0), hy(n, 3.0);
      m2p(T, a, terms, cx, cy, s, tx, ty, {}, hx, hy);
      for (std::size_t i = 0; i < n; ++i) {
        CHECK(std::abs(hx[i] - gx[i]) <= 1e-13 * (1 + std::abs(gx[i])));
        CHECK(std::abs(hy[i] - gy[i]) <= 1e-13 * (1 + std::abs(gy[i])));
      }
    }
  }
  // Far enough (ratio s / |z - c| <= 1/3) the 30 terms are the sources' field to
  // round-off: 3^-30 ~ 5e-15 of it.
  const Cloud tgt = disk(40, cx + 6 * s, cy - 2 * s, s, 8);
  std::vector<double> ur, u(40, 0.0), gx(40, 0.0), gy(40, 0.0);
  std::vector<complex> gr;
  reference(src, true, false, tgt, ur, gr);
  m2p(T, a, p, cx, cy, s, tgt.x, tgt.y, u, gx, gy);
  double err = 0, gerr = 0;
  for (std::size_t i = 0; i < 40; ++i) {
    err = std::max(err, std::abs(u[i] - ur[i]));
    gerr = std::max(gerr, std::abs(complex(gx[i], gy[i]) - gr[i]));
  }
  CHECK(err <= 1e-13 * max_abs(ur));
  CHECK(gerr <= 1e-13 * max_abs(gr));
}

TEST_CASE("circle_p2m equals p2m of charges equally spaced on a circle") {
  std::mt19937_64 rng(10);
  std::uniform_real_distribution<double> U(-1, 1);
  const double cx = 0.4, cy = -1.2, R = 1.7, theta0 = 2.5;
  for (int n : {2, 8, 30, 72, 144}) {
    CAPTURE(n);
    const int terms = n / 2 + 1;
    std::vector<double> x(n), y(n), q(n);
    for (int j = 0; j < n; ++j) {
      x[j] = cx + R * std::cos(theta0 + 2 * M_PI * j / n);
      y[j] = cy + R * std::sin(theta0 + 2 * M_PI * j / n);
      q[j] = U(rng);
    }
    const ExpansionTables T(terms);
    std::vector<complex> a(terms), b(terms, complex(7, 7));  // circle_p2m sets, not adds
    p2m(T, {x, y, q, {}, {}}, cx, cy, R, a);
    circle_p2m(CircleTable(n, terms), q, theta0, b);
    double scale = 0;
    for (auto v : a) scale = std::max(scale, std::abs(v));
    for (int k = 0; k < terms; ++k) CHECK(std::abs(a[k] - b[k]) <= 1e-13 * scale);
  }
}

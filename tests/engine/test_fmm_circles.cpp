// The FMM on circles (FmmCircles): a circle's field is the exact integral of the
// trigonometric interpolant of its charges, and its own nodes get nothing from it; free
// points (a wall's dipoles) are summed as points. The reference upsamples every
// interpolant to 1024 points and sums them directly, circle by circle.
#include <doctest/doctest.h>

#include <cmath>
#include <mrfluid/engine/fmm_evaluator.hpp>
#include <mrfluid/fmm/p2p.hpp>
#include <numbers>
#include <random>

using namespace mrf;
using fmm::complex;
using std::numbers::pi;

namespace {

struct Scene {
  std::vector<double> x, y, q;
  std::vector<complex> d;
  std::vector<std::uint8_t> kinds;
  std::vector<std::uint32_t> begin;  // circles' offsets
  std::vector<double> cx, cy, radius, zone;
  std::vector<int> owner;  // circle of each source, -1 for free points
  FmmCircles circles() const { return {begin, cx, cy, radius, zone}; }
};

// `count` circles of radius 1 at gaps of at least 0.1, 8-72 nodes each, random
// charges; below them a line of 150 free points with dipoles. Zones for accuracy eps.
Scene scene(int count, double eps, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0, 1);
  const int counts[] = {8, 16, 24, 48, 72};
  Scene s;
  while (int(s.cx.size()) < count) {
    const double x = 1.1 + 30 * U(rng), y = 1.1 + 8 * U(rng);
    bool ok = true;
    for (std::size_t k = 0; k < s.cx.size(); ++k)
      ok = ok && std::hypot(x - s.cx[k], y - s.cy[k]) >= 2.1;
    if (ok) s.cx.push_back(x), s.cy.push_back(y);
  }
  for (int k = 0; k < count; ++k) {
    const int n = counts[rng() % 5];
    s.begin.push_back(std::uint32_t(s.x.size()));
    s.radius.push_back(1.0);
    // The nodes as points alias the interpolant's first modes onto terms n - 1 and up:
    // at distance r their gradient errs by about n (R / r)^(n - 2) of the circle's own.
    // The zone ends where that is 1e-3 eps (1e-2 was not enough at eps = 1e-10).
    s.zone.push_back(std::exp(std::log(1000 * n / eps) / (n - 2)));
    const double theta0 = 2 * pi * U(rng);
    for (int j = 0; j < n; ++j) {
      s.x.push_back(s.cx[k] + std::cos(theta0 + 2 * pi * j / n));
      s.y.push_back(s.cy[k] + std::sin(theta0 + 2 * pi * j / n));
      s.q.push_back(2 * U(rng) - 1);
      s.d.push_back(0);
      s.kinds.push_back(FmmEvaluator::charge_source);
      s.owner.push_back(k);
    }
  }
  s.begin.push_back(std::uint32_t(s.x.size()));
  for (int j = 0; j < 150; ++j) {
    s.x.push_back(0.05 + 0.21 * j);
    s.y.push_back(-0.02);
    s.q.push_back(0);
    s.d.emplace_back(2 * U(rng) - 1, 2 * U(rng) - 1);
    s.kinds.push_back(FmmEvaluator::dipole_source);
    s.owner.push_back(-1);
  }
  return s;
}

// Potential and gradient at every source: each circle's interpolant upsampled to N
// points (its charges times n / N), summed at the targets off that circle; the free
// points' dipoles summed at every target but themselves.
void reference(const Scene& s, std::vector<double>& u, std::vector<complex>& g) {
  const std::size_t n_all = s.x.size();
  u.assign(n_all, 0.0), g.assign(n_all, complex(0));
  std::vector<double> ut(n_all);
  std::vector<complex> gt(n_all);
  constexpr int N = 1024;
  for (std::size_t k = 0; k + 1 < s.begin.size(); ++k) {
    const std::uint32_t b = s.begin[k], n = s.begin[k + 1] - b;
    const double theta0 = std::atan2(s.y[b] - s.cy[k], s.x[b] - s.cx[k]);
    // Fourier coefficients of the interpolant in phi = theta - theta0, the Nyquist
    // mode a cosine.
    std::vector<complex> c(n / 2 + 1);
    for (std::uint32_t m = 0; m <= n / 2; ++m)
      for (std::uint32_t j = 0; j < n; ++j)
        c[m] += s.q[b + j] * std::polar(1.0, -2 * pi * double(m * j) / n) / double(n);
    std::vector<double> fx(N), fy(N), fq(N);
    for (int i = 0; i < N; ++i) {
      const double phi = 2 * pi * i / N;
      double v = c[0].real() + c[n / 2].real() * std::cos(n / 2 * phi);
      for (std::uint32_t m = 1; m < n / 2; ++m) v += 2 * (c[m] * std::polar(1.0, m * phi)).real();
      fx[i] = s.cx[k] + std::cos(theta0 + phi), fy[i] = s.cy[k] + std::sin(theta0 + phi);
      fq[i] = v * double(n) / N;
    }
    fmm::direct_sum({fx, fy}, {fq, {}}, {s.x, s.y}, ut, gt);
    for (std::size_t t = 0; t < n_all; ++t)
      if (s.owner[t] != int(k)) u[t] += ut[t], g[t] += gt[t];
  }
  const std::size_t f = s.begin.back();
  std::vector<double> zq(n_all - f, 0.0);
  fmm::direct_sum({std::span(s.x).subspan(f), std::span(s.y).subspan(f)},
                  {{}, std::span(s.d).subspan(f)}, {s.x, s.y}, ut, gt);
  for (std::size_t t = 0; t < n_all; ++t) u[t] += ut[t], g[t] += gt[t];
}

double max_error(std::span<const double> a, std::span<const double> b) {
  double e = 0, m = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    e = std::max(e, std::abs(a[i] - b[i])), m = std::max(m, std::abs(b[i]));
  return e / m;
}
double max_error(std::span<const complex> a, std::span<const complex> b) {
  double e = 0, m = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    e = std::max(e, std::abs(a[i] - b[i])), m = std::max(m, std::abs(b[i]));
  return e / m;
}

}  // namespace

TEST_CASE("fmm on circles: the interpolants' exact fields, own circles left out") {
  for (double eps : {1e-6, 1e-10}) {
    CAPTURE(eps);
    const Scene s = scene(30, eps, 11);
    std::vector<double> ur;
    std::vector<complex> gr;
    reference(s, ur, gr);
    auto sched = std::make_shared<engine::Scheduler>(2);
    FmmEvaluator fmm(FmmEvaluator::OnCircles{}, sched, {s.x, s.y}, s.circles(), {.eps = eps});
    fmm.strengths_at(s.kinds);
    std::vector<double> u(s.x.size());
    std::vector<complex> g(s.x.size());
    fmm.evaluate({s.q, s.d}, u, g);
    CHECK(max_error(u, ur) < eps);
    CHECK(max_error(g, gr) < eps);

    // A looser evaluation on the same plan: the series are cut shorter too.
    fmm.evaluate({s.q, s.d}, u, g, 1e-4);
    CHECK(max_error(u, ur) < 1e-4);
    CHECK(max_error(g, gr) < 1e-4);

    // The boundary-integral pattern: the gradient alone on the circles, the potential
    // alone on the free points (leaves that hold both).
    std::vector<std::uint8_t> want(s.x.size(), FmmEvaluator::gradient_output);
    for (std::size_t i = s.begin.back(); i < s.x.size(); ++i)
      want[i] = FmmEvaluator::potential_output;
    fmm.outputs_at(want);
    fmm.evaluate({s.q, s.d}, u, g);
    const std::size_t f = s.begin.back();
    CHECK(max_error(std::span(g).first(f), std::span<const complex>(gr).first(f)) < eps);
    CHECK(max_error(std::span(u).subspan(f), std::span<const double>(ur).subspan(f)) < eps);
    CHECK(std::isnan(u[0]));
  }
}

TEST_CASE("fmm on circles: moved with their nodes, 1 and 2 threads bitwise") {
  const double eps = 1e-8;
  Scene s = scene(24, eps, 12);
  auto run = [&](int threads, Scene& at, bool move) {
    auto sched = std::make_shared<engine::Scheduler>(threads);
    const Scene start = scene(24, eps, 12);
    FmmEvaluator fmm(FmmEvaluator::OnCircles{}, sched, {start.x, start.y}, start.circles(),
                     {.eps = eps});
    fmm.strengths_at(at.kinds);
    if (move) fmm.move_points({at.x, at.y}, at.circles());
    std::vector<double> u(at.x.size());
    std::vector<complex> g(at.x.size());
    fmm.evaluate({at.q, at.d}, u, g);
    return std::pair(u, g);
  };
  // Every circle moves by up to 0.04 (its nodes with it), the gaps stay above 0.02.
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> U(-0.02, 0.02);
  for (std::size_t k = 0; k + 1 < s.begin.size(); ++k) {
    const double dx = U(rng), dy = U(rng);
    s.cx[k] += dx, s.cy[k] += dy;
    for (std::uint32_t i = s.begin[k]; i < s.begin[k + 1]; ++i) s.x[i] += dx, s.y[i] += dy;
  }
  std::vector<double> ur;
  std::vector<complex> gr;
  reference(s, ur, gr);
  const auto [u1, g1] = run(1, s, true);
  const auto [u2, g2] = run(2, s, true);
  CHECK(max_error(u1, ur) < eps);
  CHECK(max_error(g1, gr) < eps);
  CHECK(u1 == u2);
  CHECK(g1 == g2);
}

TEST_CASE("fmm on circles: bad circles and dipoles on them are refused") {
  const Scene s = scene(3, 1e-6, 14);
  auto sched = std::make_shared<engine::Scheduler>(1);
  std::vector<std::uint32_t> odd = {0, 7, s.begin[2], s.begin[3]};
  FmmCircles c = s.circles();
  c.begin = odd;
  CHECK_THROWS_AS(FmmEvaluator(FmmEvaluator::OnCircles{}, sched, {s.x, s.y}, c),
                  std::invalid_argument);
  FmmEvaluator fmm(FmmEvaluator::OnCircles{}, sched, {s.x, s.y}, s.circles());
  std::vector<std::uint8_t> kinds = s.kinds;
  kinds[0] |= FmmEvaluator::dipole_source;
  CHECK_THROWS_AS(fmm.strengths_at(kinds), std::invalid_argument);
  std::vector<double> u(s.x.size());
  std::vector<complex> g(s.x.size());
  CHECK_THROWS_AS(fmm.evaluate({s.q, s.d}, u, g), std::invalid_argument);  // not declared
}

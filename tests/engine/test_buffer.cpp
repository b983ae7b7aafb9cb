// The pool behind the FMM's coefficient buffers (engine/detail/buffer.hpp): a freed
// block serves the next buffer that fits, never one more than twice its size, and a
// buffer always starts value-initialised whatever the block held.
#include <doctest/doctest.h>

#include <complex>
#include <mrfluid/engine/detail/buffer.hpp>
#include <mrfluid/engine/scheduler.hpp>

using mrf::engine::detail::Buffer;
using mrf::engine::detail::give_block;
using mrf::engine::detail::take_block;

constexpr std::size_t MiB = std::size_t{1} << 20;

TEST_CASE("a freed block serves the next request of its size, not a much smaller one") {
  std::size_t six = 6 * MiB;
  void* a = take_block(six);
  REQUIRE(six == 6 * MiB);
  give_block(a, six);
  std::size_t again = 6 * MiB;
  void* b = take_block(again);
  CHECK(b == a);
  CHECK(again == 6 * MiB);
  give_block(b, again);
  // 2 MiB may not hold a 6 MiB block; 4 MiB may, and learns the block's size.
  std::size_t two = 2 * MiB, four = 4 * MiB;
  void* c = take_block(two);
  CHECK(c != a);
  void* d = take_block(four);
  CHECK(d == a);
  CHECK(four == 6 * MiB);
  give_block(c, two);
  give_block(d, four);
}

TEST_CASE("a buffer on a reused block starts at zero") {
  mrf::engine::Scheduler scheduler(2);
  const std::size_t n = 300000;  // 4.6 MiB of complex values
  const std::complex<double>* first = nullptr;
  {
    Buffer<std::complex<double>> buf;
    scheduler.execute([&] { buf.assign(n); });
    for (std::size_t i = 0; i < n; ++i) buf[i] = {1.0 + i, -2.0};
    first = buf.data();
  }
  Buffer<std::complex<double>> next;
  scheduler.execute([&] { next.assign(n); });
  CHECK(next.data() == first);  // the pool handed the same block back
  std::size_t nonzero = 0;
  for (std::size_t i = 0; i < n; ++i) nonzero += next[i] != std::complex<double>(0.0);
  CHECK(nonzero == 0);
  CHECK(next.size() == n);
}

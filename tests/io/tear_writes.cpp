// LD_PRELOAD shim for tests/io/check_resume.py `tear`: kills the process (SIGKILL) at its
// TEAR_AT-th write to a file named trajectory.h5, so that the test can stop a run at each
// write call of a frame's flush in turn, where a random kill lands only now and then.
// With TEAR_COUNT=FILE it appends the number of such writes to FILE at exit.
#include <dlfcn.h>
#include <sys/types.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace {

long writes = 0, limit = -1;

bool to_trajectory(int fd) {
  char link[64], target[4096];
  snprintf(link, sizeof link, "/proc/self/fd/%d", fd);
  const ssize_t n = readlink(link, target, sizeof target - 1);
  if (n <= 0) return false;
  target[n] = 0;
  const std::size_t len = std::strlen(target), want = std::strlen("trajectory.h5");
  return len >= want && std::strcmp(target + len - want, "trajectory.h5") == 0;
}

void count(int fd) {
  if (limit < 0) {
    const char* at = std::getenv("TEAR_AT");
    limit = at ? std::atol(at) : 0;
  }
  if (to_trajectory(fd) && ++writes == limit) std::raise(SIGKILL);
}

template <class F>
F next(const char* name) {
  return reinterpret_cast<F>(dlsym(RTLD_NEXT, name));
}

struct Report {
  ~Report() {
    const char* file = std::getenv("TEAR_COUNT");
    if (!file) return;
    if (std::FILE* f = std::fopen(file, "a")) std::fprintf(f, "%ld\n", writes), std::fclose(f);
  }
} report;

}  // namespace

extern "C" {

ssize_t pwrite(int fd, const void* buf, size_t n, off_t offset) {
  static const auto real = next<ssize_t (*)(int, const void*, size_t, off_t)>("pwrite");
  count(fd);
  return real(fd, buf, n, offset);
}

ssize_t pwrite64(int fd, const void* buf, size_t n, off_t offset) {
  static const auto real = next<ssize_t (*)(int, const void*, size_t, off_t)>("pwrite64");
  count(fd);
  return real(fd, buf, n, offset);
}

ssize_t write(int fd, const void* buf, size_t n) {
  static const auto real = next<ssize_t (*)(int, const void*, size_t)>("write");
  count(fd);
  return real(fd, buf, n);
}
}

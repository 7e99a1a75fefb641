// SPDX-License-Identifier: Apache-2.0
// The machine's memory bandwidth on one core, as STREAM's triad measures it
// (a[i] = b[i] + s * c[i], three arrays of doubles well beyond the caches,
// 24 bytes moved per element): the yardstick the end-to-end finish bench
// reports its rate against. Prints "triad GB/s X" (best of the repeats).
// Run: build/bench/bench_triad [MiB per array, default 256]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

int main(int argc, char** argv) {
  const std::size_t mib = argc > 1 ? std::strtoul(argv[1], nullptr, 10) : 256;
  const std::size_t n = mib * (1u << 20) / sizeof(double);
  std::vector<double> a(n, 0.0), b(n, 1.0), c(n, 2.0);
  const double s = 3.0;
  double best = 1e30;
  for (int repeat = 0; repeat < 8; ++repeat) {
    const auto t0 = std::chrono::steady_clock::now();
    for (std::size_t i = 0; i < n; ++i) a[i] = b[i] + s * c[i];
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  // Reading a[] back keeps the compiler from dropping the loop.
  if (a[n / 2] != 7.0) return 1;
  std::printf("triad GB/s %.2f\n", 3.0 * sizeof(double) * static_cast<double>(n) / best / 1e9);
  return 0;
}

// SPDX-License-Identifier: Apache-2.0
#include "plugins/raycast/preintegration.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <mutex>

namespace kiln::render::raycast {
namespace {

struct Rgba {
  double r = 0, g = 0, b = 0, a = 0;
};

// Front-to-back "over" of premultiplied colours: `front` in front of `back`.
Rgba over(const Rgba& front, const Rgba& back) {
  const double t = 1 - front.a;
  return {front.r + t * back.r, front.g + t * back.g, front.b + t * back.b, front.a + t * back.a};
}

// Sub-samples per table bin a step crosses: the transfer function is linear
// in a bin, so its colour and opacity are smooth there and four midpoints
// leave an error far below the table's own quantization (1/511 of the range).
constexpr int kSubSamples = 4;

}  // namespace

PreIntegrationTable::PreIntegrationTable(const std::vector<StraightRgba>& samples, double exponent)
    : samples_(samples), exponent_(exponent) {
  constexpr int n = kEntries, bins = kEntries - 1;
  entries_.assign(static_cast<std::size_t>(n) * n, PremultipliedRgba{});
  // Sub-sample s of bin k sits at position k + (s + 0.5) / kSubSamples; its
  // straight colour, and log(1 - alpha) per opacity unit (alpha 1: -inf).
  struct SubSample {
    double r, g, b, logTransmit;
  };
  std::vector<SubSample> sub(static_cast<std::size_t>(bins) * kSubSamples);
  for (int k = 0; k < bins; ++k)
    for (int s = 0; s < kSubSamples; ++s) {
      const double w = (s + 0.5) / kSubSamples;
      const StraightRgba &p = samples[static_cast<std::size_t>(k)], &q = samples[static_cast<std::size_t>(k + 1)];
      const auto lerp = [w](double x, double y) { return x + w * (y - x); };
      const double a = std::clamp(lerp(p.a, q.a), 0.0, 1.0);
      sub[static_cast<std::size_t>(k * kSubSamples + s)] = {lerp(p.r, q.r), lerp(p.g, q.g), lerp(p.b, q.b),
                                                             a >= 1 ? -HUGE_VAL : std::log1p(-a)};
    }
  const auto entry = [&](int front, int back) -> PremultipliedRgba& {
    return entries_[static_cast<std::size_t>(front) * n + static_cast<std::size_t>(back)];
  };
  const auto store = [](const Rgba& c) {
    return PremultipliedRgba{static_cast<float>(c.r), static_cast<float>(c.g), static_cast<float>(c.b),
                             static_cast<float>(c.a)};
  };
  // A constant value: one exactly corrected opacity for the whole step.
  for (int i = 0; i < n; ++i) {
    const StraightRgba& c = samples[static_cast<std::size_t>(i)];
    const double a = std::clamp(static_cast<double>(c.a), 0.0, 1.0);
    const double alpha = a >= 1 ? 1.0 : -std::expm1(exponent * std::log1p(-a));
    entry(i, i) = store({alpha * c.r, alpha * c.g, alpha * c.b, alpha});
  }
  // A step from position i to i + d (or back) crosses d bins, each over 1/d
  // of its length. Bins composite front to back; windows of 2^p bins are
  // built by doubling, so each entry is log2(d) "over"s, not d.
#pragma omp parallel
  {
    std::vector<std::vector<Rgba>> up, down;  // [p][i]: bins i .. i + 2^p - 1, crossed upwards / downwards
#pragma omp for schedule(dynamic, 4)
    for (int d = 1; d < n; ++d) {
      const double exponentPerSub = exponent / (static_cast<double>(d) * kSubSamples);
      up.assign(1, std::vector<Rgba>(bins)), down.assign(1, std::vector<Rgba>(bins));
      for (int k = 0; k < bins; ++k) {
        Rgba rising, falling;
        for (int s = 0; s < kSubSamples; ++s) {
          const SubSample& u = sub[static_cast<std::size_t>(k * kSubSamples + s)];
          const double alpha = std::isinf(u.logTransmit) ? 1.0 : -std::expm1(exponentPerSub * u.logTransmit);
          rising = over(rising, {alpha * u.r, alpha * u.g, alpha * u.b, alpha});
          const SubSample& v = sub[static_cast<std::size_t>(k * kSubSamples + kSubSamples - 1 - s)];
          const double beta = std::isinf(v.logTransmit) ? 1.0 : -std::expm1(exponentPerSub * v.logTransmit);
          falling = over(falling, {beta * v.r, beta * v.g, beta * v.b, beta});
        }
        up[0][static_cast<std::size_t>(k)] = rising, down[0][static_cast<std::size_t>(k)] = falling;
      }
      for (int p = 1; (1 << p) <= d; ++p) {
        const int half = 1 << (p - 1), width = 1 << p;
        up.emplace_back(bins), down.emplace_back(bins);
        for (int i = 0; i + width <= bins; ++i) {
          const auto si = static_cast<std::size_t>(i), sh = static_cast<std::size_t>(i + half);
          up[p][si] = over(up[p - 1][si], up[p - 1][sh]);
          down[p][si] = over(down[p - 1][sh], down[p - 1][si]);  // the higher bins come first going down
        }
      }
      for (int i = 0; i + d < n; ++i) {
        Rgba rising, falling;
        int lo = i, hi = i + d;
        for (int p = static_cast<int>(up.size()) - 1; p >= 0; --p)
          if (d & (1 << p)) {
            rising = over(rising, up[static_cast<std::size_t>(p)][static_cast<std::size_t>(lo)]);
            lo += 1 << p;
            hi -= 1 << p;
            falling = over(falling, down[static_cast<std::size_t>(p)][static_cast<std::size_t>(hi)]);
          }
        entry(i, i + d) = store(rising);
        entry(i + d, i) = store(falling);
      }
    }
  }
  findClearRuns();
}

void PreIntegrationTable::findClearRuns() {
  constexpr int n = kEntries;
  const auto zero = [](const PremultipliedRgba& e) {  // +0 in every channel, bit for bit
    static constexpr PremultipliedRgba kZero{};
    return std::memcmp(&e, &kZero, sizeof e) == 0;
  };
  for (int from = 0; from < n;) {
    if (samples_[static_cast<std::size_t>(from)].a != 0) {
      ++from;
      continue;
    }
    int to = from;
    while (to + 1 < n && samples_[static_cast<std::size_t>(to + 1)].a == 0) ++to;
    bool clear = to > from;  // a single position holds no step's four entries
    for (int i = from; clear && i <= to; ++i)
      for (int j = from; clear && j <= to; ++j)
        clear = zero(entries_[static_cast<std::size_t>(i) * n + static_cast<std::size_t>(j)]);
    if (clear) clearRuns_.push_back({from, to});
    from = to + 1;
  }
  std::stable_sort(clearRuns_.begin(), clearRuns_.end(),
                   [](const ClearRun& x, const ClearRun& y) { return x.to - x.from > y.to - y.from; });
}

std::shared_ptr<const PreIntegrationTable> PreIntegrationTable::get(const std::vector<StraightRgba>& samples,
                                                                    double exponent) {
  static std::mutex mutex;
  static std::vector<std::shared_ptr<const PreIntegrationTable>> recent;  // most recent last
  constexpr std::size_t kKept = 4;  // 4 MiB each
  {
    const std::lock_guard lock(mutex);
    for (auto it = recent.begin(); it != recent.end(); ++it)
      if ((*it)->exponent() == exponent && (*it)->samples() == samples) {
        auto found = *it;
        recent.erase(it);
        recent.push_back(found);
        return found;
      }
  }
  auto table = std::make_shared<const PreIntegrationTable>(samples, exponent);
  const std::lock_guard lock(mutex);
  if (recent.size() >= kKept) recent.erase(recent.begin());
  recent.push_back(table);
  return table;
}

}  // namespace kiln::render::raycast

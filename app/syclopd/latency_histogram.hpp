// A latency histogram in fixed memory: log-spaced bins (4 per octave, 1 us .. ~17 min), exact
// count, mean, min and max, quantiles to within a bin (19 %). Recording is a few integer ops.
#pragma once

#include <array>
#include <cstdint>

#include "syclop/hal/clock.hpp"

namespace syclop {

class LatencyHistogram {
 public:
  // Bin b >= 4 holds [ (4 + b % 4) << (b / 4 - 2), (5 + b % 4) << (b / 4 - 2) ) microseconds; bins
  // 0..3 hold 0, 1, 2, 3 us. 4 bins per power of two bound a quantile's error by 2^(1/4) - 1.
  static constexpr int kBins = 120;

  void record(MonoNs ns);
  void clear() { *this = LatencyHistogram(); }

  std::uint64_t count() const { return count_; }
  MonoNs min() const { return count_ ? min_ : 0; }
  MonoNs max() const { return max_; }
  MonoNs mean() const { return count_ ? MonoNs(sumNs_ / count_) : 0; }
  // The upper edge of the bin holding the q-quantile (0 < q <= 1), ns; 0 when empty. Clamped to
  // max(), so a quantile never exceeds the largest value seen.
  MonoNs quantile(double q) const;

  static int binOf(MonoNs ns);
  static MonoNs binUpperNs(int bin);

 private:
  std::array<std::uint32_t, kBins> bins_{};
  std::uint64_t count_ = 0;
  std::uint64_t sumNs_ = 0;
  MonoNs min_ = 0;
  MonoNs max_ = 0;
};

}  // namespace syclop

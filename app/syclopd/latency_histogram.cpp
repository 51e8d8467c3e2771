// Log-binned latency histogram: the bin is the microsecond value's top bit and the two below it.
#include "latency_histogram.hpp"

#include <bit>

namespace syclop {

int LatencyHistogram::binOf(MonoNs ns) {
  const std::uint64_t us = ns > 0 ? std::uint64_t(ns) / 1000 : 0;
  if (us < 4) return int(us);
  const int msb = 63 - std::countl_zero(us);  // >= 2
  const int sub = int((us >> (msb - 2)) & 3);
  const int bin = 4 * (msb - 1) + sub;
  return bin < kBins ? bin : kBins - 1;
}

MonoNs LatencyHistogram::binUpperNs(int bin) {
  if (bin < 4) return MonoNs(bin + 1) * 1000;
  const int msb = bin / 4 + 1;
  const int sub = bin % 4;
  return MonoNs((std::uint64_t(5 + sub) << (msb - 2)) * 1000);
}

void LatencyHistogram::record(MonoNs ns) {
  if (ns < 0) ns = 0;
  ++bins_[std::size_t(binOf(ns))];
  if (count_ == 0 || ns < min_) min_ = ns;
  if (ns > max_) max_ = ns;
  ++count_;
  sumNs_ += std::uint64_t(ns);
}

MonoNs LatencyHistogram::quantile(double q) const {
  if (count_ == 0) return 0;
  const double want = q * double(count_);
  std::uint64_t seen = 0;
  for (int b = 0; b < kBins; ++b) {
    seen += bins_[std::size_t(b)];
    if (double(seen) >= want && seen > 0) {
      const MonoNs upper = binUpperNs(b);
      return upper < max_ ? upper : max_;
    }
  }
  return max_;
}

}  // namespace syclop

// Per-frame timing for the benchmarks: percentiles of samples taken one iteration at a time,
// and the plain copy of a frame that extraction is measured against in the same run.
#pragma once

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <string>
#include <vector>

#include "syclop/algo/core/image.hpp"

namespace syclop::bench {

using Clock = std::chrono::steady_clock;
inline double microsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
}

// Samples of one quantity, one per iteration; reserve before the loop so that recording
// allocates nothing.
class Samples {
 public:
  Samples() { v_.reserve(1 << 20); }
  // Past 2^20 samples the rest are not kept (a run that long is not what these are for).
  void add(double x) {
    if (v_.size() < v_.capacity()) v_.push_back(x);
  }
  bool empty() const { return v_.empty(); }
  // Sorts in place; p in [0, 1].
  double percentile(double p) {
    if (v_.empty()) return 0;
    std::sort(v_.begin(), v_.end());
    return v_[std::min(v_.size() - 1, std::size_t(p * double(v_.size())))];
  }
  // <name>_p50_us and <name>_p99_us.
  void report(benchmark::State& state, const std::string& name) {
    state.counters[name + "_p50_us"] = percentile(0.50);
    state.counters[name + "_p99_us"] = percentile(0.99);
  }

 private:
  std::vector<double> v_;
};

// Median time of a plain copy of `frame` (microseconds), over many copies: the floor of any
// one-pass method, measured in the same run as what is compared with it.
inline double copyFrameUs(const Image& frame) {
  Image dst(frame.width(), frame.height());
  const std::size_t bytes = std::size_t(frame.width()) * frame.height();
  Samples s;
  for (int k = 0; k < 2000; ++k) {
    const auto t0 = Clock::now();
    std::memcpy(dst.data(), frame.data(), bytes);
    benchmark::DoNotOptimize(dst.data());
    benchmark::ClobberMemory();
    s.add(microsSince(t0));
  }
  return s.percentile(0.5);
}

// copy_us, and the p50 and p99 of `samples` as multiples of it (x_copy_p50, x_copy_p99).
inline void reportAgainstCopy(benchmark::State& state, Samples& samples, double copyUs) {
  state.counters["copy_us"] = copyUs;
  state.counters["x_copy_p50"] = samples.percentile(0.50) / copyUs;
  state.counters["x_copy_p99"] = samples.percentile(0.99) / copyUs;
}

}  // namespace syclop::bench

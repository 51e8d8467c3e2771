// Parts of syclopd apart from the loop: the latency histogram's bins and quantiles, and the
// board's configuration files, which must load as they are shipped.
#include <gtest/gtest.h>

#include <random>

#include "daemon_config.hpp"
#include "latency_histogram.hpp"

namespace syclop {
namespace {

// Every value lands in the bin whose range holds it, and a quantile is within one bin (19 %)
// above the exact order statistic, never above the maximum.
TEST(LatencyHistogram, BinsHoldTheirValuesAndQuantilesAreWithinABin) {
  for (MonoNs us : {0, 1, 3, 4, 5, 7, 8, 9, 15, 16, 1000, 12345, 999999, 40000000}) {
    const int b = LatencyHistogram::binOf(us * 1000);
    EXPECT_LT(us * 1000, LatencyHistogram::binUpperNs(b)) << us;
    if (b > 0) {
      EXPECT_GE(us * 1000, LatencyHistogram::binUpperNs(b - 1)) << us;
    }
  }
  std::mt19937 rng(7);
  std::lognormal_distribution<double> dist(std::log(12000.0), 0.5);  // ~12 ms, microseconds
  LatencyHistogram h;
  std::vector<MonoNs> values;
  for (int i = 0; i < 5000; ++i) {
    values.push_back(MonoNs(dist(rng)) * 1000);
    h.record(values.back());
  }
  std::sort(values.begin(), values.end());
  for (double q : {0.5, 0.9, 0.99}) {
    const MonoNs exact = values[std::size_t(q * double(values.size())) - 1];
    EXPECT_GE(h.quantile(q), exact) << q;
    EXPECT_LE(double(h.quantile(q)), double(exact) * 1.19 + 1000) << q;
  }
  EXPECT_EQ(h.quantile(1.0), values.back());
  EXPECT_EQ(h.count(), 5000u);
  EXPECT_EQ(h.min(), values.front());
}

TEST(DaemonConfig, BoardConfigurationsLoad) {
  for (const char* name : {"syclopd.toml", "replay-table4.toml"}) {
    const std::string path = std::string(SYCLOP_SOURCE_DIR "/board/config/") + name;
    Result<DaemonConfig> c = loadDaemonConfig(path);
    ASSERT_TRUE(c.ok()) << c.error().message;
    EXPECT_EQ(c->baseId, 0x680u) << name;
    // Relative to the file's folder: /etc/syclop/sensors/... once installed (board/README.md).
    EXPECT_TRUE(c->sensorFile.ends_with("sensors/syclop-paper.toml")) << c->sensorFile;
  }
}

// Property: the required sensor.file given as an empty string is refused like a missing one
// (found by fuzz_daemon_config: the daemon started without a sensor path).
TEST(DaemonConfig, EmptySensorFileIsRefused) {
  const std::string text =
      "[sensor]\nfile = \"\"\n[camera]\nsource = \"v4l2\"\ncard = \"vivid\"\n"
      "[trigger]\nmode = \"free-running\"\n[can]\nsink = \"candump\"\n";
  const Result<DaemonConfig> c = parseDaemonConfig(text, "/etc/syclop/d.toml");
  ASSERT_FALSE(c.ok());
  EXPECT_EQ(c.error().message,
            "/etc/syclop/d.toml:2: key 'sensor.file' = \"\": must name a file (it is required)");
}

}  // namespace
}  // namespace syclop

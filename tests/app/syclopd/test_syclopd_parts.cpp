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
  for (const char* name : {"syclopd.toml", "replay-table4.toml", "replay-table4-soak.toml"}) {
    const std::string path = std::string(SYCLOP_SOURCE_DIR "/board/config/") + name;
    Result<DaemonConfig> c = loadDaemonConfig(path);
    ASSERT_TRUE(c.ok()) << c.error().message;
    EXPECT_EQ(c->baseId, 0x680u) << name;
    // Relative to the file's folder: /etc/syclop/sensors/... once installed (board/README.md).
    EXPECT_TRUE(c->sensorFile.ends_with("sensors/syclop-paper.toml")) << c->sensorFile;
  }
}

// The robot's configuration hands exposure to the firmware; a recording has none to set.
TEST(DaemonConfig, RobotConfigurationEnablesTheExposureController) {
  Result<DaemonConfig> robot = loadDaemonConfig(SYCLOP_SOURCE_DIR "/board/config/syclopd.toml");
  ASSERT_TRUE(robot.ok()) << robot.error().message;
  EXPECT_TRUE(robot->exposure.enabled);
  Result<DaemonConfig> replay =
      loadDaemonConfig(SYCLOP_SOURCE_DIR "/board/config/replay-table4.toml");
  ASSERT_TRUE(replay.ok()) << replay.error().message;
  EXPECT_FALSE(replay->exposure.enabled);
}

// A v4l2 camera's configuration, parsed as t.toml, with `keys` in `section` (from line 11).
Result<DaemonConfig> parseWith(const std::string& section, const std::string& keys) {
  const std::string text =
      "[sensor]\nfile = \"s.toml\"\n[trigger]\nmode = \"free-running\"\n"
      "[can]\nsink = \"socketcan\"\n[camera]\nsource = \"v4l2\"\ndevice = \"/dev/video0\"\n[" +
      section + "]\n" + keys;
  return parseDaemonConfig(text, "t.toml");
}

// [exposure] keys are typed and ranged like the others, and the limits must be consistent.
TEST(DaemonConfig, ExposureKeysNameTheKeyInTheirErrors) {
  auto error = [](const std::string& exposure) {
    Result<DaemonConfig> c = parseWith("exposure", exposure);
    return c.ok() ? std::string("ok") : c.error().message;
  };
  EXPECT_EQ(error("enabled = true\ntarget_brightness = 120\nmax_exposure_us = 20000\n"), "ok");
  EXPECT_EQ(error("target_brightness = 300\n"),
            "t.toml:11: key 'exposure.target_brightness' = 300: must be 10 .. 245");
  EXPECT_EQ(error("every_frames = 2.5\n"),
            "t.toml:11: key 'exposure.every_frames' = 2.5: must be an integer");
  EXPECT_EQ(error("max_step = 1\n"), "t.toml:11: key 'exposure.max_step' = 1: must be 1.05 .. 16");
  EXPECT_EQ(error("min_exposure_us = 5000\nmax_exposure_us = 1000\n"),
            "t.toml:12: key 'exposure.max_exposure_us' = 1000: must be >= "
            "exposure.min_exposure_us");
  EXPECT_EQ(error("min_gain = 10\n"),
            "t.toml: key 'exposure.max_gain' must be >= exposure.min_gain");
  EXPECT_EQ(error("target_brightness = 230\n"),
            "t.toml: key 'exposure.white_level' must be above exposure.target_brightness + "
            "exposure.tolerance");
  EXPECT_EQ(error("target = 100\n"), "t.toml:11: unknown key 'exposure.target'");
}

// loop.search_threads: the robot's configuration runs the global search on two threads; the
// key is ranged like every integer key, and one thread without it.
TEST(DaemonConfig, SearchThreadsAreRanged) {
  Result<DaemonConfig> robot = loadDaemonConfig(SYCLOP_SOURCE_DIR "/board/config/syclopd.toml");
  ASSERT_TRUE(robot.ok()) << robot.error().message;
  EXPECT_EQ(robot->searchThreads, 2);
  auto parsed = [](const std::string& loop) {
    Result<DaemonConfig> c = parseWith("loop", loop);
    return c.ok() ? "ok " + std::to_string(c->searchThreads) : c.error().message;
  };
  EXPECT_EQ(parsed(""), "ok 1");
  EXPECT_EQ(parsed("search_threads = 4\n"), "ok 4");
  EXPECT_EQ(parsed("search_threads = 0\n"),
            "t.toml:11: key 'loop.search_threads' = 0: must be 1 .. 16");
  EXPECT_EQ(parsed("search_threads = 2.5\n"),
            "t.toml:11: key 'loop.search_threads' = 2.5: must be an integer");
}

// camera.replay_frames (a replay of that many frames, the folder again as often as needed) is
// ranged like every integer key, and refused where it means nothing.
TEST(DaemonConfig, ReplayFramesIsRangedAndForAFiniteReplayOnly) {
  auto error = [](const std::string& camera) {
    const std::string text =
        "[sensor]\nfile = \"s.toml\"\n[trigger]\nmode = \"free-running\"\n"
        "[can]\nsink = \"candump\"\n[camera]\n" +
        camera;
    Result<DaemonConfig> c = parseDaemonConfig(text, "t.toml");
    return c.ok() ? "ok " + std::to_string(c->replayFrames) : c.error().message;
  };
  const std::string replay = "source = \"replay\"\nreplay_dir = \"f\"\n";
  EXPECT_EQ(error(replay + "replay_frames = 10000\n"), "ok 10000");
  EXPECT_EQ(error(replay), "ok 0");
  EXPECT_EQ(error(replay + "replay_frames = 0\n"),
            "t.toml:10: key 'camera.replay_frames' = 0: must be 1 .. 1000000000");
  EXPECT_EQ(error(replay + "replay_frames = 1e4\n"),
            "t.toml:10: key 'camera.replay_frames' = 1e4: must be an integer");
  EXPECT_EQ(error(replay + "replay_frames = 100\nreplay_loop = true\n"),
            "t.toml:10: key 'camera.replay_frames' = 100: cannot be given with "
            "camera.replay_loop = true (which never ends)");
  EXPECT_EQ(error("source = \"v4l2\"\ndevice = \"/dev/video0\"\nreplay_frames = 100\n"),
            "t.toml:10: key 'camera.replay_frames' = 100: is for camera.source = \"replay\" only");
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

// syclopd_faults: faults injected into the real loop (missing frames, a truncated file, a frame of
// the wrong size, camera unplugged, bus-off, a silent trigger, a trigger without its frame) must
// each give invalid groups with the right reason, and the loop must return to valid poses on its
// own when the fault goes. Timing runs on a manual clock, so the group sequence is exact.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "daemon.hpp"
#include "daemon_config.hpp"
#include "loop_fakes.hpp"
#include "pose_loop.hpp"
#include "syclop/formats/image_io.hpp"
#include "syclop/hal/can_output.hpp"
#include "syclop/hal/candump_sink.hpp"
#include "syclop/hal/replay_frame_source.hpp"

namespace syclop::test {
namespace {

namespace fs = std::filesystem;
using Names = std::vector<std::string>;

// small frames: the loop does not care about the size
constexpr int kW = 96;
constexpr int kH = 72;
constexpr MonoNs kPeriod = 40 * kNsPerMs;

// A per-process temporary folder (ctest runs test binaries in parallel).
struct TempDir {
  fs::path path;
  explicit TempDir(const char* name) {
    path = fs::temp_directory_path() /
           (std::string("syclopd_faults_") + name + "_" + std::to_string(::getpid()));
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
};

std::string frameName(const fs::path& dir, int number) {
  char name[32];
  std::snprintf(name, sizeof name, "frame_%04d.pgm", number);
  return (dir / name).string();
}

// Frames 1..last as PGM files, id = number - 1, except those the test breaks.
void writeFrames(const fs::path& dir, int last, const std::vector<int>& missing,
                 const std::vector<int>& truncated, const std::vector<int>& wrongSize, int w = kW,
                 int h = kH) {
  auto in = [](const std::vector<int>& v, int n) {
    return std::find(v.begin(), v.end(), n) != v.end();
  };
  for (int n = 1; n <= last; ++n) {
    if (in(missing, n)) continue;
    const std::string path = frameName(dir, n);
    if (in(wrongSize, n)) {
      ASSERT_TRUE(writeImage(path, makeFrame(w / 2, h / 2, std::uint32_t(n - 1))).ok());
    } else if (in(truncated, n)) {
      const std::string bytes = encodePgm(makeFrame(w, h, std::uint32_t(n - 1)));
      std::ofstream(path, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size() / 2));
    } else {
      ASSERT_TRUE(writeImage(path, makeFrame(w, h, std::uint32_t(n - 1))).ok());
    }
  }
}

LoopOptions testOptions() {
  LoopOptions o;
  o.timing.cycleDeadlineNs = 60 * kNsPerMs;  // 1.5 periods
  o.timing.triggerFrameTimeoutNs = 100 * kNsPerMs;
  o.timing.startupGraceNs = 0;
  return o;
}

// The parts of one test loop on a manual clock, the bus recorded in memory.
struct Rig {
  ManualClock clock{1000 * kNsPerSecond};
  FakeFrameLocalizer localizer{kW, kH};
  ScriptedCanSink sink;
  CanOutput output{sink, can::kDefaultBaseId, log};
  NullWatchdog watchdog;
  NullLog log;

  // `engine` null: the fake localizer above.
  std::vector<ReceivedGroup> run(FrameSource& source, Trigger* trigger = nullptr,
                                 int maxSteps = 10000, const LoopOptions& options = testOptions(),
                                 FrameLocalizer* engine = nullptr) {
    PoseLoop loop({clock, source, trigger, engine ? *engine : localizer, output, watchdog, log},
                  options);
    for (int i = 0; i < maxSteps && loop.step() == PoseLoop::StepResult::kContinue; ++i) {
    }
    loop.finish();
    counters = loop.counters();
    return receiveGroups(sink.wire);
  }
  LoopCounters counters;
};

void expectPose(const ReceivedGroup& g, std::uint32_t id) {
  const Pose<double> p = fakePose(id);
  EXPECT_TRUE(g.group.status.valid);
  EXPECT_NEAR(g.group.xy.xMm, p.t.x(), 0.051);
  EXPECT_NEAR(g.group.xy.yMm, p.t.y(), 0.051);
  EXPECT_NEAR(g.group.zRz.zMm, p.t.z(), 0.051);
  EXPECT_NEAR(g.group.zRz.rzDeg, 106.0, 0.0051);
  EXPECT_NEAR(g.group.sigmaPos.xMm, 2.0, 0.051);
}

void expectWellFormed(const std::vector<ReceivedGroup>& groups) {
  for (std::size_t i = 0; i < groups.size(); ++i) {
    EXPECT_EQ(groups[i].frames, 7) << "group " << i;
    EXPECT_TRUE(groups[i].e2eOk) << "group " << i;
    if (!groups[i].group.status.valid) {
      EXPECT_TRUE(std::isnan(groups[i].group.xy.xMm)) << "invalid group " << i << " carries a pose";
    }
  }
}

// Missing frames -> NoFrame at the cycle deadline; truncated and wrong-size files ->
// CorruptFrame; each counted in DroppedFrames; valid again with the next good frame.
TEST(SyclopdFaults, RecordedFrameFaultsGiveReasonsAndRecover) {
  TempDir dir("files");
  writeFrames(dir.path, 12, {4, 5, 6}, {8}, {10});
  Rig rig;
  ReplayOptions ro;
  ro.dir = dir.path.string();
  ro.rateHz = 25;
  ro.width = kW;
  ro.height = kH;
  Result<std::unique_ptr<ReplayFrameSource>> source = ReplayFrameSource::create(ro, rig.clock);
  ASSERT_TRUE(source.ok()) << source.error().message;
  const std::vector<ReceivedGroup> g = rig.run(**source);

  // Frames 1-3 (t 0, 40, 80 ms), deadlines at 140 and 200 ms without a frame, frame 7 at 240.
  EXPECT_EQ(reasonNames(g), (Names{"Ok", "Ok", "Ok", "NoFrame", "NoFrame", "Ok", "CorruptFrame",
                                   "Ok", "CorruptFrame", "Ok", "Ok", "Stopping"}));
  expectWellFormed(g);
  ASSERT_EQ(g.size(), 12u);
  const std::vector<std::uint32_t> seq = {0, 1, 2, 2, 2, 6, 7, 8, 9, 10, 11, 11};
  const std::vector<std::uint32_t> dropped = {0, 0, 0, 0, 0, 3, 4, 4, 5, 5, 5, 5};
  for (std::size_t i = 0; i < g.size(); ++i) {
    EXPECT_EQ(g[i].group.status.frameSeq, seq[i]) << "group " << i;
    EXPECT_EQ(g[i].group.quality.droppedFrames, dropped[i]) << "group " << i;
  }
  expectPose(g[0], 0);
  expectPose(g[5], 6);
  expectPose(g[7], 8);
  expectPose(g[10], 11);
  EXPECT_FALSE(std::isnan(g[0].group.status.latencyMs));
  EXPECT_TRUE(std::isnan(g[3].group.status.latencyMs));  // no frame in a NoFrame group
  EXPECT_EQ(rig.log.lines(LogLevel::kWarning), 4);       // one per fault entered, and Stopping
}

// Camera gone: CameraLost at the deadline rate while the driver resets, then frames again with
// the driver's counter restarted: FrameSeq goes on from where it was.
TEST(SyclopdFaults, CameraLostThenBack) {
  using S = ScriptedSource::Step;
  Rig rig;
  ScriptedSource source(
      rig.clock, kW, kH, kPeriod,
      {S::kFrame, S::kFrame, S::kLost, S::kLost, S::kLost, S::kReopen, S::kFrame});
  const MonoNs t0 = rig.clock.now();
  const std::vector<ReceivedGroup> g = rig.run(source);
  EXPECT_EQ(reasonNames(g),
            (Names{"Ok", "Ok", "CameraLost", "CameraLost", "CameraLost", "Ok", "Ok", "Stopping"}));
  expectWellFormed(g);
  ASSERT_EQ(g.size(), 8u);
  EXPECT_EQ(g[4].group.status.frameSeq, 1u);
  EXPECT_EQ(g[5].group.status.frameSeq, 2u);
  EXPECT_EQ(g[6].group.status.frameSeq, 3u);
  expectPose(g[5], 2);
  // Three CameraLost groups, one per cycle deadline (not a burst).
  EXPECT_GE(rig.clock.now() - t0, 2 * kPeriod + 3 * 60 * kNsPerMs);
}

// Bus-off: groups are dropped (never queued) while the controller is off; the first group after
// it comes back says BusRecovered, the next is a pose again.
TEST(SyclopdFaults, BusOffThenRecovered) {
  using S = ScriptedSource::Step;
  Rig rig;
  rig.sink.offFrom = 2;
  rig.sink.offUntil = 4;
  ScriptedSource source(rig.clock, kW, kH, kPeriod, std::vector<S>(7, S::kFrame));
  const std::vector<ReceivedGroup> g = rig.run(source);
  EXPECT_EQ(reasonNames(g), (Names{"Ok", "Ok", "BusRecovered", "Ok", "Ok", "Stopping"}));
  ASSERT_EQ(g.size(), 6u);
  EXPECT_EQ(g[2].group.status.frameSeq, 4u);  // frames 2 and 3 went out into a dead bus
  EXPECT_TRUE(std::isnan(g[2].group.xy.xMm));
  expectPose(g[3], 5);
  EXPECT_EQ(rig.sink.counters().dropped, 14u);
}

// A silent trigger line gives NoFrame at the cycle deadline; an edge whose frame never comes
// gives TriggerTimeout; the frame used for an edge is the first captured after it.
TEST(SyclopdFaults, SilentTriggerAndTriggerWithoutFrame) {
  TempDir dir("trigger");
  writeFrames(dir.path, 25, {17, 18, 19, 20, 21, 22}, {}, {});
  Rig rig;
  const MonoNs t0 = rig.clock.now();
  ReplayOptions ro;
  ro.dir = dir.path.string();
  ro.rateHz = 25;
  Result<std::unique_ptr<ReplayFrameSource>> source = ReplayFrameSource::create(ro, rig.clock);
  ASSERT_TRUE(source.ok()) << source.error().message;
  // The replay starts at its first acquire, right after the first edge (t0 + 10 ms): frame k
  // (id k) is captured at t0 + 10 + 40 k ms.
  auto ms = [&](int v) { return t0 + MonoNs(v) * kNsPerMs; };
  ScriptedTrigger trigger(rig.clock, {ms(10), ms(55), ms(95), ms(500), ms(540), ms(660), ms(905)});
  // 16 steps: after the last edge the trigger stays silent for good.
  const std::vector<ReceivedGroup> g = rig.run(**source, &trigger, 16);

  // Edge 10 -> frame 1 (50 ms; frame 0 at 10 ms is not after the edge), 55 -> frame 2 (90),
  // 95 -> frame 3 (130); silence until 500 -> NoFrame every 60 ms (190 .. 490); 500 -> frame 13
  // (530), 540 -> frame 14 (570); NoFrame at 630; 660 -> frames 16..21 are missing and frame 22
  // comes at 890, after 660 + 100: TriggerTimeout at 760; NoFrame at 820 and 880; 905 -> frame
  // 23 (930).
  EXPECT_EQ(reasonNames(g), (Names{"Ok", "Ok", "Ok", "NoFrame", "NoFrame", "NoFrame", "NoFrame",
                                   "NoFrame", "NoFrame", "Ok", "Ok", "NoFrame", "TriggerTimeout",
                                   "NoFrame", "NoFrame", "Ok", "Stopping"}));
  expectWellFormed(g);
  ASSERT_EQ(g.size(), 17u);
  expectPose(g[0], 1);
  expectPose(g[2], 3);
  expectPose(g[9], 13);
  expectPose(g[15], 23);
  EXPECT_GT(rig.counters.staleFrames, 0u);
}

// Tracking: the last pose is passed as a prior; when tracking fails the loop falls back to a
// global search in the same cycle, and the pose still goes out.
TEST(SyclopdFaults, TrackingFailureFallsBackToGlobalSearch) {
  using S = ScriptedSource::Step;
  Rig rig;
  rig.localizer.trackingFailures[2] = PoseStatus::kNoMatch;
  rig.localizer.failures[4] = PoseStatus::kTooFewPoints;
  ScriptedSource source(rig.clock, kW, kH, kPeriod, std::vector<S>(6, S::kFrame));
  const std::vector<ReceivedGroup> g = rig.run(source);
  EXPECT_EQ(reasonNames(g), (Names{"Ok", "Ok", "Ok", "Ok", "TooFewPoints", "Ok", "Stopping"}));
  expectPose(g[2], 2);
  EXPECT_EQ(g[4].group.quality.inliers, 3u);  // Quality explains the failure
  EXPECT_NEAR(g[4].group.quality.reprojRmsPx, 4.5, 0.006);
  EXPECT_EQ(rig.counters.fallbacks, 2u);  // frame 2 (tracking refused) and frame 4 (both refused)
  EXPECT_EQ(rig.localizer.calls, 8);
  // The bus says how each pose was found: frame 2's global fix while a track was followed is
  // Relocalized (what a kidnapped robot's first frame gives); an invalid group says Global.
  using can::Source;
  std::vector<Source> sources;
  for (const ReceivedGroup& r : g) sources.push_back(r.group.status.source);
  EXPECT_EQ(sources, (std::vector<Source>{Source::kGlobal, Source::kTracked, Source::kRelocalized,
                                          Source::kTracked, Source::kGlobal, Source::kTracked,
                                          Source::kGlobal}));
  EXPECT_EQ(rig.counters.relocalized, 1u);
}

// Before the first frame, a missing frame is Starting for startupGraceNs, then NoFrame. Free-
// running: the camera never delivers (a frame takes longer than the cycle deadline), deadlines
// at 60, 120 ms (Starting, within the 150 ms grace), 180, 240 ms (NoFrame). Triggered: no edge
// at 60, 120 ms (Starting), the first edge at 130 gives a pose; the silence after it is NoFrame
// although the grace (here 1 s) has not run out: Starting means "no frame yet", not "early".
TEST(SyclopdFaults, StartingUntilTheFirstFrameOrTheGraceEnds) {
  using S = ScriptedSource::Step;
  {
    Rig rig;
    LoopOptions o = testOptions();
    o.timing.startupGraceNs = 150 * kNsPerMs;
    ScriptedSource slow(rig.clock, kW, kH, 100 * kNsPerMs, std::vector<S>(3, S::kFrame));
    const std::vector<ReceivedGroup> g = rig.run(slow, nullptr, 4, o);
    EXPECT_EQ(reasonNames(g), (Names{"Starting", "Starting", "NoFrame", "NoFrame", "Stopping"}));
    expectWellFormed(g);
    for (const ReceivedGroup& group : g) EXPECT_FALSE(group.group.status.valid);
    EXPECT_EQ(rig.counters.statuses[std::size_t(PoseStatus::kStarting)], 2u);
  }
  {
    Rig rig;
    LoopOptions o = testOptions();
    o.timing.startupGraceNs = 1000 * kNsPerMs;
    const MonoNs t0 = rig.clock.now();
    ScriptedSource source(rig.clock, kW, kH, kPeriod, std::vector<S>(3, S::kFrame));
    ScriptedTrigger trigger(rig.clock, {t0 + 130 * kNsPerMs});
    const std::vector<ReceivedGroup> g = rig.run(source, &trigger, 4, o);
    EXPECT_EQ(reasonNames(g), (Names{"Starting", "Starting", "Ok", "NoFrame", "Stopping"}));
    expectWellFormed(g);
    expectPose(g[2], 0);
  }
}

// The fake localizer taking as long as the test says per frame id, on the test's clock.
class SlowLocalizer final : public FrameLocalizer {
 public:
  SlowLocalizer(ManualClock& clock, FakeFrameLocalizer& inner) : clock_(clock), inner_(inner) {}
  FrameLocalization localize(const ImageView& frame, const PoseHint* prior) override {
    const auto d = delayNs.find(frameId(frame));
    if (d != delayNs.end()) clock_.advance(d->second);
    return inner_.localize(frame, prior);
  }
  int width() const override { return inner_.width(); }
  int height() const override { return inner_.height(); }

  std::map<std::uint32_t, MonoNs> delayNs;

 private:
  ManualClock& clock_;
  FakeFrameLocalizer& inner_;
};

// A pose that is ready later than maxLatencyNs (200 ms) after its capture goes out as Overrun,
// invalid and without the pose (a navigation filter must not fuse it as current); one ready at
// exactly the limit is still Ok, and the frame after an overrun is a pose again.
TEST(SyclopdFaults, ALatePoseIsOverrun) {
  using S = ScriptedSource::Step;
  Rig rig;
  SlowLocalizer slow(rig.clock, rig.localizer);
  slow.delayNs[1] = 250 * kNsPerMs;
  slow.delayNs[2] = 200 * kNsPerMs;
  slow.delayNs[3] = 201 * kNsPerMs;
  ScriptedSource source(rig.clock, kW, kH, kPeriod, std::vector<S>(5, S::kFrame));
  LoopOptions o = testOptions();
  ASSERT_EQ(o.timing.maxLatencyNs, 200 * kNsPerMs);
  const std::vector<ReceivedGroup> g = rig.run(source, nullptr, 10000, o, &slow);
  EXPECT_EQ(reasonNames(g), (Names{"Ok", "Overrun", "Ok", "Overrun", "Ok", "Stopping"}));
  expectWellFormed(g);
  ASSERT_EQ(g.size(), 6u);
  expectPose(g[0], 0);
  EXPECT_FALSE(g[1].group.status.valid);
  EXPECT_EQ(g[1].group.status.frameSeq, 1u);
  EXPECT_NEAR(g[1].group.status.latencyMs, 250, 1);  // the latency says why
  expectPose(g[2], 2);
  expectPose(g[4], 4);
  EXPECT_EQ(rig.counters.statuses[std::size_t(PoseStatus::kOverrun)], 2u);
}

// A CAN log that cannot be written (a full disk) ends the loop after the first report, with the
// log's name and the reason as the loop's fatal error, rather than a run that writes nothing
// and ends well.
TEST(SyclopdFaults, AnUnwritableCanLogEndsTheLoop) {
  using S = ScriptedSource::Step;
  Rig rig;
  const int fd = ::open("/dev/full", O_WRONLY | O_CLOEXEC);
  ASSERT_GE(fd, 0);
  Result<std::unique_ptr<CandumpSink>> full = CandumpSink::fromFd(fd, "can0", "/dev/full");
  ASSERT_TRUE(full.ok());
  CanOutput output(**full, can::kDefaultBaseId, rig.log);
  ScriptedSource source(rig.clock, kW, kH, kPeriod, std::vector<S>(10, S::kFrame));
  PoseLoop loop({rig.clock, source, nullptr, rig.localizer, output, rig.watchdog, rig.log},
                testOptions());
  EXPECT_STREQ(loop.fatalError(), "");
  EXPECT_EQ(loop.run(nullptr, nullptr), 2u);  // the first frame's report, then Stopping
  EXPECT_EQ(loop.counters().steps, 1u);
  EXPECT_STREQ(loop.fatalError(), "/dev/full: cannot write the CAN log: No space left on device");
}

// The same file faults through the real daemon and engine: configuration file, assembly, replay
// source, localizer, candump sink, real clock. The good frames are recorded Table 4 frames, so
// they give poses before and after the faults: the loop recovers by itself.
// A daemon configuration in `dir`: the paper sensor and lab, free-running, a candump sink, the
// given [camera] keys and cycle deadline.
Result<DaemonConfig> daemonConfig(const TempDir& dir, const std::string& camera, int deadlineMs) {
  const std::string path = (dir.path / "syclopd.toml").string();
  std::ofstream(path) << "[sensor]\nfile = \"" SYCLOP_SOURCE_DIR
                         "/board/sensors/syclop-paper.toml\"\n"
                         "[map]\ndir = \"" SYCLOP_SOURCE_DIR "/board/maps/paper-lab\"\n"
                      << "[camera]\n"
                      << camera << "[trigger]\nmode = \"free-running\"\n[can]\nsink = \"candump\"\n"
                      << "[loop]\ncycle_deadline_ms = " << deadlineMs
                      << "\nstartup_grace_ms = 0\n[realtime]\nlock_memory = false\n";
  return loadDaemonConfig(path);
}

TEST(SyclopdFaults, DaemonReplayOfBrokenRecording) {
  TempDir dir("daemon");
  writeFrames(dir.path, 8, {3, 4, 5}, {6}, {7}, 768, 576);  // the paper sensor's size
  for (int n : {1, 2, 8}) {
    char name[64];
    std::snprintf(name, sizeof name, SYCLOP_SOURCE_DIR "/tests/data/frames/table4/frame_%02d.pgm",
                  n);
    fs::copy_file(name, frameName(dir.path, n), fs::copy_options::overwrite_existing);
  }
  const std::string log = (dir.path / "out.log").string();
  Result<DaemonConfig> c = daemonConfig(
      dir, "source = \"replay\"\nreplay_dir = \"" + dir.path.string() + "\"\nrate_hz = 25\n", 60);
  ASSERT_TRUE(c.ok()) << c.error().message;
  NullLog quiet;
  Result<std::unique_ptr<Daemon>> d = Daemon::create(*c, {log, false}, quiet);
  ASSERT_TRUE(d.ok()) << d.error().message;
  (*d)->loop().run(nullptr, nullptr);
  const std::vector<ReceivedGroup> g = receiveLog(log);
  const Names names = reasonNames(g);
  ASSERT_GE(names.size(), 6u);
  EXPECT_EQ(names.front(), "Ok");
  EXPECT_EQ(names.back(), "Stopping");
  EXPECT_NE(std::find(names.begin(), names.end(), "NoFrame"), names.end());
  EXPECT_EQ(std::count(names.begin(), names.end(), "CorruptFrame"), 2);
  EXPECT_EQ(names[names.size() - 2], "Ok");  // frame 8: the loop recovered
  expectWellFormed(g);
}

// Frames where nothing is found (all black, all white) through the real daemon and engine with
// the UDP output: every datagram parses with a strict JSON parser, the blank frames are invalid
// with their status and null poses, the recorded frame after them is a pose (issue 15).
TEST(SyclopdFaults, DaemonUdpStreamOfBlankFramesIsStrictJson) {
  TempDir dir("blank");
  ASSERT_TRUE(writeImage(frameName(dir.path, 1), Image(768, 576, 0)).ok());
  ASSERT_TRUE(writeImage(frameName(dir.path, 2), Image(768, 576, 255)).ok());
  fs::copy_file(SYCLOP_SOURCE_DIR "/tests/data/frames/table4/frame_01.pgm", frameName(dir.path, 3));
  Result<DaemonConfig> c = daemonConfig(
      dir, "source = \"replay\"\nreplay_dir = \"" + dir.path.string() + "\"\nrate_hz = 25\n", 120);
  ASSERT_TRUE(c.ok()) << c.error().message;
  LoopbackReceiver receiver(AF_INET);
  ASSERT_GE(receiver.fd(), 0);
  c->udp = true;
  c->udpAddress = "127.0.0.1";
  c->udpPort = receiver.port();
  NullLog quiet;
  Result<std::unique_ptr<Daemon>> d =
      Daemon::create(*c, {(dir.path / "out.log").string(), false}, quiet);
  ASSERT_TRUE(d.ok()) << d.error().message;
  (*d)->loop().run(nullptr, nullptr);

  const std::vector<std::string> datagrams = receiver.receive();
  ASSERT_EQ(datagrams.size(), 4u);  // three frames and Stopping
  std::vector<std::string> statuses;
  for (const std::string& datagram : datagrams) {
    const nlohmann::json j = nlohmann::json::parse(datagram);  // throws on anything not JSON
    statuses.push_back(j["status"].get<std::string>());
    EXPECT_EQ(j["x_mm"].is_null(), !j["valid"].get<bool>()) << datagram;
    EXPECT_EQ(j["covariance"].is_null(), !j["valid"].get<bool>()) << datagram;
  }
  EXPECT_NE(statuses[0], "Ok");
  EXPECT_NE(statuses[1], "Ok");
  EXPECT_EQ(statuses[2], "Ok");
  EXPECT_EQ(statuses[3], "Stopping");
  std::printf("blank frames: %s, %s; then %s, %s\n", statuses[0].c_str(), statuses[1].c_str(),
              statuses[2].c_str(), statuses[3].c_str());
}

#ifdef SYCLOP_HAVE_LIBCAMERA
// The log lines, kept for the test to read.
class RecordingLog final : public Log {
 public:
  void write(LogLevel, const char* line) override {
    std::lock_guard<std::mutex> lock(mutex_);
    text_ += line;
    text_ += '\n';
  }
  std::string text() {
    std::lock_guard<std::mutex> lock(mutex_);
    return text_;
  }

 private:
  std::mutex mutex_;
  std::string text_;
};

// The libcamera source on a machine without a camera (this one, and the emulated board, which
// has no libcamera pipeline for vivid): syclopd starts, says why there is no image, sends
// CameraLost at the cycle deadline and keeps looking, as for an unplugged V4L2 camera.
TEST(SyclopdFaults, LibcameraWithoutACameraReportsCameraLost) {
  TempDir dir("libcamera");
  const std::string log = (dir.path / "out.log").string();
  Result<DaemonConfig> c = daemonConfig(dir, "source = \"libcamera\"\n", 50);
  ASSERT_TRUE(c.ok()) << c.error().message;
  RecordingLog messages;
  Result<std::unique_ptr<Daemon>> d = Daemon::create(*c, {log, false}, messages);
  ASSERT_TRUE(d.ok()) << d.error().message;
  volatile std::sig_atomic_t stop = 0;
  std::thread loop([&] { (*d)->loop().run(&stop, nullptr); });
  std::this_thread::sleep_for(std::chrono::milliseconds(600));
  stop = 1;
  loop.join();
  d->reset();

  const std::vector<ReceivedGroup> g = receiveLog(log);
  const Names names = reasonNames(g);
  ASSERT_GE(names.size(), 4u) << "a group at least every 50 ms";
  EXPECT_EQ(names.back(), "Stopping");
  for (std::size_t i = 0; i + 1 < names.size(); ++i) EXPECT_EQ(names[i], "CameraLost") << i;
  expectWellFormed(g);
  EXPECT_NE(messages.text().find("libcamera finds no camera on this system"), std::string::npos)
      << messages.text();
}
#endif

// Configuration errors name the key.
TEST(SyclopdFaults, ConfigurationErrorsNameTheKey) {
  auto error = [](const std::string& text) {
    Result<DaemonConfig> c = parseDaemonConfig(text, "t.toml");
    return c.ok() ? std::string("ok") : c.error().message;
  };
  const std::string base =
      "[sensor]\nfile = \"s.toml\"\n[trigger]\nmode = \"free-running\"\n"
      "[can]\nsink = \"socketcan\"\n";
  EXPECT_EQ(error(base + "[camera]\nsource = \"usb\"\n"),
            "t.toml:8: key 'camera.source' = \"usb\": must be one of replay, v4l2, libcamera");
  EXPECT_EQ(error(base + "[camera]\nsource = \"v4l2\"\ndevice = \"/dev/video0\"\nbuffers = 1\n"),
            "t.toml:10: key 'camera.buffers' = 1: must be 2 .. 32");
  EXPECT_EQ(error(base + "[camera]\nsource = \"v4l2\"\ndevcie = \"/dev/video0\"\n"),
            "t.toml:9: unknown key 'camera.devcie'");
  EXPECT_EQ(error(base + "[camera]\nsource = \"replay\"\n"),
            "t.toml: key 'camera.replay_dir' is required with camera.source = \"replay\"");
  EXPECT_EQ(error("[camera]\nsource = \"replay\"\n"), "t.toml: missing key 'sensor.file'");
  EXPECT_EQ(error("[sensor]\nfile = \"s.toml\"\n[trigger]\nmode = \"gpio\"\n[camera]\n"
                  "source = \"replay\"\nreplay_dir = \"f\"\n[can]\nsink = \"socketcan\"\n"
                  "base_id = 0x7FF\n"),
            "t.toml:10: key 'can.base_id' = 0x7FF: must be 0 .. 2041");
}

// [output.udp]: both keys required once the section is there, a numeric address, a real port;
// misspelt keys and sections are named as for every other table.
TEST(SyclopdFaults, UdpOutputConfigurationErrorsNameTheKey) {
  auto parse = [](const std::string& udp) {
    return parseDaemonConfig(
        "[sensor]\nfile = \"s.toml\"\n[trigger]\nmode = \"free-running\"\n[camera]\n"
        "source = \"replay\"\nreplay_dir = \"f\"\n[can]\nsink = \"socketcan\"\n" +
            udp,
        "t.toml");
  };
  auto error = [&](const std::string& udp) {
    Result<DaemonConfig> c = parse(udp);
    return c.ok() ? std::string("ok") : c.error().message;
  };
  Result<DaemonConfig> none = parse("");
  ASSERT_TRUE(none.ok()) << none.error().message;
  EXPECT_FALSE(none->udp);
  Result<DaemonConfig> good = parse("[output.udp]\naddress = \"192.168.1.20\"\nport = 5005\n");
  ASSERT_TRUE(good.ok()) << good.error().message;
  EXPECT_TRUE(good->udp);
  EXPECT_EQ(good->udpAddress, "192.168.1.20");
  EXPECT_EQ(good->udpPort, 5005);
  EXPECT_EQ(error("[output.udp]\naddress = \"nav.local\"\nport = 5005\n"),
            "t.toml:11: key 'output.udp.address' = \"nav.local\": must be a numeric IPv4 or IPv6 "
            "address");
  EXPECT_EQ(error("[output.udp]\naddress = \"::1\"\nport = 70000\n"),
            "t.toml:12: key 'output.udp.port' = 70000: must be 1 .. 65535");
  EXPECT_EQ(error("[output.udp]\naddress = \"::1\"\n"),
            "t.toml: key 'output.udp.port' is required in [output.udp]");
  EXPECT_EQ(error("[output.udp]\nport = 5005\n"),
            "t.toml: key 'output.udp.address' is required in [output.udp]");
  EXPECT_EQ(error("[output.udp]\naddress = \"::1\"\nport = 5005\nprot = 1\n"),
            "t.toml:13: unknown key 'output.udp.prot'");
  EXPECT_EQ(error("[output.tcp]\naddress = \"::1\"\n"), "t.toml:10: unknown section 'output.tcp'");
}

}  // namespace
}  // namespace syclop::test

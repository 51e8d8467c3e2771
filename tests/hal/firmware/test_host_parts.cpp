// The host parts behave as the interfaces promise: the replay source numbers and times frames
// like a camera (gaps from missing numbers, corrupt files at their time, pending() only for
// frames already due); the timer trigger serves the newest edge and counts the ones it skipped;
// the candump sink writes lines the candump parser reads back frame for frame.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "syclop/can/candump_log.hpp"
#include "syclop/formats/image_io.hpp"
#include "syclop/hal/candump_sink.hpp"
#include "syclop/hal/frame_source.hpp"
#include "syclop/hal/replay_frame_source.hpp"
#include "syclop/hal/timer_trigger.hpp"

namespace syclop {
namespace {

namespace fs = std::filesystem;

constexpr MonoNs kMs = kNsPerMs;

struct TempDir {
  fs::path path = fs::temp_directory_path() / ("hal_firmware_" + std::to_string(::getpid()));
  TempDir() {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
};

TEST(ReplayFrameSource, FileNumbersBecomeSequenceAndTime) {
  TempDir dir;
  for (int n : {3, 4, 7})
    ASSERT_TRUE(writeImage((dir.path / ("f" + std::to_string(n) + ".pgm")).string(),
                           Image(32, 24, std::uint8_t(n)))
                    .ok());
  std::ofstream(dir.path / "f8.pgm") << "P5\n32 24\n255\nshort";  // truncated
  std::ofstream(dir.path / "notes.txt") << "ignored";
  ManualClock clock(100 * kMs);
  ReplayOptions o;
  o.dir = dir.path.string();
  o.rateHz = 25;
  Result<std::unique_ptr<ReplayFrameSource>> src = ReplayFrameSource::create(o, clock);
  ASSERT_TRUE(src.ok()) << src.error().message;
  ReplayFrameSource& s = **src;
  EXPECT_EQ(s.size(), 4u);
  EXPECT_EQ(s.width(), 32);

  Frame f;
  ASSERT_EQ(s.acquire(clock.now() + 10 * kMs, &f), FrameStatus::kFrame);
  EXPECT_EQ(f.seq, 0u);
  EXPECT_EQ(f.captureNs, 100 * kMs);
  EXPECT_EQ(f.image.at(0, 0), 3);
  s.release(f);
  EXPECT_FALSE(s.pending());  // frame 4 is due at 140 ms
  ASSERT_EQ(s.acquire(clock.now() + 100 * kMs, &f), FrameStatus::kFrame);
  EXPECT_EQ(f.seq, 1u);
  EXPECT_EQ(f.captureNs, 140 * kMs);
  s.release(f);
  // Frames 5 and 6 are missing: nothing until 7 at 100 + 4 * 40 ms.
  EXPECT_EQ(s.acquire(200 * kMs, &f), FrameStatus::kTimeout);
  EXPECT_EQ(clock.now(), 200 * kMs);
  clock.advance(100 * kMs);
  EXPECT_TRUE(s.pending());
  ASSERT_EQ(s.acquire(clock.now(), &f), FrameStatus::kFrame);
  EXPECT_EQ(f.seq, 4u);
  EXPECT_EQ(f.captureNs, 260 * kMs);
  EXPECT_EQ(s.counters().gaps, 2u);
  s.release(f);
  ASSERT_EQ(s.acquire(clock.now() + kNsPerSecond, &f), FrameStatus::kCorrupt);
  EXPECT_EQ(f.seq, 5u);
  EXPECT_NE(std::string(s.lastError()).find("f8.pgm"), std::string::npos) << s.lastError();
  EXPECT_EQ(s.acquire(clock.now() + kNsPerSecond, &f), FrameStatus::kEnd);
  EXPECT_EQ(s.counters().frames, 3u);
  EXPECT_EQ(s.counters().corrupt, 1u);
}

TEST(ReplayFrameSource, WrongSizeIsCorruptAndEmptyFolderIsAnError) {
  std::vector<ReplayEntry> e(2);
  e[0].image = Image(32, 24);
  e[1].number = 1;
  e[1].image = Image(16, 24);
  ManualClock clock;
  ReplayOptions o;
  o.rateHz = 0;
  Result<std::unique_ptr<ReplayFrameSource>> src = ReplayFrameSource::fromEntries(e, o, clock);
  ASSERT_TRUE(src.ok());
  Frame f;
  EXPECT_EQ((*src)->acquire(0, &f), FrameStatus::kFrame);
  EXPECT_EQ((*src)->acquire(0, &f), FrameStatus::kCorrupt);
  EXPECT_NE(std::string((*src)->lastError()).find("16x24, expected 32x24"), std::string::npos);

  TempDir dir;
  o.dir = dir.path.string();
  Result<std::unique_ptr<ReplayFrameSource>> none = ReplayFrameSource::create(o, clock);
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(none.error().message, dir.path.string() + ": no .pgm or .png frames");
}

// A frame count plays the frames again as often as needed and ends after exactly that many
// (a corrupt one counts, a gap in the numbering does not); sequence and time go on across passes.
TEST(ReplayFrameSource, FrameCountStartsOverAndEndsAfterThatMany) {
  std::vector<ReplayEntry> e(3);
  for (std::size_t i = 0; i < e.size(); ++i) {
    e[i].number = std::uint32_t(2 * i);  // 0, 2, 4: a gap before each but the first
    e[i].image = Image(8, 6, std::uint8_t(i));
  }
  e[1].image = Image();
  e[1].error = "frame 2: truncated (test)";
  ManualClock clock;
  ReplayOptions o;
  o.rateHz = 25;
  o.frames = 7;
  Result<std::unique_ptr<ReplayFrameSource>> src = ReplayFrameSource::fromEntries(e, o, clock);
  ASSERT_TRUE(src.ok()) << src.error().message;
  ReplayFrameSource& s = **src;
  Frame f;
  std::uint32_t lastSeq = 0;
  for (int i = 0; i < 7; ++i) {
    const FrameStatus status = s.acquire(clock.now() + kNsPerSecond, &f);
    ASSERT_EQ(status, i % 3 == 1 ? FrameStatus::kCorrupt : FrameStatus::kFrame) << i;
    lastSeq = f.seq;
    if (status == FrameStatus::kFrame) s.release(f);
  }
  EXPECT_EQ(lastSeq, 10u);  // the third pass's first frame: 2 passes over numbers 0..4
  EXPECT_EQ(f.captureNs, 10 * 40 * kMs);
  clock.advance(kNsPerSecond);
  EXPECT_FALSE(s.pending());
  EXPECT_EQ(s.acquire(clock.now() + kNsPerSecond, &f), FrameStatus::kEnd);
  EXPECT_EQ(s.counters().frames + s.counters().corrupt, 7u);
}

TEST(TimerTrigger, NewestEdgeWinsAndSkippedOnesAreCounted) {
  ManualClock clock(0);
  TimerTrigger t(clock, 40 * kMs);
  TriggerEvent e;
  EXPECT_EQ(t.wait(30 * kMs, &e), TriggerStatus::kTimeout);
  ASSERT_EQ(t.wait(100 * kMs, &e), TriggerStatus::kEdge);
  EXPECT_EQ(e.timeNs, 40 * kMs);
  EXPECT_EQ(e.missed, 0u);
  clock.advance(100 * kMs);  // busy until 140 ms: edges at 80 and 120 have passed
  ASSERT_EQ(t.wait(clock.now(), &e), TriggerStatus::kEdge);
  EXPECT_EQ(e.timeNs, 120 * kMs);
  EXPECT_EQ(e.missed, 1u);
  EXPECT_EQ(e.seq, 3u);
  EXPECT_EQ(t.counters().missed, 1u);
}

TEST(CandumpSink, WritesWhatTheParserReadsBack) {
  TempDir dir;
  const std::string path = (dir.path / "bus.log").string();
  Result<std::unique_ptr<CandumpSink>> sink = CandumpSink::create(path, "can0");
  ASSERT_TRUE(sink.ok()) << sink.error().message;
  std::vector<CanFrame> frames(9);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    frames[i].id = 0x680 + std::uint32_t(i % 7);
    frames[i].len = 8;
    for (int b = 0; b < 8; ++b) frames[i].data[b] = std::uint8_t(i * 16 + b);
  }
  const SendResult r = (*sink)->send(frames);
  EXPECT_EQ(r.sent, 9);
  EXPECT_EQ(r.dropped, 0);
  sink->reset();
  Result<std::vector<CandumpRecord>> log = loadCandumpLog(path);
  ASSERT_TRUE(log.ok()) << log.error().message;
  ASSERT_EQ(log->size(), frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ((*log)[i].frame, frames[i]) << "line " << i + 1;
    EXPECT_EQ((*log)[i].interface, "can0");
  }
  EXPECT_FALSE(CandumpSink::create(path, "can 0").ok());
}

// A write that fails (a full disk) drops the frames, counts them and is fatal, with one line
// naming the log and the system's reason; the first failure's line is kept.
TEST(CandumpSink, AFailedWriteDropsCountsAndIsFatal) {
  const int fd = ::open("/dev/full", O_WRONLY | O_CLOEXEC);
  ASSERT_GE(fd, 0);
  Result<std::unique_ptr<CandumpSink>> sink = CandumpSink::fromFd(fd, "can0", "/dev/full");
  ASSERT_TRUE(sink.ok());
  EXPECT_STREQ((*sink)->fatalError(), "");
  CanFrame f;
  f.id = 0x680;
  f.len = 8;
  const SendResult r = (*sink)->send(std::span<const CanFrame>(&f, 1));
  EXPECT_EQ(r.sent, 0);
  EXPECT_EQ(r.dropped, 1);
  EXPECT_EQ((*sink)->counters().dropped, 1u);
  EXPECT_EQ((*sink)->counters().errors, 1u);
  EXPECT_STREQ((*sink)->fatalError(),
               "/dev/full: cannot write the CAN log: No space left on device");
  (*sink)->send(std::span<const CanFrame>(&f, 1));
  EXPECT_EQ((*sink)->counters().dropped, 2u);
  EXPECT_STREQ((*sink)->fatalError(),
               "/dev/full: cannot write the CAN log: No space left on device");
}

// checkTarget() creates and truncates nothing: an existing log keeps its bytes, a missing one is
// not created; a folder, or a log in a folder that does not exist, is the error create() gives.
TEST(CandumpSink, CheckTargetTouchesNothing) {
  TempDir dir;
  const std::string existing = (dir.path / "old.log").string();
  std::ofstream(existing) << "(1.000000) can0 680#0000000000000000\n";
  const auto sizeBefore = fs::file_size(existing);
  EXPECT_TRUE(CandumpSink::checkTarget(existing).ok());
  EXPECT_EQ(fs::file_size(existing), sizeBefore);

  const std::string fresh = (dir.path / "new.log").string();
  EXPECT_TRUE(CandumpSink::checkTarget(fresh).ok());
  EXPECT_FALSE(fs::exists(fresh));

  const Status folder = CandumpSink::checkTarget(dir.path.string());
  ASSERT_FALSE(folder.ok());
  EXPECT_EQ(folder.error().message, dir.path.string() + ": cannot create CAN log: Is a directory");
  const std::string lost = (dir.path / "no-such-folder" / "x.log").string();
  const Status missing = CandumpSink::checkTarget(lost);
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error().message, lost + ": cannot create CAN log: No such file or directory");
  EXPECT_EQ(missing.error().message, CandumpSink::create(lost, "can0").error().message);
}

// The drivers' frame numbering (V4L2 and libcamera both use it): gaps counted, a wrapping driver
// counter continuous, a restarted one and a reopen continued by one.
TEST(FrameSequence, CountsGapsWrapsAndRestarts) {
  FrameSourceCounters counters;
  FrameSequence sequence;
  EXPECT_EQ(sequence.next(500, &counters), 0u);  // the first frame is 0, whatever the driver says
  counters.frames = 1;
  EXPECT_EQ(sequence.next(501, &counters), 1u);
  EXPECT_EQ(sequence.next(504, &counters), 4u);  // two frames lost
  EXPECT_EQ(counters.gaps, 2u);
  FrameSequence wrapping;
  counters = FrameSourceCounters{};
  EXPECT_EQ(wrapping.next(0xFFFFFFFEu, &counters), 0u);
  counters.frames = 1;
  EXPECT_EQ(wrapping.next(1, &counters), 3u);  // 0xFFFFFFFF and 0 lost across the wrap
  EXPECT_EQ(counters.gaps, 2u);
  EXPECT_EQ(wrapping.next(1, &counters), 4u);        // the same number again: a restart, +1
  EXPECT_EQ(wrapping.next(5000000, &counters), 5u);  // a jump past 2^20: a restart, +1
  EXPECT_EQ(counters.gaps, 2u);
  wrapping.restart();  // the device was reopened
  EXPECT_EQ(wrapping.next(0, &counters), 6u);
  EXPECT_EQ(wrapping.next(1, &counters), 7u);
  EXPECT_EQ(sequenceStep(10, 10), 1u);
  EXPECT_EQ(sequenceStep(10, 13), 3u);
  EXPECT_EQ(sequenceStep(0xFFFFFFFFu, 0), 1u);
}

}  // namespace
}  // namespace syclop

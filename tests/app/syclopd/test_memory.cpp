// syclopd_memory: the assembled daemon's memory is bounded (issue 16). The syclopd of the build,
// with the allocation tracer preloaded (tests/support/alloc_trace.cpp), replays the 21 Table 4
// frames 10 000 frames in all (board/config/replay-table4-soak.toml) through its real
// localizer, into a candump log and the UDP stream to a loopback port: its loop thread makes no
// allocation between the loop's checkpoints, its resident memory at the end is within a small
// slack of what it was after start-up, that start-up figure is within twice the README's, and
// every frame gave a verified, valid pose group on the bus.
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include "loop_fakes.hpp"
#include "syclop/can/candump_log.hpp"
#include "syclop/can/group_assembler.hpp"

namespace syclop::test {
namespace {

// The soak configuration's frame count.
constexpr long kFrames = 10000;
// README "Firmware": 26 500 kB after start-up (x86-64 release build; the image base built in
// memory at start-up, as the replay configurations do). Twice that is a regression to look at.
constexpr long kStartupResidentKiB = 26500;
// Growth allowed over the replay: measured 44 kB (pages of code and buffers first touched by the
// first frames). It is 26 bytes a frame: a small leak is the tracer's to catch, not this slack's.
constexpr long kGrowthSlackKiB = 256;

std::string tempPath(const char* name) {
  return (std::filesystem::temp_directory_path() /
          ("syclopd_memory_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

// The number that follows `key` in the last line of `lines` that contains it; -1 if none.
long numberAfter(const std::vector<std::string>& lines, const std::string& key) {
  for (auto line = lines.rbegin(); line != lines.rend(); ++line) {
    const std::size_t at = line->find(key);
    if (at != std::string::npos) return std::strtol(line->c_str() + at + key.size(), nullptr, 10);
  }
  return -1;
}

struct Soak {
  int status = -1;
  double seconds = 0;
  std::vector<std::string> errorLines;
  std::string udpDestination;  // ADDRESS:PORT
  long usableGroups = 0;
  long verifiedGroups = 0;
  long failedGroups = 0;
};

// syclopd over the soak configuration with the tracer preloaded: its stderr and its CAN log's
// groups.
Soak runSoak() {
  // Never read: once its buffer is full the datagrams are dropped, as a busy receiver's are.
  LoopbackReceiver receiver(AF_INET);
  EXPECT_GE(receiver.fd(), 0);
  Soak run;
  run.udpDestination = "127.0.0.1:" + std::to_string(receiver.port());
  const std::string log = tempPath("soak.log");
  const std::string errors = tempPath("stderr.txt");
  const std::string command = "LD_PRELOAD=" SYCLOP_ALLOC_TRACE " " SYCLOPD
                              " --config " SYCLOP_SOURCE_DIR
                              "/board/config/replay-table4-soak.toml --can-log " +
                              log + " --udp " + run.udpDestination + " 2>" + errors;
  const auto start = std::chrono::steady_clock::now();
  const int raw = std::system(command.c_str());
  run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  run.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  std::ifstream in(errors);
  for (std::string line; std::getline(in, line);) run.errorLines.push_back(line);

  Result<std::vector<CandumpRecord>> records = loadCandumpLog(log);
  EXPECT_TRUE(records.ok()) << records.error().message;
  if (records) {
    can::GroupAssembler assembler;
    auto count = [&](const std::optional<can::GroupResult>& r) {
      if (!r) return;
      run.verifiedGroups += r->verified();
      run.usableGroups += r->usable();
      run.failedGroups += !r->verified();
    };
    for (const CandumpRecord& record : *records) count(assembler.feed(record.frame));
    count(assembler.finish());
  }
  std::filesystem::remove(log);
  std::filesystem::remove(errors);
  return run;
}

TEST(SyclopdMemory, TenThousandFramesWithoutAllocationOrGrowth) {
  const Soak run = runSoak();
  const long frames = kFrames;
  ASSERT_EQ(run.status, 0) << (run.errorLines.empty() ? "" : run.errorLines.back());

  // Every frame a valid pose, and the Stopping group last.
  EXPECT_EQ(run.usableGroups, frames);
  EXPECT_EQ(run.verifiedGroups, frames + 1);
  EXPECT_EQ(run.failedGroups, 0);
  EXPECT_EQ(numberAfter(run.errorLines, "info: frames "), frames);
  EXPECT_EQ(numberAfter(run.errorLines, run.udpDestination + ": "), frames + 1);  // datagrams sent

  const long startup = numberAfter(run.errorLines, "; resident ");  // the "running" line
  const long end = numberAfter(run.errorLines, "memory: resident ");
  std::printf("%ld frames in %.1f s; resident %ld kB after start-up, %ld kB at the end (%+ld)\n",
              frames, run.seconds, startup, end, end - startup);
  ASSERT_GT(startup, 0);
  EXPECT_LE(startup, 2 * kStartupResidentKiB);
  EXPECT_LE(end, startup + kGrowthSlackKiB);

  // The tracer's line: the loop thread allocated nothing from its first step to its last.
  const std::string trace = "syclop_alloc_trace: loop thread: ";
  long traces = 0;
  for (const std::string& line : run.errorLines) {
    if (!line.starts_with(trace)) continue;
    ++traces;
    std::printf("%s\n", line.c_str());
  }
  ASSERT_EQ(traces, 1) << "no line from " SYCLOP_ALLOC_TRACE;
  EXPECT_EQ(numberAfter(run.errorLines, trace), 0);
  EXPECT_EQ(numberAfter(run.errorLines, " allocations over "), frames + 1);  // steps
}

}  // namespace
}  // namespace syclop::test

// syclopd_outputs: the pose outputs behind the loop's one interface. CAN: every status goes out
// with the wire code of its name, a report becomes the group the DBC describes, and the group
// after a bus recovery says so.
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <string>

#include "loop_fakes.hpp"
#include "syclop/hal/can_output.hpp"
#include "syclop/hal/log.hpp"

namespace syclop::test {
namespace {

// A valid report of a pose with distinct sigmas: 2, 3, 1 mm and 0.05, 0.1, 0.2 degrees.
PoseReport validReport(std::uint64_t frameSeq) {
  PoseReport report;
  report.status = PoseStatus::kOk;
  report.frameSeq = frameSeq;
  report.haveFrame = true;
  report.captureNs = 5 * kNsPerSecond;
  report.latencyMs = 31.4;
  report.localizeMs = 20.5;
  report.pose.t = {1953.52, -901.44, 512.96};
  report.pose.r = {degToRad(0.12), degToRad(-0.34), degToRad(-106.5)};
  report.covariance.diagonal() << 4.0, 9.0, 1.0, std::pow(degToRad(0.05), 2),
      std::pow(degToRad(0.1), 2), std::pow(degToRad(0.2), 2);
  report.reprojRmsPx = 0.37;
  report.inliers = 12;
  report.droppedFrames = 3;
  return report;
}

// The product's statuses and the wire's reasons share their names (the DBC's VAL_ table), and
// no two statuses share a code.
TEST(CanOutput, EveryStatusHasTheWireCodeOfItsName) {
  std::set<can::Reason> codes;
  for (int i = 0; i < kPoseStatusCount; ++i) {
    const PoseStatus status = PoseStatus(i);
    const char* wireName = can::reasonName(canReason(status));
    ASSERT_NE(wireName, nullptr) << poseStatusName(status);
    EXPECT_STREQ(wireName, poseStatusName(status));
    codes.insert(canReason(status));
  }
  EXPECT_EQ(codes.size(), std::size_t(kPoseStatusCount));
  EXPECT_STREQ(poseStatusName(PoseStatus(kPoseStatusCount)), "?");
}

// A valid report arrives as a whole group with the pose in mm and degrees (rz wrapped into
// [0, 360)), its sigmas, the frame sequence, latency and quality; an invalid one carries no pose
// but still explains itself (reason, RMS, inliers).
TEST(CanOutput, AReportGoesOutAsTheGroupTheDbcDescribes) {
  ScriptedCanSink sink;
  NullLog log;
  CanOutput output(sink, can::kDefaultBaseId, log);
  output.publish(validReport(70000));
  PoseReport refused = validReport(70001);
  refused.status = PoseStatus::kHighRms;
  refused.reprojRmsPx = 4.5;
  refused.inliers = 5;
  output.publish(refused);

  const std::vector<ReceivedGroup> groups = receiveGroups(sink.wire);
  ASSERT_EQ(groups.size(), 2u);
  const can::PoseGroup& g = groups[0].group;
  EXPECT_EQ(groups[0].frames, 7);
  EXPECT_TRUE(groups[0].e2eOk);
  EXPECT_TRUE(g.status.valid);
  EXPECT_EQ(g.status.reason, can::Reason::kOk);
  EXPECT_EQ(g.status.frameSeq, 70000u & 0xFFFFu);
  EXPECT_NEAR(g.status.latencyMs, 31.4, 0.051);
  EXPECT_NEAR(g.xy.xMm, 1953.52, 0.051);
  EXPECT_NEAR(g.xy.yMm, -901.44, 0.051);
  EXPECT_NEAR(g.zRz.zMm, 512.96, 0.051);
  EXPECT_NEAR(g.zRz.rzDeg, 360 - 106.5, 0.0051);
  EXPECT_NEAR(g.tilt.rxDeg, 0.12, 0.0051);
  EXPECT_NEAR(g.tilt.ryDeg, -0.34, 0.0051);
  EXPECT_NEAR(g.sigmaPos.xMm, 2.0, 0.051);
  EXPECT_NEAR(g.sigmaPos.yMm, 3.0, 0.051);
  EXPECT_NEAR(g.sigmaPos.zMm, 1.0, 0.051);
  EXPECT_NEAR(g.sigmaRot.rxDeg, 0.05, 0.0051);
  EXPECT_NEAR(g.sigmaRot.ryDeg, 0.1, 0.0051);
  EXPECT_NEAR(g.sigmaRot.rzDeg, 0.2, 0.0051);
  EXPECT_NEAR(g.quality.reprojRmsPx, 0.37, 0.0051);
  EXPECT_EQ(g.quality.inliers, 12u);
  EXPECT_EQ(g.quality.droppedFrames, 3u);

  const can::PoseGroup& r = groups[1].group;
  EXPECT_FALSE(r.status.valid);
  EXPECT_EQ(r.status.reason, can::Reason::kHighRms);
  EXPECT_TRUE(std::isnan(r.xy.xMm));
  EXPECT_TRUE(std::isnan(r.sigmaPos.xMm));
  EXPECT_NEAR(r.quality.reprojRmsPx, 4.5, 0.0051);
  EXPECT_EQ(r.quality.inliers, 5u);
}

// Counts beyond the wire's fields saturate rather than wrap: 2^40 dropped frames are 65535 on
// the wire, not 0.
TEST(CanOutput, CountsSaturate) {
  PoseReport report = validReport(1);
  report.droppedFrames = std::uint64_t(1) << 40;
  report.inliers = 1 << 20;
  ScriptedCanSink sink;
  NullLog log;
  CanOutput output(sink, can::kDefaultBaseId, log);
  output.publish(report);
  const std::vector<ReceivedGroup> groups = receiveGroups(sink.wire);
  ASSERT_EQ(groups.size(), 1u);
  EXPECT_EQ(groups[0].group.quality.droppedFrames, 65535u);
  EXPECT_EQ(groups[0].group.quality.inliers, 65535u);
}

// The first group after the bus came back is invalid with BusRecovered although the report was
// valid (the receiver resynchronises on it); the next one is the pose again. It is logged once.
TEST(CanOutput, TheGroupAfterABusRecoverySaysSo) {
  ScriptedCanSink sink;
  sink.offFrom = 1;
  sink.offUntil = 2;
  NullLog log;
  CanOutput output(sink, can::kDefaultBaseId, log);
  for (std::uint64_t seq = 0; seq < 4; ++seq) output.publish(validReport(seq));
  const std::vector<ReceivedGroup> groups = receiveGroups(sink.wire);
  EXPECT_EQ(reasonNames(groups), (std::vector<std::string>{"Ok", "BusRecovered", "Ok"}));
  ASSERT_EQ(groups.size(), 3u);
  EXPECT_EQ(groups[1].group.status.frameSeq, 2u);
  EXPECT_TRUE(std::isnan(groups[1].group.xy.xMm));
  EXPECT_EQ(log.lines(LogLevel::kWarning), 1);
}

}  // namespace
}  // namespace syclop::test

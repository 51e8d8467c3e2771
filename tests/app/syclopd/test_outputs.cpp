// syclopd_outputs: the pose outputs behind the loop's one interface. CAN: every status goes out
// with the wire code of its name, a report becomes the group the DBC describes, and the group
// after a bus recovery says so. UDP: every report is one line of strict JSON (checked with
// nlohmann-json, apart from the formatter) holding the report's values in the documented units,
// whatever the numbers; it arrives as one datagram on a loopback socket.
#include <gtest/gtest.h>
#include <sys/socket.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "loop_fakes.hpp"
#include "pose_outputs.hpp"
#include "syclop/drivers/ip_address.hpp"
#include "syclop/drivers/udp_output.hpp"
#include "syclop/hal/can_output.hpp"
#include "syclop/hal/log.hpp"
#include "syclop/hal/pose_json.hpp"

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

// ---- The JSON line ------------------------------------------------------------------------

using nlohmann::json;

// The line for `report` parsed by a strict parser (nlohmann-json refuses NaN, Infinity, trailing
// commas and control characters); the line must be exactly one line, '\n' last.
json parseLine(const PoseReport& report, std::uint64_t reportSeq = 0) {
  std::array<char, kPoseJsonMax> buffer{};
  const std::size_t length = formatPoseJson(report, reportSeq, buffer);
  EXPECT_GT(length, 0u);
  EXPECT_LE(length, kPoseJsonMax);
  const std::string line(buffer.data(), length);
  EXPECT_EQ(line.find('\n'), length - 1) << line;
  return json::parse(line);  // throws (and fails the test) on anything that is not JSON
}

const std::vector<std::string> kFields = {
    "report_seq",  "frame_seq", "valid",      "status", "capture_ns", "latency_ms",
    "localize_ms", "x_mm",      "y_mm",       "z_mm",   "rx_deg",     "ry_deg",
    "rz_deg",      "source",    "covariance", "rms_px", "inliers",    "dropped_frames"};

void expectFields(const json& j) {
  std::vector<std::string> keys;
  for (const auto& item : j.items()) keys.push_back(item.key());
  std::sort(keys.begin(), keys.end());
  std::vector<std::string> expected = kFields;
  std::sort(expected.begin(), expected.end());
  EXPECT_EQ(keys, expected) << j.dump();
}

// A valid report: the pose in mm and degrees (heading in [0, 360)), the covariance in mm^2,
// mm deg and deg^2, row by row, the counts and times as given.
TEST(PoseJson, AValidReportCarriesItsValuesInTheDocumentedUnits) {
  PoseReport report = validReport(70000);
  report.covariance(0, 4) = 0.002;  // mm rad
  report.covariance(4, 0) = 0.002;
  const json j = parseLine(report, 41);
  expectFields(j);
  EXPECT_EQ(j["report_seq"], 41);
  EXPECT_EQ(j["frame_seq"], 70000);
  EXPECT_EQ(j["valid"], true);
  EXPECT_EQ(j["status"], "Ok");
  EXPECT_EQ(j["capture_ns"], 5 * kNsPerSecond);
  EXPECT_NEAR(j["latency_ms"].get<double>(), 31.4, 1e-9);
  EXPECT_NEAR(j["localize_ms"].get<double>(), 20.5, 1e-9);
  EXPECT_NEAR(j["x_mm"].get<double>(), 1953.52, 1e-6);
  EXPECT_NEAR(j["y_mm"].get<double>(), -901.44, 1e-6);
  EXPECT_NEAR(j["z_mm"].get<double>(), 512.96, 1e-6);
  EXPECT_NEAR(j["rx_deg"].get<double>(), 0.12, 1e-7);
  EXPECT_NEAR(j["ry_deg"].get<double>(), -0.34, 1e-7);
  EXPECT_NEAR(j["rz_deg"].get<double>(), 360 - 106.5, 1e-7);
  ASSERT_TRUE(j["covariance"].is_array());
  ASSERT_EQ(j["covariance"].size(), 36u);
  const json& c = j["covariance"];
  EXPECT_NEAR(c[0].get<double>(), 4.0, 1e-5);                      // x x, mm^2
  EXPECT_NEAR(c[7].get<double>(), 9.0, 1e-5);                      // y y
  EXPECT_NEAR(c[3 * 6 + 3].get<double>(), 0.05 * 0.05, 1e-8);      // rx rx, deg^2
  EXPECT_NEAR(c[5 * 6 + 5].get<double>(), 0.2 * 0.2, 1e-8);        // rz rz
  EXPECT_NEAR(c[0 * 6 + 4].get<double>(), radToDeg(0.002), 1e-6);  // x ry, mm deg
  EXPECT_NEAR(c[4 * 6 + 0].get<double>(), radToDeg(0.002), 1e-6);
  EXPECT_EQ(c[1].get<double>(), 0.0);
  EXPECT_NEAR(j["rms_px"].get<double>(), 0.37, 1e-9);
  EXPECT_EQ(j["inliers"], 12);
  EXPECT_EQ(j["dropped_frames"], 3);
}

// Invalid reports carry no pose (null, never a number a consumer could take for one) but say
// why; a report without a frame has no capture time, latency or RMS. Every status parses, under
// its fixed name.
TEST(PoseJson, InvalidReportsHaveNullPosesAndTheirStatus) {
  for (int i = 0; i < kPoseStatusCount; ++i) {
    PoseReport report = validReport(9);
    report.status = PoseStatus(i);
    const json j = parseLine(report);
    expectFields(j);
    EXPECT_EQ(j["status"], poseStatusName(report.status));
    EXPECT_EQ(j["valid"], report.status == PoseStatus::kOk);
    if (report.status == PoseStatus::kOk) continue;
    for (const char* name : {"x_mm", "y_mm", "z_mm", "rx_deg", "ry_deg", "rz_deg", "covariance"})
      EXPECT_TRUE(j[name].is_null()) << name << " in " << j.dump();
    EXPECT_EQ(j["inliers"], 12);  // the failure explained
  }
  PoseReport noFrame;
  noFrame.status = PoseStatus::kNoFrame;
  const json j = parseLine(noFrame);
  for (const char* name : {"capture_ns", "latency_ms", "localize_ms", "rms_px"})
    EXPECT_TRUE(j[name].is_null()) << name << " in " << j.dump();
  EXPECT_EQ(j["inliers"], 0);
}

// Whatever the numbers (NaN, infinities, the largest and smallest doubles, -0, the largest
// counters), the line is strict JSON, non-finite values are null and finite ones come back to the
// digits printed. And no line can pass kPoseJsonMax: the line of a report of zeros plus, for each
// number, the most characters a double ("-1.7976931348623157e+308", 24) or a counter (20) can
// take, plus the longest status name, is within it.
TEST(PoseJson, AnyNumbersGiveStrictJsonWithinTheDatagramLimit) {
  const double inf = std::numeric_limits<double>::infinity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double huge = -std::numeric_limits<double>::max();
  const double tiny = -std::numeric_limits<double>::denorm_min();
  for (double v : {nan, inf, -inf, huge, tiny, -0.0, -1.2345678901234e-300}) {
    PoseReport report = validReport(std::numeric_limits<std::uint64_t>::max());
    report.latencyMs = v;
    report.localizeMs = v;
    report.reprojRmsPx = v;
    report.pose.t = {v, v, v};
    report.pose.r = {v, v, v};
    report.covariance.setConstant(v);
    report.droppedFrames = std::numeric_limits<std::uint64_t>::max();
    report.captureNs = std::numeric_limits<MonoNs>::max();
    const json j = parseLine(report, std::numeric_limits<std::uint64_t>::max());
    expectFields(j);
    EXPECT_EQ(j["frame_seq"].get<std::uint64_t>(), std::numeric_limits<std::uint64_t>::max());
    EXPECT_EQ(j["x_mm"].is_null(), !std::isfinite(v)) << v;
    EXPECT_EQ(j["covariance"][0].is_null(), !std::isfinite(v)) << v;
    if (std::isfinite(v)) {
      EXPECT_NEAR(j["x_mm"].get<double>(), v, std::abs(v) * 1e-9);
    }
  }

  PoseReport zeros;
  zeros.status = PoseStatus::kOk;
  zeros.haveFrame = true;
  zeros.latencyMs = 0;
  zeros.localizeMs = 0;
  zeros.reprojRmsPx = 0;
  std::array<char, kPoseJsonMax> buffer{};
  const std::size_t zeroLength = formatPoseJson(zeros, 0, buffer);
  const std::size_t doubles = 6 + 36 + 3;
  const std::size_t counters = 4;  // report_seq, frame_seq, capture_ns, dropped_frames
  const std::size_t bound = zeroLength + doubles * 23 + counters * 19 + 9 /* inliers */ +
                            std::strlen("TriggerTimeout") - std::strlen("Ok") + 1 /* false */;
  EXPECT_LE(bound, kPoseJsonMax);
  std::printf("longest possible line: %zu bytes (limit %zu)\n", bound, kPoseJsonMax);
}

// A buffer too small for the line gives 0 (nothing to send), never a cut line, and is never
// written past its end.
TEST(PoseJson, ABufferTooSmallGivesNothing) {
  const PoseReport report = validReport(1);
  std::array<char, kPoseJsonMax> full{};
  const std::size_t length = formatPoseJson(report, 0, full);
  ASSERT_GT(length, 100u);
  for (std::size_t size = 0; size <= length; ++size) {
    std::vector<char> buffer(size + 1, '#');
    const std::size_t written = formatPoseJson(report, 0, std::span<char>(buffer.data(), size));
    EXPECT_EQ(written, 0u) << size;
    EXPECT_EQ(buffer[size], '#') << size;
  }
  std::vector<char> exact(length + 1);
  EXPECT_EQ(formatPoseJson(report, 0, exact), length);
}

// ---- The UDP output -------------------------------------------------------------------------

void expectDatagrams(const char* address, int family) {
  LoopbackReceiver receiver(family);
  if (receiver.fd() < 0) GTEST_SKIP() << "cannot bind a UDP socket on " << address;
  NullLog log;
  Result<std::unique_ptr<UdpOutput>> output = UdpOutput::create({address, receiver.port()}, log);
  ASSERT_TRUE(output.ok()) << output.error().message;
  PoseReport refused = validReport(2);
  refused.status = PoseStatus::kNoMatch;
  (*output)->publish(validReport(1));
  (*output)->publish(refused);
  (*output)->publish(validReport(3));
  const std::vector<std::string> datagrams = receiver.receive();
  ASSERT_EQ(datagrams.size(), 3u);
  for (std::size_t i = 0; i < datagrams.size(); ++i) {
    EXPECT_EQ(datagrams[i].find('\n'), datagrams[i].size() - 1) << "one line per datagram";
    const json j = json::parse(datagrams[i]);
    EXPECT_EQ(j["report_seq"], i);
    EXPECT_EQ(j["status"], i == 1 ? "NoMatch" : "Ok");
  }
  EXPECT_EQ((*output)->counters().sent, 3u);
  EXPECT_EQ((*output)->counters().errors, 0u);
  char state[80];
  (*output)->formatState(state, sizeof state);
  EXPECT_EQ(std::string(state), "udp " + std::string((*output)->destination()) + " ok");
}

// Each report is one datagram holding one JSON line, numbered in order, over IPv4 and IPv6.
TEST(UdpOutput, EachReportIsOneDatagramOnLoopback) {
  expectDatagrams("127.0.0.1", AF_INET);
}
TEST(UdpOutput, EachReportIsOneDatagramOnIpv6Loopback) {
  expectDatagrams("::1", AF_INET6);
}

// Only numeric addresses (no name lookup at start-up) and real ports are accepted.
TEST(UdpOutput, ABadDestinationIsRefusedWithWhatIsWrong) {
  NullLog log;
  Result<std::unique_ptr<UdpOutput>> name = UdpOutput::create({"navigation.local", 5005}, log);
  ASSERT_FALSE(name.ok());
  EXPECT_EQ(name.error().message,
            "output.udp.address 'navigation.local': must be a numeric IPv4 or IPv6 address");
  Result<std::unique_ptr<UdpOutput>> port = UdpOutput::create({"127.0.0.1", 0}, log);
  ASSERT_FALSE(port.ok());
  EXPECT_EQ(port.error().message, "output.udp.port 0: must be 1 .. 65535");
  EXPECT_TRUE(isNumericAddress("fd00::20"));
  EXPECT_FALSE(isNumericAddress("127.0.0.1:5005"));
}

// The loop sees the configured outputs as one: each report reaches both, the state line names
// both, and one output's fatal error is the whole's.
TEST(PoseOutputs, EveryReportReachesEveryOutput) {
  LoopbackReceiver receiver(AF_INET);
  ASSERT_GE(receiver.fd(), 0);
  NullLog log;
  ScriptedCanSink sink;
  CanOutput can(sink, can::kDefaultBaseId, log);
  Result<std::unique_ptr<UdpOutput>> udp = UdpOutput::create({"127.0.0.1", receiver.port()}, log);
  ASSERT_TRUE(udp.ok()) << udp.error().message;
  PoseOutputs outputs;
  outputs.add(can);
  outputs.add(**udp);
  outputs.publish(validReport(1));
  outputs.publish(validReport(2));
  EXPECT_EQ(receiveGroups(sink.wire).size(), 2u);
  EXPECT_EQ(receiver.receive().size(), 2u);
  char state[120];
  outputs.formatState(state, sizeof state);
  EXPECT_EQ(std::string(state), "bus active; udp " + std::string((*udp)->destination()) + " ok");
  char small[13];  // room for the first state and "; " only: the line ends after the first
  outputs.formatState(small, sizeof small);
  EXPECT_EQ(std::string(small), "bus active");
  EXPECT_STREQ(outputs.fatalError(), "");
}

}  // namespace
}  // namespace syclop::test

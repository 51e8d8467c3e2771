// syclopd_replay: the real daemon over the recorded Table 4 frames (board/config/
// replay-table4.toml) into a candump log, decoded with the DBC (tests/hal/can's reader, apart
// from the production codec); every frame must give a valid pose within the localization
// issue's accuracy of truth.csv. With --udp to a loopback port, the UDP stream must bring one
// JSON datagram per report with the poses of the CAN log. And the command line: --check writes
// nothing, a CAN log that cannot be written is an error, bad values are refused with a reason.
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "../../hal/can/dbc_reader.hpp"
#include "loop_fakes.hpp"
#include "syclop/can/candump_log.hpp"
#include "syclop/can/protocol.hpp"
#include "syclop/formats/truth_file.hpp"

namespace syclop::test {
namespace {

// The localization issue's targets on the Table 4 frames (the paper: 16.5 mm worst, 10.5 mm
// RMS, 0.3 degrees): 5 mm worst and 2 mm RMS in the plane, 0.1 degree in rz; z and the tilts
// within the same budget.
constexpr double kMaxPlanarErrorMm = 5.0;
constexpr double kMaxPlanarRmsMm = 2.0;
constexpr double kMaxZErrorMm = 5.0;
constexpr double kMaxAngleErrorDeg = 0.1;
// And about twice what the loop sends today (measured through the CAN signals, whose 0.1 mm and
// 0.01 degree steps round the localizer's 0.183 mm, 0.061 mm and 0.003 degree): worst planar
// 0.220 mm, RMS 0.084 mm, z 0.100 mm; every angle rounds to the truth, so one step at most.
constexpr double kWorstPlanarMm = 0.45;
constexpr double kPlanarRmsMm = 0.17;
constexpr double kWorstZMm = 0.2;
constexpr double kWorstAngleDeg = 0.01 + 1e-9;

const std::string kFrames = SYCLOP_SOURCE_DIR "/tests/data/frames/table4";

struct Row {
  double v[6];  // x y z mm, rx ry rz degrees
};

double wrapDeg(double d) {
  return std::fmod(d + 540.0, 360.0) - 180.0;
}

// A fresh path in the temporary folder (ctest runs test binaries in parallel).
std::string tempPath(const char* name) {
  return (std::filesystem::temp_directory_path() /
          ("syclopd_replay_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

// syclopd over replay-table4.toml into `log`, with `extra` options; its exit status.
int runSyclopd(const std::string& log, const std::string& extra = "") {
  const std::string cmd = std::string(SYCLOPD) +
                          " --config " SYCLOP_SOURCE_DIR
                          "/board/config/replay-table4.toml --can-log " +
                          log + " " + extra + " 2>/dev/null";
  return std::system(cmd.c_str());
}

// Every group of the log decoded with the DBC (signal name -> physical value, NaN for the
// "Invalid" value); a group is Status .. Quality.
std::vector<std::map<std::string, double>> decodeGroups(const std::string& log) {
  std::vector<std::map<std::string, double>> groups;
  Result<Dbc> dbc = loadDbc(SYCLOP_SOURCE_DIR "/board/can/syclop.dbc");
  EXPECT_TRUE(dbc.ok()) << dbc.error().message;
  Result<std::vector<CandumpRecord>> records = loadCandumpLog(log);
  EXPECT_TRUE(records.ok()) << records.error().message;
  if (!dbc || !records) return groups;
  std::map<std::string, double> group;
  for (const CandumpRecord& r : *records) {
    for (const DbcMessage& m : dbc->messages) {
      if (m.id != r.frame.id) continue;
      if (m.name == "SYCLOP_Status") group.clear();
      for (const DbcSignal& s : m.signals) {
        const std::int64_t raw = dbcExtract(r.frame.data, s);
        const auto invalid = s.values.find(raw);
        group[s.name] = invalid != s.values.end() && invalid->second == "Invalid"
                            ? std::nan("")
                            : dbcPhysical(s, raw);
      }
      if (m.name == "SYCLOP_Quality") groups.push_back(group);
    }
  }
  return groups;
}

// The office drive (board/config/replay-office.toml, with the map the build generates): every
// frame valid through both doorways, within 2x of what the localizer measures on it (2.37 mm,
// 0.045 degrees), and the bus saying how each pose was found (the first Global, then Tracked,
// or Relocalized where tracking let go within the step).
TEST(SyclopdReplay, OfficeDriveThroughBothDoorways) {
  const std::string frames = SYCLOP_SOURCE_DIR "/tests/data/frames/office/drive";
  Result<std::vector<TruthPose>> rows = loadTruth(frames);
  ASSERT_TRUE(rows.ok()) << rows.error().message;
  // The committed configuration with absolute paths and the generated map.
  std::ifstream in(SYCLOP_SOURCE_DIR "/board/config/replay-office.toml");
  std::string config((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const auto& [from, to] : {std::pair<std::string, std::string>{"\"../maps/office-floor\"",
                                                                     "\"" SYCLOP_OFFICE_MAP "\""},
                                 {"\"../../", "\"" SYCLOP_SOURCE_DIR "/"},
                                 {"\"../", "\"" SYCLOP_SOURCE_DIR "/board/"}}) {
    const std::size_t at = config.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    config.replace(at, from.size(), to);
  }
  const std::string configPath = tempPath("office.toml");
  std::ofstream(configPath) << config;
  const std::string log = tempPath("office.log");
  const std::string cmd =
      std::string(SYCLOPD) + " --config " + configPath + " --can-log " + log + " 2>/dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const std::vector<std::map<std::string, double>> groups = decodeGroups(log);
  std::filesystem::remove(log);
  std::filesystem::remove(configPath);
  int n = 0;
  int tracked = 0;
  double worstPlanar = 0;
  double worstRz = 0;
  for (const auto& g : groups) {
    if (g.at("Reason") == 14) continue;  // Stopping
    const std::size_t k = std::size_t(g.at("FrameSeq"));
    ASSERT_LT(k, rows->size());
    ASSERT_EQ(g.at("Valid"), 1) << "frame " << k + 1 << ": reason " << g.at("Reason");
    const Pose<double>& t = (*rows)[k].pose;
    worstPlanar = std::max(worstPlanar, std::hypot(g.at("X") - t.t.x(), g.at("Y") - t.t.y()));
    worstRz = std::max(worstRz, std::abs(wrapDeg(g.at("Rz") - radToDeg(t.r.z()))));
    EXPECT_EQ(g.at("Source"), n == 0 ? 0 : g.at("Source") == 2 ? 2 : 1) << "frame " << k + 1;
    tracked += g.at("Source") == 1;
    ++n;
  }
  std::printf("office drive through syclopd: %d groups, %d tracked, worst %.2f mm, %.3f deg\n", n,
              tracked, worstPlanar, worstRz);
  EXPECT_EQ(n, int(rows->size()));
  EXPECT_GE(tracked, 28);
  EXPECT_LE(worstPlanar, 4.8);
  EXPECT_LE(worstRz, 0.1);
}

TEST(SyclopdReplay, EveryTable4PoseWithinAccuracy) {
  ASSERT_TRUE(std::filesystem::exists(kFrames + "/truth.csv")) << kFrames << ": no recorded frames";
  Result<std::vector<TruthPose>> rows = loadTruth(kFrames);
  ASSERT_TRUE(rows.ok()) << rows.error().message;
  std::map<long, Row> truth;
  for (const TruthPose& t : *rows)
    truth[t.frame] = {{t.pose.t.x(), t.pose.t.y(), t.pose.t.z(), radToDeg(t.pose.r.x()),
                       radToDeg(t.pose.r.y()), radToDeg(t.pose.r.z())}};
  ASSERT_FALSE(truth.empty());

  const std::string log = tempPath("table4.log");
  ASSERT_EQ(runSyclopd(log), 0);
  const std::vector<std::map<std::string, double>> groups = decodeGroups(log);
  std::filesystem::remove(log);

  const long first = truth.begin()->first;
  std::map<long, bool> seen;
  double sumSq = 0;
  int n = 0;
  double worstPlanar = 0;
  double worstZ = 0;
  double worstAngle = 0;
  for (const auto& g : groups) {
    if (g.at("Reason") == 14) continue;  // Stopping
    const long frame = first + long(g.at("FrameSeq"));
    ASSERT_EQ(g.at("Valid"), 1) << "frame " << frame << ": reason " << g.at("Reason");
    ASSERT_TRUE(truth.count(frame)) << "frame " << frame << " not in truth.csv";
    const Row& t = truth[frame];
    const double planar = std::hypot(g.at("X") - t.v[0], g.at("Y") - t.v[1]);
    EXPECT_LE(planar, kMaxPlanarErrorMm) << "frame " << frame;
    EXPECT_LE(std::abs(g.at("Z") - t.v[2]), kMaxZErrorMm) << "frame " << frame;
    EXPECT_LE(std::abs(wrapDeg(g.at("Rx") - t.v[3])), kMaxAngleErrorDeg) << "frame " << frame;
    EXPECT_LE(std::abs(wrapDeg(g.at("Ry") - t.v[4])), kMaxAngleErrorDeg) << "frame " << frame;
    EXPECT_LE(std::abs(wrapDeg(g.at("Rz") - t.v[5])), kMaxAngleErrorDeg) << "frame " << frame;
    sumSq += planar * planar;
    ++n;
    seen[frame] = true;
    worstPlanar = std::max(worstPlanar, planar);
    worstZ = std::max(worstZ, std::abs(g.at("Z") - t.v[2]));
    int k = 3;
    for (const char* angle : {"Rx", "Ry", "Rz"})
      worstAngle = std::max(worstAngle, std::abs(wrapDeg(g.at(angle) - t.v[k++])));
  }
  EXPECT_EQ(seen.size(), truth.size()) << "every recorded frame must give a valid pose";
  ASSERT_GT(n, 0);
  const double rms = std::sqrt(sumSq / n);
  std::printf("%d poses on CAN: worst planar %.3f mm, RMS %.3f mm, z %.3f mm, angle %.4f deg\n", n,
              worstPlanar, rms, worstZ, worstAngle);
  EXPECT_LE(rms, kMaxPlanarRmsMm);
  EXPECT_LE(worstPlanar, kWorstPlanarMm);
  EXPECT_LE(rms, kPlanarRmsMm);
  EXPECT_LE(worstZ, kWorstZMm);
  EXPECT_LE(worstAngle, kWorstAngleDeg);
}

// The acceptance of issue 15's UDP output: syclopd --udp 127.0.0.1:PORT beside --can-log gives
// one datagram per report (the 21 frames and Stopping), each one JSON line, numbered without a
// gap, with the status, frame sequence and pose of the CAN group of the same report: within the
// CAN signals' resolution (0.1 mm, 0.01 degree; half of it from rounding), since the JSON line
// carries the unrounded pose.
TEST(SyclopdReplay, UdpStreamCarriesTheCanLogsPoses) {
  LoopbackReceiver receiver(AF_INET);
  ASSERT_GE(receiver.fd(), 0);
  const std::string port = std::to_string(receiver.port());

  const std::string log = tempPath("udp.log");
  ASSERT_EQ(runSyclopd(log, "--udp 127.0.0.1:" + port), 0);
  const std::vector<std::map<std::string, double>> groups = decodeGroups(log);
  std::filesystem::remove(log);

  // The datagrams wait in the socket's buffer (22 of about 760 bytes).
  const std::vector<std::string> datagrams = receiver.receive();

  ASSERT_EQ(groups.size(), 22u);
  ASSERT_EQ(datagrams.size(), groups.size());
  double worstMm = 0;
  double worstDeg = 0;
  std::size_t longest = 0;
  for (std::size_t i = 0; i < datagrams.size(); ++i) {
    const std::string& d = datagrams[i];
    longest = std::max(longest, d.size());
    ASSERT_EQ(d.find('\n'), d.size() - 1) << "datagram " << i << ": one line";
    const nlohmann::json j = nlohmann::json::parse(d);  // strict: throws on anything else
    const std::map<std::string, double>& g = groups[i];
    EXPECT_EQ(j["report_seq"], i);
    EXPECT_EQ(j["frame_seq"].get<std::uint64_t>() & 0xFFFF, std::uint64_t(g.at("FrameSeq")));
    const char* reason = can::reasonName(can::Reason(int(g.at("Reason"))));
    ASSERT_NE(reason, nullptr);
    EXPECT_EQ(j["status"], reason) << "datagram " << i;
    EXPECT_EQ(j["valid"], g.at("Valid") == 1) << "datagram " << i;
    EXPECT_EQ(j["inliers"], g.at("Inliers")) << "datagram " << i;
    if (g.at("Valid") != 1) {
      EXPECT_TRUE(j["x_mm"].is_null());
      continue;
    }
    for (const auto& [field, signal] :
         std::map<std::string, std::string>{{"x_mm", "X"}, {"y_mm", "Y"}, {"z_mm", "Z"}}) {
      const double difference = std::abs(j[field].get<double>() - g.at(signal));
      EXPECT_LE(difference, 0.05 + 1e-9) << field << " of datagram " << i;
      worstMm = std::max(worstMm, difference);
    }
    for (const auto& [field, signal] :
         std::map<std::string, std::string>{{"rx_deg", "Rx"}, {"ry_deg", "Ry"}, {"rz_deg", "Rz"}}) {
      const double difference = std::abs(wrapDeg(j[field].get<double>() - g.at(signal)));
      EXPECT_LE(difference, 0.005 + 1e-9) << field << " of datagram " << i;
      worstDeg = std::max(worstDeg, difference);
    }
    const nlohmann::json& covariance = j["covariance"];
    EXPECT_NEAR(std::sqrt(covariance[0].get<double>()), g.at("SigmaX"), 0.05 + 1e-6);
    EXPECT_NEAR(std::sqrt(covariance[35].get<double>()), g.at("SigmaRz"), 0.005 + 1e-6);
  }
  std::printf("%zu datagrams, longest %zu bytes; JSON vs CAN: worst %.4f mm, %.5f deg\n",
              datagrams.size(), longest, worstMm, worstDeg);
}

// `command` run through the shell; its exit status and what it wrote on stderr.
struct CommandResult {
  int status = -1;
  std::vector<std::string> errorLines;
};
CommandResult runCommand(const std::string& command) {
  const std::string errors = tempPath("stderr.txt");
  CommandResult run;
  const int raw = std::system((command + " 2>" + errors).c_str());
  run.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  std::ifstream in(errors);
  for (std::string line; std::getline(in, line);) run.errorLines.push_back(line);
  std::filesystem::remove(errors);
  return run;
}

// --check checks the CAN log it is given and leaves it as it is (issue 16: it used to truncate
// it); a log it could not create is the error the real run would give.
TEST(SyclopdCommandLine, CheckLeavesTheCanLogAlone) {
  const std::string log = tempPath("kept.log");
  const std::string content = "(1.000000) can0 680#0000000000000000\n";
  std::ofstream(log) << content;
  const std::string check = std::string(SYCLOPD) +
                            " --config " SYCLOP_SOURCE_DIR
                            "/board/config/replay-table4.toml --check --can-log ";
  EXPECT_EQ(runCommand(check + log).status, 0);
  std::ifstream in(log);
  const std::string after((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(after, content);
  std::filesystem::remove(log);

  const std::string lost = tempPath("no-such-folder") + "/x.log";
  const CommandResult bad = runCommand(check + lost);
  EXPECT_EQ(bad.status, 1);
  ASSERT_FALSE(bad.errorLines.empty());
  EXPECT_EQ(bad.errorLines.back(),
            "syclopd: " + lost + ": cannot create CAN log: No such file or directory");
}

// A CAN log that cannot be written is an error: exit status 1 and one line naming the log and
// the reason, last on stderr (issue 16: --can-log /dev/full used to exit 0 with a count).
TEST(SyclopdCommandLine, AnUnwritableCanLogIsAnError) {
  const CommandResult run = runCommand(std::string(SYCLOPD) + " --config " SYCLOP_SOURCE_DIR
                                                              "/board/config/replay-table4.toml "
                                                              "--can-log /dev/full");
  EXPECT_EQ(run.status, 1);
  ASSERT_FALSE(run.errorLines.empty());
  EXPECT_EQ(run.errorLines.back(),
            "syclopd: /dev/full: cannot write the CAN log: No space left on device");
  const long mentions = std::count_if(
      run.errorLines.begin(), run.errorLines.end(),
      [](const std::string& line) { return line.find("cannot write") != std::string::npos; });
  EXPECT_EQ(mentions, 1);
}

// The command line (CLI11): a bad value or a missing option is exit status 2 with a line that
// names the option and what is wrong, before anything is loaded; --help is 0.
TEST(SyclopdCommandLine, BadValuesAreRefusedWithWhatIsWrong) {
  const std::string syclopd = std::string(SYCLOPD) + " ";
  const std::string config = "--config " SYCLOP_SOURCE_DIR "/board/config/replay-table4.toml ";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {config + "--udp nav:5005",
       "--udp: 'nav:5005': 'nav' is not a numeric IPv4 or IPv6 address (IPv6 in brackets: "
       "[::1]:5005)"},
      {config + "--udp 127.0.0.1",
       "--udp: '127.0.0.1': must be ADDRESS:PORT (an IPv6 address "
       "in brackets)"},
      {config + "--udp [::1]:70000", "--udp: '[::1]:70000': port '70000' must be 1 .. 65535"},
      {config + "--udp 127.0.0.1:50x5", "--udp: '127.0.0.1:50x5': port '50x5' must be 1 .. 65535"},
      {"--check", "--config is required"},
      {config + "frames/", "The following argument was not expected: frames/"},
  };
  for (const auto& [arguments, message] : cases) {
    const CommandResult run = runCommand(syclopd + arguments);
    EXPECT_EQ(run.status, 2) << arguments;
    ASSERT_FALSE(run.errorLines.empty()) << arguments;
    EXPECT_EQ(run.errorLines.front(), message) << arguments;
  }
  EXPECT_EQ(runCommand(syclopd + "--help >/dev/null").status, 0);
  // An IPv6 destination in brackets is accepted (checked; nothing sent, no log created).
  const std::string log = tempPath("never.log");
  EXPECT_EQ(
      runCommand(syclopd + config + "--check --can-log " + log + " --udp [::1]:5005 >/dev/null")
          .status,
      0);
  EXPECT_FALSE(std::filesystem::exists(log));
}

}  // namespace
}  // namespace syclop::test

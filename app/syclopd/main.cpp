// syclopd: the robot's localization daemon. Start-up (all allocation), real-time set-up,
// READY to systemd, then the loop until SIGTERM (or the end of a replay).
#include <signal.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "alloc_checkpoint.hpp"
#include "daemon.hpp"
#include "daemon_config.hpp"
#include "realtime.hpp"
#include "resident_memory.hpp"
#include "syclop/hal/log.hpp"

namespace {

// Exit status of a command line that cannot be parsed (as before CLI11, and as syclop-decode).
constexpr int kUsage = 2;

volatile std::sig_atomic_t gStop = 0;
volatile std::sig_atomic_t gReport = 0;

void onStop(int) {
  gStop = 1;
}
void onReport(int) {
  gReport = 1;
}

// The handlers only set flags; the loop reads them between steps, which the cycle deadline
// bounds (drivers resume their waits after a signal rather than report a missing frame).
void installHandlers() {
  struct sigaction sa {};
  sigemptyset(&sa.sa_mask);
  sa.sa_handler = onStop;
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGINT, &sa, nullptr);
  sa.sa_handler = onReport;
  sigaction(SIGUSR1, &sa, nullptr);
  sa.sa_handler = SIG_IGN;
  sigaction(SIGPIPE, &sa, nullptr);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"syclopd: the SYCLOP localization daemon (camera -> pose on CAN and UDP)"};
  app.footer(
      "signals: SIGTERM/SIGINT stop cleanly (last report: Stopping); SIGUSR1 logs latencies\n");
  std::string configPath;
  std::string canLog;
  std::string udp;
  bool checkOnly = false;
  app.add_option("--config", configPath,
                 "the TOML configuration (board/config/syclopd.toml on the robot)")
      ->required()
      ->type_name("FILE");
  app.add_option("--can-log", canLog, "write the bus to this candump log instead of can.sink")
      ->type_name("FILE");
  app.add_option("--udp", udp,
                 "send the JSON pose stream to ADDRESS:PORT ([::1]:PORT for IPv6) instead of "
                 "[output.udp]")
      ->type_name("ADDRESS:PORT")
      ->check([](const std::string& text) {
        const syclop::Result<syclop::UdpDestination> destination =
            syclop::parseUdpDestination(text);
        return destination ? std::string() : destination.error().message;
      });
  app.add_flag("--check", checkOnly, "load and check the configuration, then exit");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : kUsage;
  }

  // Under systemd stderr goes to the journal, which reads "<N>" level prefixes.
  syclop::StderrLog log(std::getenv("JOURNAL_STREAM") != nullptr);
  syclop::Result<syclop::DaemonConfig> config = syclop::loadDaemonConfig(configPath);
  if (!config) {
    std::fprintf(stderr, "syclopd: %s\n", config.error().message.c_str());
    return 1;
  }
  if (!udp.empty()) {
    const syclop::Result<syclop::UdpDestination> destination = syclop::parseUdpDestination(udp);
    config->udp = true;
    config->udpAddress = destination->address;
    config->udpPort = destination->port;
  }
  installHandlers();
  syclop::DaemonOptions options;
  options.canLog = canLog;
  options.checkOnly = checkOnly;
  syclop::Result<std::unique_ptr<syclop::Daemon>> daemon =
      syclop::Daemon::create(*config, options, log);
  if (!daemon) {
    std::fprintf(stderr, "syclopd: %s\n", daemon.error().message.c_str());
    return 1;
  }
  if (checkOnly) {
    std::printf("%s: configuration ok\n", configPath.c_str());
    return 0;
  }
  const syclop::Status rt =
      syclop::applyRealtime({config->lockMemory, config->priority, config->cpus});
  if (!rt) {
    std::fprintf(stderr, "syclopd: %s: %s\n", configPath.c_str(), rt.error().message.c_str());
    return 1;
  }

  syclop::Daemon& d = **daemon;
  d.watchdog().ready();
  d.watchdog().status("running");
  const syclop::AllocCheckpoint checkpoint;
  const syclop::ResidentMemory memory = syclop::readResidentMemory();
  log.printf(syclop::LogLevel::kNotice, "running: CAN base 0x%03X; resident %ld kB (peak %ld kB)",
             unsigned(config->baseId), memory.residentKiB, memory.peakKiB);
  checkpoint("loop-start", d.loop().counters().steps);
  const std::uint64_t reports = d.loop().run(&gStop, &gReport);
  checkpoint("loop-end", d.loop().counters().steps);
  d.loop().report();
  // An output that can never deliver again (a CAN log on a full disk) ended the loop: an error,
  // said last, in one line.
  const char* fatal = d.loop().fatalError();
  if (fatal[0] != '\0') {
    std::fprintf(stderr, "syclopd: %s\n", fatal);
    return 1;
  }
  log.printf(syclop::LogLevel::kNotice, "stopped after %llu reports",
             static_cast<unsigned long long>(reports));
  return 0;
}

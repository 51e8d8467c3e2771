// syclopd: the robot's localization daemon. Start-up (all allocation), real-time set-up,
// READY to systemd, then the loop until SIGTERM (or the end of a replay).
#include <getopt.h>
#include <signal.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "daemon.hpp"
#include "daemon_config.hpp"
#include "realtime.hpp"
#include "syclop/hal/log.hpp"

namespace {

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

void usage(std::FILE* out) {
  std::fputs(
      "usage: syclopd --config FILE [--can-log OUT.log] [--check]\n"
      "  --config FILE    the TOML configuration (board/config/syclopd.toml on the robot)\n"
      "  --can-log FILE   write the bus to a candump log instead of can.sink\n"
      "  --check          load and check the configuration, then exit\n"
      "signals: SIGTERM/SIGINT stop cleanly (last group: Stopping); SIGUSR1 logs latencies\n",
      out);
}

}  // namespace

int main(int argc, char** argv) {
  std::string configPath, canLog;
  bool checkOnly = false;
  static const option kOptions[] = {{"config", required_argument, nullptr, 'c'},
                                    {"can-log", required_argument, nullptr, 'l'},
                                    {"check", no_argument, nullptr, 'k'},
                                    {"help", no_argument, nullptr, 'h'},
                                    {nullptr, 0, nullptr, 0}};
  for (int c; (c = getopt_long(argc, argv, "c:l:kh", kOptions, nullptr)) != -1;) {
    switch (c) {
      case 'c':
        configPath = optarg;
        break;
      case 'l':
        canLog = optarg;
        break;
      case 'k':
        checkOnly = true;
        break;
      case 'h':
        usage(stdout);
        return 0;
      default:
        usage(stderr);
        return 2;
    }
  }
  if (configPath.empty() || optind != argc) {
    usage(stderr);
    return 2;
  }

  // Under systemd stderr goes to the journal, which reads "<N>" level prefixes.
  syclop::StderrLog log(std::getenv("JOURNAL_STREAM") != nullptr);
  syclop::Result<syclop::DaemonConfig> config = syclop::loadDaemonConfig(configPath);
  if (!config) {
    std::fprintf(stderr, "syclopd: %s\n", config.error().message.c_str());
    return 1;
  }
  installHandlers();
  syclop::Result<std::unique_ptr<syclop::Daemon>> daemon =
      syclop::Daemon::create(*config, canLog, log);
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
  log.printf(syclop::LogLevel::kNotice, "running: CAN base 0x%03X", unsigned(config->baseId));
  const std::uint64_t reports = d.loop().run(&gStop, &gReport);
  d.loop().report();
  log.printf(syclop::LogLevel::kNotice, "stopped after %llu reports",
             static_cast<unsigned long long>(reports));
  return 0;
}

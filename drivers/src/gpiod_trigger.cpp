// libgpiod v2 trigger. States: kRequested (edge events flowing) -(read or wait error)->
// kBackoff -(delay, doubling)-> re-request. The newest edge wins; older ones count as missed.
#include "syclop/drivers/gpiod_trigger.hpp"

#include <gpiod.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <filesystem>
#include <vector>

#include "fd_util.hpp"

namespace syclop {

namespace {

constexpr std::size_t kEventCapacity = 16;  // per read; the kernel keeps more in its own queue

// RAII for the libgpiod objects (STYLE: every request lives in an RAII type).
struct ChipDeleter {
  void operator()(gpiod_chip* c) const { gpiod_chip_close(c); }
};
struct SettingsDeleter {
  void operator()(gpiod_line_settings* s) const { gpiod_line_settings_free(s); }
};
struct LineConfigDeleter {
  void operator()(gpiod_line_config* c) const { gpiod_line_config_free(c); }
};
struct RequestConfigDeleter {
  void operator()(gpiod_request_config* c) const { gpiod_request_config_free(c); }
};
struct RequestDeleter {
  void operator()(gpiod_line_request* r) const { gpiod_line_request_release(r); }
};
struct BufferDeleter {
  void operator()(gpiod_edge_event_buffer* b) const { gpiod_edge_event_buffer_free(b); }
};
using Chip = std::unique_ptr<gpiod_chip, ChipDeleter>;
using Request = std::unique_ptr<gpiod_line_request, RequestDeleter>;

std::string chipPath(const std::string& chip) {
  return chip.find('/') == std::string::npos ? "/dev/" + chip : chip;
}

}  // namespace

struct GpiodTrigger::Impl {
  GpiodOptions options;
  Log& log;
  Clock& clock;
  std::string path;  // chip resolved at create()
  unsigned int offset = 0;
  Request request;
  std::unique_ptr<gpiod_edge_event_buffer, BufferDeleter> buffer;
  bool haveSeqno = false;
  unsigned long lastSeqno = 0;
  MonoNs backoffNs = 0;
  MonoNs retryAt = 0;
  TriggerCounters counters;
  char error[160] = {};

  Impl(const GpiodOptions& o, Log& l, Clock& c) : options(o), log(l), clock(c) {}

  void fail(const char* what, int err) {
    char msg[120];
    formatError(msg, sizeof msg, what, err);
    std::snprintf(error, sizeof error, "trigger %s line %u: %s", path.c_str(), offset, msg);
    ++counters.errors;
  }

  // Finds the chip and offset the options name.
  bool resolve(std::string* why) {
    namespace fs = std::filesystem;
    if (options.offset >= 0) {
      path = chipPath(options.chip);
      offset = unsigned(options.offset);
      Chip chip(gpiod_chip_open(path.c_str()));
      if (!chip) {
        *why = path + ": cannot open GPIO chip (trigger.chip)";
        return false;
      }
      return true;
    }
    std::vector<std::string> chips;
    if (!options.chip.empty()) {
      chips.push_back(chipPath(options.chip));
    } else {
      std::error_code ec;
      for (const fs::directory_entry& e : fs::directory_iterator("/dev", ec))
        if (gpiod_is_gpiochip_device(e.path().c_str())) chips.push_back(e.path().string());
      std::sort(chips.begin(), chips.end());
    }
    for (const std::string& c : chips) {
      Chip chip(gpiod_chip_open(c.c_str()));
      if (!chip) continue;
      const int o = gpiod_chip_get_line_offset_from_name(chip.get(), options.line.c_str());
      if (o >= 0) {
        path = c;
        offset = unsigned(o);
        return true;
      }
    }
    *why = "trigger.line '" + options.line + "': no GPIO line of that name (" +
           std::to_string(chips.size()) + " chips searched)";
    return false;
  }

  bool requestLine() {
    request.reset();
    Chip chip(gpiod_chip_open(path.c_str()));
    if (!chip) {
      fail("open chip", errno);
      return false;
    }
    std::unique_ptr<gpiod_line_settings, SettingsDeleter> settings(gpiod_line_settings_new());
    std::unique_ptr<gpiod_line_config, LineConfigDeleter> lineCfg(gpiod_line_config_new());
    std::unique_ptr<gpiod_request_config, RequestConfigDeleter> reqCfg(gpiod_request_config_new());
    if (!settings || !lineCfg || !reqCfg) {
      fail("libgpiod allocation", ENOMEM);
      return false;
    }
    gpiod_line_settings_set_direction(settings.get(), GPIOD_LINE_DIRECTION_INPUT);
    const gpiod_line_edge edge =
        options.edge == GpiodOptions::Edge::kRising    ? GPIOD_LINE_EDGE_RISING
        : options.edge == GpiodOptions::Edge::kFalling ? GPIOD_LINE_EDGE_FALLING
                                                       : GPIOD_LINE_EDGE_BOTH;
    gpiod_line_settings_set_edge_detection(settings.get(), edge);
    gpiod_line_settings_set_debounce_period_us(settings.get(), unsigned(options.debounceUs));
    // Frames carry CLOCK_MONOTONIC stamps; edges must be on the same clock to compare them.
    gpiod_line_settings_set_event_clock(settings.get(), GPIOD_LINE_CLOCK_MONOTONIC);
    const unsigned int offsets[1] = {offset};
    if (gpiod_line_config_add_line_settings(lineCfg.get(), offsets, 1, settings.get()) < 0) {
      fail("line config", errno);
      return false;
    }
    gpiod_request_config_set_consumer(reqCfg.get(), "syclopd");
    request.reset(gpiod_chip_request_lines(chip.get(), reqCfg.get(), lineCfg.get()));
    if (!request) {
      fail("request line", errno);
      return false;
    }
    haveSeqno = false;
    backoffNs = options.backoffMinNs;
    return true;
  }

  void reset(MonoNs now, const char* why, int err) {
    fail(why, err);
    log.printf(LogLevel::kWarning, "%s; re-requesting in %lld ms", error,
               static_cast<long long>(backoffNs / kNsPerMs));
    request.reset();
    ++counters.resets;
    retryAt = now + backoffNs;
    backoffNs = std::min(backoffNs * 2, options.backoffMaxNs);
  }
};

Result<std::unique_ptr<GpiodTrigger>> GpiodTrigger::create(const GpiodOptions& options, Log& log,
                                                           Clock& clock) {
  if (options.offset < 0 && options.line.empty())
    return Error{"trigger: a line name (trigger.line) or chip + offset is needed"};
  if (options.debounceUs < 0) return Error{"trigger.debounce_us: must be >= 0"};
  auto impl = std::make_unique<Impl>(options, log, clock);
  impl->backoffNs = options.backoffMinNs;
  std::string why;
  if (!impl->resolve(&why)) return Error{why};
  impl->buffer.reset(gpiod_edge_event_buffer_new(kEventCapacity));
  if (!impl->buffer) return Error{"trigger: cannot allocate the edge event buffer"};
  if (!impl->requestLine()) return Error{impl->error};
  log.printf(LogLevel::kNotice, "trigger: %s line %u, debounce %d us", impl->path.c_str(),
             impl->offset, options.debounceUs);
  return std::unique_ptr<GpiodTrigger>(new GpiodTrigger(std::move(impl)));
}

GpiodTrigger::GpiodTrigger(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
GpiodTrigger::~GpiodTrigger() = default;

TriggerStatus GpiodTrigger::wait(MonoNs deadline, TriggerEvent* event) {
  Impl& s = *impl_;
  MonoNs now = s.clock.now();
  if (!s.request) {
    if (now < s.retryAt) return TriggerStatus::kError;
    if (!s.requestLine()) {
      s.reset(now, "request line", errno);
      return TriggerStatus::kError;
    }
  }
  int w;
  do {  // a signal (SIGUSR1 report) is not a silent trigger: wait out the deadline
    now = s.clock.now();
    w = gpiod_line_request_wait_edge_events(s.request.get(), deadline > now ? deadline - now : 0);
  } while (w < 0 && errno == EINTR);
  if (w < 0) {
    s.reset(s.clock.now(), "wait for edge", errno);
    return TriggerStatus::kError;
  }
  if (w == 0) return TriggerStatus::kTimeout;

  // Drain what is queued (bounded): the newest edge is the one to serve.
  std::uint32_t got = 0;
  std::uint64_t newestNs = 0;
  unsigned long newestSeqno = 0;
  for (int round = 0; round < 4; ++round) {
    const int n =
        gpiod_line_request_read_edge_events(s.request.get(), s.buffer.get(), kEventCapacity);
    if (n < 0) {
      s.reset(s.clock.now(), "read edge events", errno);
      return TriggerStatus::kError;
    }
    for (int i = 0; i < n; ++i) {
      gpiod_edge_event* e = gpiod_edge_event_buffer_get_event(s.buffer.get(), unsigned(i));
      newestNs = gpiod_edge_event_get_timestamp_ns(e);
      newestSeqno = gpiod_edge_event_get_line_seqno(e);
      ++got;
    }
    if (n < int(kEventCapacity) || gpiod_line_request_wait_edge_events(s.request.get(), 0) <= 0)
      break;
  }
  if (got == 0) return TriggerStatus::kTimeout;
  // The kernel's per-line sequence number also counts edges its own queue overflowed on.
  std::uint64_t edges = got;
  if (s.haveSeqno && newestSeqno > s.lastSeqno) edges = newestSeqno - s.lastSeqno;
  s.haveSeqno = true;
  s.lastSeqno = newestSeqno;
  s.counters.edges += edges;
  s.counters.missed += edges - 1;
  event->timeNs = MonoNs(newestNs);
  event->seq = s.counters.edges;
  event->missed = std::uint32_t(edges - 1);
  return TriggerStatus::kEdge;
}

TriggerCounters GpiodTrigger::counters() const {
  return impl_->counters;
}
const char* GpiodTrigger::lastError() const {
  return impl_->error;
}

}  // namespace syclop

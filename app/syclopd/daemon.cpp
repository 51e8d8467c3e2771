// Builds syclopd's parts from the configuration. Drivers a build left out (their library was
// missing) are refused here with the key that asked for them.
#include "daemon.hpp"

#include "localizer_factory.hpp"
#include "syclop/drivers/socketcan_sink.hpp"
#include "syclop/drivers/v4l2_camera.hpp"
#include "syclop/formats/sensor_file.hpp"
#include "syclop/hal/candump_sink.hpp"
#include "syclop/hal/replay_frame_source.hpp"
#include "syclop/hal/timer_trigger.hpp"
#include "syclop/hal/watchdog.hpp"
#ifdef SYCLOP_HAVE_LIBCAMERA
#include "syclop/drivers/libcamera_camera.hpp"
#endif
#ifdef SYCLOP_HAVE_GPIOD
#include "syclop/drivers/gpiod_trigger.hpp"
#endif
#ifdef SYCLOP_HAVE_SYSTEMD
#include "syclop/drivers/systemd_watchdog.hpp"
#endif

namespace syclop {

namespace {

template <typename T>
Result<std::unique_ptr<FrameSource>> upcast(Result<std::unique_ptr<T>> r) {
  if (!r) return r.error();
  return std::unique_ptr<FrameSource>(std::move(*r));
}

Result<std::unique_ptr<FrameSource>> createCamera(const DaemonConfig& c, int width, int height,
                                                  Clock& clock, Log& log) {
  switch (c.camera) {
    case CameraKind::kReplay: {
      ReplayOptions o;
      o.dir = c.replayDir;
      o.rateHz = c.rateHz;
      o.loop = c.replayLoop;
      o.frames = std::uint64_t(c.replayFrames);
      o.width = width;
      o.height = height;
      Result<std::unique_ptr<ReplayFrameSource>> r = ReplayFrameSource::create(o, clock);
      if (!r) return Error{"camera.replay_dir: " + r.error().message};
      const std::string count =
          c.replayFrames > 0 ? ", " + std::to_string(c.replayFrames) + " frames in all" : "";
      log.printf(LogLevel::kNotice, "camera: replay of %zu frames from %s at %g Hz%s", (*r)->size(),
                 c.replayDir.c_str(), c.rateHz, count.c_str());
      return upcast(std::move(r));
    }
    case CameraKind::kV4l2: {
      V4l2Options o;
      o.device = c.device;
      o.card = c.card;
      o.width = width;
      o.height = height;
      o.format = c.pixelFormat;
      o.buffers = c.buffers;
      o.rateHz = c.rateHz;
      return upcast(V4l2Camera::create(o, clock, log));
    }
    case CameraKind::kLibcamera: {
#ifdef SYCLOP_HAVE_LIBCAMERA
      LibcameraOptions o;
      o.cameraId = c.cameraId;
      o.width = width;
      o.height = height;
      o.format = c.pixelFormat;
      o.buffers = c.buffers;
      return upcast(LibcameraCamera::create(o, clock, log));
#else
      return Error{"camera.source = \"libcamera\": this syclopd was built without libcamera"};
#endif
    }
  }
  return Error{"camera.source: unknown"};
}

Result<std::unique_ptr<Trigger>> createTrigger(const DaemonConfig& c, Clock& clock, Log& log) {
  switch (c.trigger) {
    case TriggerKind::kFreeRunning:
      return std::unique_ptr<Trigger>();
    case TriggerKind::kTimer:
      return std::unique_ptr<Trigger>(
          std::make_unique<TimerTrigger>(clock, msToNs(c.triggerPeriodMs)));
    case TriggerKind::kGpio: {
#ifdef SYCLOP_HAVE_GPIOD
      GpiodOptions o;
      o.chip = c.gpioChip;
      o.offset = c.gpioOffset;
      o.line = c.gpioLine;
      o.edge = c.edge == TriggerEdge::kRising    ? GpiodOptions::Edge::kRising
               : c.edge == TriggerEdge::kFalling ? GpiodOptions::Edge::kFalling
                                                 : GpiodOptions::Edge::kBoth;
      o.debounceUs = c.debounceUs;
      Result<std::unique_ptr<GpiodTrigger>> r = GpiodTrigger::create(o, log, clock);
      if (!r) return r.error();
      return std::unique_ptr<Trigger>(std::move(*r));
#else
      (void)log;
      return Error{"trigger.mode = \"gpio\": this syclopd was built without libgpiod"};
#endif
    }
  }
  return Error{"trigger.mode: unknown"};
}

// Null in check mode for a candump log, which is then only checked.
Result<std::unique_ptr<CanSink>> createCanSink(const DaemonConfig& c, const DaemonOptions& options,
                                               Clock& clock, Log& log) {
  if (!options.canLog.empty() || c.sink == SinkKind::kCandump) {
    const std::string& path = options.canLog.empty() ? c.logFile : options.canLog;
    if (path.empty())
      return Error{c.path +
                   ": key 'can.log' is required with can.sink = \"candump\" (or --can-log)"};
    if (options.checkOnly) {
      const Status target = CandumpSink::checkTarget(path);
      if (!target) return target.error();
      return std::unique_ptr<CanSink>();
    }
    Result<std::unique_ptr<CandumpSink>> r = CandumpSink::create(path, c.interface);
    if (!r) return r.error();
    return std::unique_ptr<CanSink>(std::move(*r));
  }
  SocketCanOptions o;
  o.interface = c.interface;
  Result<std::unique_ptr<SocketCanSink>> r = SocketCanSink::create(o, log, clock);
  if (!r) return r.error();
  return std::unique_ptr<CanSink>(std::move(*r));
}

}  // namespace

LoopOptions loopOptions(const DaemonConfig& c) {
  LoopOptions o;
  o.timing.cycleDeadlineNs = msToNs(c.cycleDeadlineMs);
  o.timing.triggerFrameTimeoutNs = msToNs(c.triggerFrameTimeoutMs);
  o.timing.maxLatencyNs = msToNs(c.maxLatencyMs);
  o.timing.startupGraceNs = msToNs(c.startupGraceMs);
  o.timing.statusPeriodNs = msToNs(c.statusPeriodMs);
  o.tracking = c.tracking;
  o.trackingMaxAgeNs = msToNs(c.trackingMaxAgeMs);
  return o;
}

Result<std::unique_ptr<Daemon>> Daemon::create(const DaemonConfig& config,
                                               const DaemonOptions& options, Log& log) {
  std::unique_ptr<Daemon> d(new Daemon(config));
  Result<SensorParams<double>> sensor = loadSensorFile(config.sensorFile);
  if (!sensor) return Error{"sensor.file: " + sensor.error().message};

  // A frame no search can solve must not hold the loop past its cycle: the fallback searches
  // stop at half the cycle deadline (LocalizerConfig::searchBudgetMs).
  LocalizerSetup setup{*sensor, config.mapDir, config.baseFile, 0.5 * config.cycleDeadlineMs,
                       config.searchThreads};
  Result<std::unique_ptr<FrameLocalizer>> localizer = createLocalizer(setup, log);
  if (!localizer) return Error{"map: " + localizer.error().message};
  d->localizer_ = std::move(*localizer);

  Result<std::unique_ptr<FrameSource>> source =
      createCamera(config, sensor->width, sensor->height, d->clock_, log);
  if (!source) return source.error();
  d->source_ = std::move(*source);
  if (config.exposure.enabled)
    d->exposure_ = std::make_unique<ExposureController>(
        config.exposure, meteringRegion(SensorModel<double>(*sensor)),
        d->source_->exposureControl(), log);

  Result<std::unique_ptr<Trigger>> trigger = createTrigger(config, d->clock_, log);
  if (!trigger) return trigger.error();
  d->trigger_ = std::move(*trigger);

  Result<std::unique_ptr<CanSink>> canSink = createCanSink(config, options, d->clock_, log);
  if (!canSink) return canSink.error();
  d->canSink_ = std::move(*canSink);
  if (d->canSink_ != nullptr) {
    d->canOutput_ = std::make_unique<CanOutput>(*d->canSink_, config.baseId, log);
    d->outputs_.add(*d->canOutput_);
  }
  if (config.udp) {
    UdpOutputOptions udp;
    udp.address = config.udpAddress;
    udp.port = std::uint16_t(config.udpPort);
    Result<std::unique_ptr<UdpOutput>> output = UdpOutput::create(udp, log);
    if (!output) return output.error();
    d->udpOutput_ = std::move(*output);
    d->outputs_.add(*d->udpOutput_);
  }

  if (options.checkOnly) return d;

#ifdef SYCLOP_HAVE_SYSTEMD
  d->watchdog_ = SystemdWatchdog::create();
#else
  d->watchdog_ = std::make_unique<NullWatchdog>();
#endif
  // The loop kicks once per step; a step waits up to the cycle deadline (and, triggered, then up
  // to the frame timeout for the edge's frame) before it localizes.
  const LoopOptions loop = loopOptions(config);
  const MonoNs longestWait = loop.timing.cycleDeadlineNs +
                             (d->trigger_ != nullptr ? loop.timing.triggerFrameTimeoutNs : 0);
  const MonoNs watchdogNs = d->watchdog_->intervalNs();
  if (watchdogNs > 0 && longestWait >= watchdogNs / 2)
    log.printf(LogLevel::kWarning,
               "watchdog every %lld ms, but a step may wait %lld ms (loop.cycle_deadline_ms%s) "
               "before localizing: the service manager may stop syclopd between two frames",
               static_cast<long long>(watchdogNs / kNsPerMs),
               static_cast<long long>(longestWait / kNsPerMs),
               d->trigger_ != nullptr ? " + trigger.frame_timeout_ms" : "");

  LoopParts parts{d->clock_,     *d->source_, d->trigger_.get(), *d->localizer_, d->outputs_,
                  *d->watchdog_, log,         d->exposure_.get()};
  d->loop_ = std::make_unique<PoseLoop>(parts, loop);
  return d;
}

}  // namespace syclop

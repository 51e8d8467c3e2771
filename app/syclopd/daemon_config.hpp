// syclopd's configuration file (TOML): what to load, which drivers, bus IDs, rates, real-time
// options. Relative paths are relative to the configuration file's folder.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "exposure_controller.hpp"
#include "syclop/algo/core/result.hpp"

namespace syclop {

enum class CameraKind : std::uint8_t { kReplay, kV4l2, kLibcamera };
enum class TriggerKind : std::uint8_t { kFreeRunning, kTimer, kGpio };
enum class TriggerEdge : std::uint8_t { kRising, kFalling, kBoth };
enum class SinkKind : std::uint8_t { kSocketCan, kCandump };

struct DaemonConfig {
  std::string path;  // the file itself, for messages

  // [localizer]
  std::string sensorFile;  // sensor.file: board/sensors/*.toml
  std::string mapDir;      // map.dir: board/maps/<name>
  std::string baseFile;    // map.base: the image base ("" until an engine needs one)

  // [camera]
  CameraKind camera = CameraKind::kV4l2;
  std::string device;                // v4l2: /dev/video0 or a udev name; "" to find by card
  std::string card;                  // v4l2: the driver's card name (VIDIOC_QUERYCAP), if no device
  std::string cameraId;              // libcamera: camera id, "" for the first one
  std::string pixelFormat = "auto";  // a pixelFormatName() (pixel_format.hpp), R8, or auto
  int buffers = 4;                   // driver buffers, fixed at start-up
  double rateHz = 25;                // camera (or replay) frame rate
  std::string replayDir;             // replay: folder of frames
  bool replayLoop = false;           // replay: start over after the last frame
  std::int64_t replayFrames = 0;     // replay: end after this many frames, starting over as
                                     // often as needed (a soak test); 0: no count

  // [trigger]
  TriggerKind trigger = TriggerKind::kFreeRunning;
  double triggerPeriodMs = 40;  // timer
  std::string gpioChip;         // gpio: /dev/gpiochipN or gpiochipN ("" with line name)
  int gpioOffset = -1;          // gpio: line offset on the chip
  std::string gpioLine;         // gpio: line name, instead of chip + offset
  TriggerEdge edge = TriggerEdge::kRising;
  int debounceUs = 0;
  double triggerFrameTimeoutMs = 100;  // edge -> its frame

  // [can]
  SinkKind sink = SinkKind::kSocketCan;
  std::string interface = "can0";
  std::uint32_t baseId = 0x680;
  std::string logFile;  // candump: the log to write

  // [output.udp]: the JSON pose stream for a navigation computer; off without the section.
  bool udp = false;
  std::string udpAddress;  // numeric IPv4 or IPv6 address
  int udpPort = 0;         // 1 .. 65535

  // [loop]
  double cycleDeadlineMs = 120;
  int searchThreads = 1;  // the global search's threads (LoadedLocalizer::useThreads)
  double maxLatencyMs = 200;
  double startupGraceMs = 3000;
  double statusPeriodMs = 1000;

  // [tracking]
  bool tracking = true;
  double trackingMaxAgeMs = 500;

  // [exposure]: the firmware's exposure controller (exposure_controller.hpp)
  ExposureLimits exposure;

  // [realtime]
  bool lockMemory = true;
  int priority = 0;       // SCHED_FIFO priority 1..99; 0: normal scheduling
  std::vector<int> cpus;  // CPU affinity; empty: any
};

// "ADDRESS:PORT" ("127.0.0.1:5005", "[fd00::20]:5005") as [output.udp]'s address and port, for
// syclopd --udp; the error says what is wrong with `text`.
struct UdpDestination {
  std::string address;
  int port = 0;
};
Result<UdpDestination> parseUdpDestination(const std::string& text);

// Reads and checks the file. Every key is known, typed and in range or the result is one line
// "<file>:<line>: key '<section.key>' = <value>: <what is wrong>".
Result<DaemonConfig> loadDaemonConfig(const std::string& path);
Result<DaemonConfig> parseDaemonConfig(const std::string& text, const std::string& path);

}  // namespace syclop

// V4L2 capture (Linux): a camera opened by path or card name, mmap streaming with a fixed
// buffer count, 8-bit luma out of the formats of pixel_format.hpp, exposure time and gain set
// through the device's controls, and a reset state machine for faults.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "syclop/algo/core/result.hpp"
#include "syclop/drivers/pixel_format.hpp"
#include "syclop/hal/clock.hpp"
#include "syclop/hal/exposure_control.hpp"
#include "syclop/hal/frame_source.hpp"
#include "syclop/hal/log.hpp"

namespace syclop {

struct V4l2Options {
  std::string device;  // "/dev/video0", a udev symlink ("/dev/syclop-camera"); or "" and:
  std::string card;    // the card name VIDIOC_QUERYCAP reports, looked up in /dev/video*
  // frame size, pixels (the sensor's)
  int width = 0;
  int height = 0;
  std::string format = "auto";  // a pixelFormatName(), or auto (the first offered, planar first)
  int buffers = 4;              // mmap buffers, fixed
  double rateHz = 0;            // frame rate to ask for; 0: the driver's default
  MonoNs stallTimeoutNs = msToNs(2000);  // streaming without a frame this long: reset
  MonoNs backoffMinNs = msToNs(100);     // first reopen delay; doubles per failure
  MonoNs backoffMaxNs = msToNs(5000);
};

// Failure counters, one per kind (PX4 style), for the log and tests on a real device.
struct V4l2Counters {
  std::uint64_t openFailures = 0;    // device missing or not openable
  std::uint64_t formatFailures = 0;  // S_FMT / REQBUFS / mmap refused
  std::uint64_t streamFailures = 0;  // STREAMON, QBUF, DQBUF, poll errors
  std::uint64_t unplugs = 0;         // ENODEV
  std::uint64_t stalls = 0;          // no frame for stallTimeout while streaming
};

class V4l2Camera final : public FrameSource, public ExposureControl {
 public:
  // Checks the options and allocates the luma buffer. A missing device is not an error here:
  // the camera starts in back-off and the loop reports CameraLost until it appears. A device
  // that is there but cannot give the format or size is an error naming the device.
  static Result<std::unique_ptr<V4l2Camera>> create(const V4l2Options& options, Clock& clock,
                                                    Log& log);
  ~V4l2Camera() override;
  V4l2Camera(const V4l2Camera&) = delete;
  V4l2Camera& operator=(const V4l2Camera&) = delete;

  FrameStatus acquire(MonoNs deadline, Frame* frame) override;
  void release(const Frame& frame) override;
  bool pending() override;
  int width() const override { return options_.width; }
  int height() const override { return options_.height; }
  FrameSourceCounters counters() const override { return counters_; }
  const char* lastError() const override { return error_; }
  ExposureControl* exposureControl() override { return this; }
  const V4l2Counters& v4l2Counters() const { return v4l2_; }

  // exposure_absolute (or exposure) and gain (or analogue_gain), queried at each open.
  ExposureRanges exposureRanges() const override { return ranges_; }
  bool setExposure(const ExposureSetting& setting) override;

 private:
  enum class State : std::uint8_t { kClosed, kStreaming, kBackoff };
  struct Mapping {
    void* addr = nullptr;
    std::size_t length = 0;
  };

  V4l2Camera(const V4l2Options& options, Clock& clock, Log& log);
  bool open(MonoNs now);  // kClosed -> kStreaming, or false with error_ set
  void reset(MonoNs now, const char* why, int err);  // any -> kBackoff
  void closeDevice();
  std::string resolveDevice() const;
  bool negotiate();
  void describeOffered(char* out, std::size_t size);  // formats and sizes, for the refusal
  void queryControls();
  bool applyExposure();
  void fail(const char* what, int err);

  V4l2Options options_;
  Clock& clock_;
  Log& log_;
  State state_ = State::kClosed;
  int fd_ = -1;
  PixelLayout layout_;              // what S_FMT settled on
  std::vector<Mapping> maps_;       // sized at create(): options.buffers
  std::vector<std::uint8_t> luma_;  // packed formats' luma, width * height
  int out_ = -1;                    // buffer index lent to the loop
  MonoNs backoffNs_ = 0;
  MonoNs retryAt_ = 0;
  MonoNs lastFrameNs_ = 0;
  FrameSequence sequence_;
  FrameSourceCounters counters_;
  V4l2Counters v4l2_;
  // Exposure: the control ids found at open (0: none), exposure_absolute's 100 us unit, and
  // the setting the controller asked for, applied again at every open.
  ExposureRanges ranges_;
  std::uint32_t exposureId_ = 0;
  double exposureUnitUs_ = 1;
  std::uint32_t gainId_ = 0;
  bool hasAutoExposure_ = false;
  bool hasAutoGain_ = false;
  bool manualSet_ = false;  // auto exposure turned off on this open
  bool haveSetting_ = false;
  ExposureSetting setting_;
  char error_[480] = {};
};

}  // namespace syclop

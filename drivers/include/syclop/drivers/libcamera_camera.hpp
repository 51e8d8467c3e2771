// libcamera capture (libcamera >= 0.3): one camera by id or the first one, a fixed stream
// configuration, buffers allocated once, requests re-queued as the loop gives frames back, each
// carrying the exposure time and gain the loop asked for.
#pragma once

#include <memory>
#include <string>

#include "syclop/algo/core/result.hpp"
#include "syclop/hal/clock.hpp"
#include "syclop/hal/exposure_control.hpp"
#include "syclop/hal/frame_source.hpp"
#include "syclop/hal/log.hpp"

namespace syclop {

struct LibcameraOptions {
  std::string cameraId;  // libcamera's id ("/base/soc/.../imx219@10"); "" for the first
  // stream size, pixels (the sensor's)
  int width = 0;
  int height = 0;
  std::string format = "auto";  // a pixelFormatName() (R8 for GREY), or auto (planar first)
  int buffers = 4;
  MonoNs stallTimeoutNs = msToNs(2000);  // no completed request this long: reset
  MonoNs backoffMinNs = msToNs(200);
  MonoNs backoffMaxNs = msToNs(5000);
};

// libcamera completes requests on its own thread; they cross to the loop through a fixed ring
// and an eventfd, so acquire() is a poll() and a pop. Pimpl keeps libcamera's headers (and its
// C++ ABI) out of the app.
class LibcameraCamera final : public FrameSource, public ExposureControl {
 public:
  // A configuration the camera refuses: an error naming the camera. No camera at all, or the
  // named one absent or busy: the source is made anyway, logs why, and acquire() answers kLost
  // (CameraLost on the bus) while it retries with back-off, listing the cameras there are.
  static Result<std::unique_ptr<LibcameraCamera>> create(const LibcameraOptions& options,
                                                         Clock& clock, Log& log);
  ~LibcameraCamera() override;

  FrameStatus acquire(MonoNs deadline, Frame* frame) override;
  void release(const Frame& frame) override;
  bool pending() override;
  int width() const override;
  int height() const override;
  FrameSourceCounters counters() const override;
  const char* lastError() const override;
  ExposureControl* exposureControl() override { return this; }

  // controls::ExposureTime and AnalogueGain, those the camera lists; AeEnable false with them.
  ExposureRanges exposureRanges() const override;
  bool setExposure(const ExposureSetting& setting) override;

  struct Impl;

 private:
  explicit LibcameraCamera(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace syclop

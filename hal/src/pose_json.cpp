// Formats a PoseReport as a JSON line with snprintf into a fixed buffer: every number is checked
// finite first (JSON has no NaN), printed with "%.*g" (a bounded length whatever the value) and
// every name is a fixed ASCII word, so nothing needs escaping.
#include "syclop/hal/pose_json.hpp"

#include <cinttypes>
#include <cmath>
#include <cstdarg>
#include <cstdio>

namespace syclop {

namespace {

// Significant digits: 0.1 um on a 100 m floor, 1e-8 degree; the covariance and the timings need
// no more than the float they came through.
constexpr int kPositionDigits = 10;
constexpr int kAngleDigits = 9;
constexpr int kOtherDigits = 6;

class JsonLine {
 public:
  explicit JsonLine(std::span<char> out) : out_(out) {}

  void open() { append("{"); }
  void close() { append("}\n"); }

  void integer(const char* name, std::uint64_t value) {
    key(name);
    append("%" PRIu64, value);
  }
  void boolean(const char* name, bool value) {
    key(name);
    append(value ? "true" : "false");
  }
  // `word` is one of the program's fixed names (letters only): no escaping.
  void word(const char* name, const char* word) {
    key(name);
    append("\"%s\"", word);
  }
  void number(const char* name, double value, int digits) {
    key(name);
    bareNumber(value, digits);
  }
  void null(const char* name) {
    key(name);
    append("null");
  }
  // A 6x6 matrix as 36 numbers, row by row.
  void matrix(const char* name, const Mat<double, 6, 6>& m) {
    key(name);
    append("[");
    for (int i = 0; i < 36; ++i) {
      if (i > 0) append(",");
      bareNumber(m(i / 6, i % 6), kOtherDigits);
    }
    append("]");
  }

  // The length written, or 0 when the buffer was too small at any point.
  std::size_t length() const { return overflow_ ? 0 : used_; }

 private:
  void key(const char* name) {
    append(first_ ? "\"%s\":" : ",\"%s\":", name);
    first_ = false;
  }

  void bareNumber(double value, int digits) {
    if (!std::isfinite(value)) {
      append("null");
      return;
    }
    // Near the largest double, rounding to fewer digits can print a number above it, which a
    // strict parser refuses as an overflow; 17 digits always read back as the double itself.
    append("%.*g", std::abs(value) >= 1e308 ? 17 : digits, value);
  }

  void append(const char* format, ...) __attribute__((format(printf, 2, 3))) {
    if (overflow_) return;
    std::va_list args;
    va_start(args, format);
    const int n = std::vsnprintf(out_.data() + used_, out_.size() - used_, format, args);
    va_end(args);
    if (n < 0 || std::size_t(n) >= out_.size() - used_) {
      overflow_ = true;
      return;
    }
    used_ += std::size_t(n);
  }

  std::span<char> out_;
  std::size_t used_ = 0;
  bool first_ = true;
  bool overflow_ = false;
};

// Radians to degrees in [-180, 180], or [0, 360) for the heading, as on the CAN bus.
double tiltDeg(double rad) {
  return radToDeg(wrapAngle(rad));
}
double headingDeg(double rad) {
  const double deg = tiltDeg(rad);
  return deg < 0 ? deg + 360 : deg;
}

}  // namespace

std::size_t formatPoseJson(const PoseReport& report, std::uint64_t reportSeq, std::span<char> out) {
  if (out.empty()) return 0;
  JsonLine line(out);
  line.open();
  line.integer("report_seq", reportSeq);
  line.integer("frame_seq", report.frameSeq);
  line.boolean("valid", report.valid());
  line.word("status", poseStatusName(report.status));
  if (report.haveFrame)
    line.integer("capture_ns", std::uint64_t(report.captureNs));
  else
    line.null("capture_ns");
  line.number("latency_ms", report.latencyMs, kOtherDigits);
  line.number("localize_ms", report.localizeMs, kOtherDigits);
  if (report.valid()) {
    line.number("x_mm", report.pose.t.x(), kPositionDigits);
    line.number("y_mm", report.pose.t.y(), kPositionDigits);
    line.number("z_mm", report.pose.t.z(), kPositionDigits);
    line.number("rx_deg", tiltDeg(report.pose.r.x()), kAngleDigits);
    line.number("ry_deg", tiltDeg(report.pose.r.y()), kAngleDigits);
    line.number("rz_deg", headingDeg(report.pose.r.z()), kAngleDigits);
    line.word("source", poseSourceName(report.source));
    // In the units of the pose fields: mm^2, mm deg, deg^2.
    Mat<double, 6, 1> scale;
    scale << 1, 1, 1, radToDeg(1.0), radToDeg(1.0), radToDeg(1.0);
    line.matrix("covariance", scale.asDiagonal() * report.covariance * scale.asDiagonal());
  } else {
    for (const char* name :
         {"x_mm", "y_mm", "z_mm", "rx_deg", "ry_deg", "rz_deg", "source", "covariance"})
      line.null(name);
  }
  line.number("rms_px", report.reprojRmsPx, kOtherDigits);
  line.integer("inliers", std::uint64_t(report.inliers < 0 ? 0 : report.inliers));
  line.integer("dropped_frames", report.droppedFrames);
  line.close();
  return line.length();
}

}  // namespace syclop

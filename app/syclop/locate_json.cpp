// The JSON line of a located frame.
#include "locate_json.hpp"

#include <cmath>
#include <cstdio>

namespace syclop::cli {

std::string locateJson(const std::string& frame, const LocalizeResult& r, double ms) {
  std::string name;
  for (char c : frame) {  // JSON string escaping for the path
    if (c == '"' || c == '\\') name += '\\';
    name += c;
  }
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "{\"frame\":\"%s\", \"valid\":%s, \"x\":%.3f, \"y\":%.3f, \"z\":%.3f, "
                "\"rx\":%.4f, \"ry\":%.4f, \"rz\":%.4f, \"rms_px\":%.4f, \"inliers\":%d, "
                "\"ms\":%.3f, \"status\":\"%s\", \"tracked\":%s}",
                name.c_str(), r.valid ? "true" : "false", r.pose.t.x(), r.pose.t.y(), r.pose.t.z(),
                radToDeg(r.pose.r.x()), radToDeg(r.pose.r.y()),
                radToDeg(std::remainder(r.pose.r.z(), 2 * kPi<double>)) < 0
                    ? radToDeg(std::remainder(r.pose.r.z(), 2 * kPi<double>)) + 360
                    : radToDeg(std::remainder(r.pose.r.z(), 2 * kPi<double>)),
                r.rmsPx, r.inliers, ms, localizeStatusName(r.status), r.tracked ? "true" : "false");
  return buf;
}

}  // namespace syclop::cli

// The JSON line of a located frame.
#include "locate_json.hpp"

#include <cmath>

namespace syclop::cli {

nlohmann::ordered_json jsonNumber(double v, int decimals) {
  if (!std::isfinite(v)) return nullptr;
  const double scale = std::pow(10.0, decimals);
  return std::round(v * scale) / scale;
}

std::string locateJson(const std::string& frame, const LocalizeResult& r, double ms) {
  double rz = radToDeg(wrapAngle(r.pose.r.z()));
  if (rz < 0) rz += 360;
  nlohmann::ordered_json j;
  j["frame"] = frame;
  j["valid"] = r.valid;
  j["x"] = jsonNumber(r.pose.t.x(), 3);
  j["y"] = jsonNumber(r.pose.t.y(), 3);
  j["z"] = jsonNumber(r.pose.t.z(), 3);
  j["rx"] = jsonNumber(radToDeg(r.pose.r.x()));
  j["ry"] = jsonNumber(radToDeg(r.pose.r.y()));
  j["rz"] = jsonNumber(rz);
  j["rms_px"] = jsonNumber(r.rmsPx);
  j["inliers"] = r.inliers;
  j["extracted"] = r.extracted;
  j["ms"] = jsonNumber(ms, 3);
  // Where the time went (microseconds): extraction, base scan + fine search (+ the bearing
  // search when it ran), refinement, the solves.
  j["stage_us"] = {{"extract", jsonNumber(r.extractUs, 1)},
                   {"search", jsonNumber(r.searchUs, 1)},
                   {"refine", jsonNumber(r.refineUs, 1)},
                   {"solve", jsonNumber(r.solveUs, 1)}};
  j["status"] = localizeStatusName(r.status);
  j["tracked"] = r.tracked;
  // Invalid UTF-8 in a file name is replaced rather than thrown on.
  return j.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
}

}  // namespace syclop::cli

// Consistency checks of a calibration pattern description.
#include "syclop/algo/calibration/calib_pattern.hpp"

#include <cmath>

namespace syclop {

std::optional<const char*> validatePattern(const CalibrationPattern& p) {
  if (!(p.square > 0 && std::isfinite(p.square))) return "square must be finite and > 0";
  if (p.columns < 3 || p.rows < 3) return "columns and rows must be at least 3";
  if (p.blackParity != 0 && p.blackParity != 1) return "black_parity must be 0 or 1";
  if (p.faces.empty()) return "at least one face is needed";
  for (const PatternFace& f : p.faces) {
    if (!f.origin.allFinite()) return "a face origin is not finite";
    const auto unit = [](const Vec3<double>& v) { return std::abs(v.norm() - 1) < 1e-3; };
    if (!unit(f.columnDirection) || !unit(f.rowDirection) || !unit(f.normal))
      return "face directions must be unit vectors";
    if (std::abs(f.columnDirection.dot(f.rowDirection)) > 1e-3 ||
        std::abs(f.columnDirection.dot(f.normal)) > 1e-3 ||
        std::abs(f.rowDirection.dot(f.normal)) > 1e-3)
      return "face directions must be orthogonal";
    if (std::abs(f.rowDirection.z()) < 0.999) return "row_direction must be vertical (0, 0, 1)";
  }
  if (p.referenceFace < 0 || p.referenceFace >= int(p.faces.size()))
    return "the reference face is not one of the faces";
  if (p.referenceColumn < 1 || p.referenceColumn >= p.columns - 1 || p.referenceRow < 1 ||
      p.referenceRow >= p.rows - 1)
    return "the reference square must not be on the border of its face";
  if (!p.isBlack(p.referenceColumn, p.referenceRow)) return "the reference square must be black";
  if (!(p.referenceDiameter > 0 && p.referenceDiameter < p.square))
    return "the reference diameter must be in (0, square)";
  return std::nullopt;
}

}  // namespace syclop

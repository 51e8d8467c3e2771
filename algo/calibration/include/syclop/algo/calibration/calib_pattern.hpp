// The calibration box's pattern (SPEC §6): checkerboard faces and the reference mark, in the box
// frame (mm; origin at the mirror apex for a perfect mounting, z up the cone axis).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "syclop/algo/core/types.hpp"

namespace syclop {

// One inner face: corner (c, r), c = 0..columns, r = 0..rows, is at
// origin + c * square * columnDirection + r * square * rowDirection.
struct PatternFace {
  std::string name;
  Vec3<double> origin = Vec3<double>::Zero();
  Vec3<double> columnDirection = Vec3<double>::UnitY();  // unit, horizontal
  Vec3<double> rowDirection = Vec3<double>::UnitZ();     // unit, up the cone axis
  Vec3<double> normal = -Vec3<double>::UnitX();          // unit, towards the axis
};

// Faces listed counter-clockwise seen from above, columns counter-clockwise too, so that the
// vertical edges, face after face, go once around the box in the order of their global index
// g = face * (columns + 1) + c.
struct CalibrationPattern {
  double square = 10;  // mm
  int columns = 22;
  int rows = 12;
  int blackParity = 0;  // square (c, r) is black when (c + r) % 2 == blackParity
  std::vector<PatternFace> faces;
  // The reference mark: a white disc centred in the black square (column, row) of one face.
  int referenceFace = 0;
  int referenceColumn = 0;
  int referenceRow = 0;
  double referenceDiameter = 6;  // mm

  int edgesPerFace() const { return columns + 1; }
  int verticalEdges() const { return int(faces.size()) * edgesPerFace(); }
  Vec3<double> corner(int face, double c, double r) const {
    const PatternFace& f = faces[size_t(face)];
    return f.origin + c * square * f.columnDirection + r * square * f.rowDirection;
  }
  bool isBlack(int c, int r) const { return (c + r) % 2 == blackParity; }
};

// What is wrong with a pattern (for the file loader's messages): std::nullopt when usable.
// Static strings.
std::optional<const char*> validatePattern(const CalibrationPattern& p);

}  // namespace syclop

// The paper's experiment as test data (SPEC §7): the Table 4 trajectory and a stand-in set of
// twelve landmarks on three blocks. Header-only so that tests and benchmarks share it.
#pragma once

#include <array>

#include "syclop/algo/core/pose.hpp"

namespace syclop::test {

inline constexpr int kTrajectoryPositions = 21;
inline constexpr int kSceneLandmarks = 12;

// Table 4 (shared/paper/table4.csv, theory_x_mm, theory_y_mm): 21 positions 50 mm apart.
inline constexpr std::array<std::array<double, 2>, kTrajectoryPositions> kTable4Xy{{
    {953.51, 901.37},   {1001.18, 916.44},  {1048.86, 931.50},  {1096.53, 946.57},
    {1144.21, 961.64},  {1191.88, 976.71},  {1239.56, 991.78},  {1287.24, 1006.85},
    {1334.91, 1021.91}, {1382.59, 1036.98}, {1430.26, 1052.05}, {1477.94, 1067.12},
    {1525.61, 1082.19}, {1573.29, 1097.26}, {1620.96, 1112.33}, {1668.64, 1127.39},
    {1716.31, 1142.46}, {1763.99, 1157.53}, {1811.67, 1172.60}, {1859.34, 1187.67},
    {1907.02, 1202.74},
}};

// Position k (0-based) of the trajectory: Table 4's x, y; the height descending linearly from
// 513.9 to 509.2 mm (the sloping floor); level; rz = 106 degrees.
inline Pose<double> trajectoryPose(int k) {
  Pose<double> p;
  const double z = 513.9 + (509.2 - 513.9) * k / (kTrajectoryPositions - 1);
  p.t << kTable4Xy[k][0], kTable4Xy[k][1], z;
  p.r << 0, 0, degToRad(106.0);
  return p;
}

// Twelve landmarks, four on each of three block faces 1-2.4 m from the trajectory, in a
// 3.5 x 2 m room (mm, world frame). They are a stand-in for the project's map: heights are kept
// within the band the mirror shows from every trajectory position (about 10 degrees below to 4.5
// above the horizontal, SPEC §2), i.e. 360-580 mm at these distances.
inline std::array<Vec3<double>, kSceneLandmarks> sceneLandmarks() {
  return {{
      // Block A against the far wall, face y = 1900 facing -y.
      {700, 1900, 420},
      {880, 1900, 560},
      {1060, 1900, 380},
      {1240, 1900, 520},
      // Block B at the end of the room, face x = 3300 facing -x.
      {3300, 600, 560},
      {3300, 850, 400},
      {3300, 1150, 540},
      {3300, 1400, 370},
      // Block C against the near wall, face y = 100 facing +y.
      {1750, 100, 400},
      {1950, 100, 570},
      {2200, 100, 390},
      {2450, 100, 530},
  }};
}

}  // namespace syclop::test

// The pictures of `syclop calibrate --report DIR`: an overlay per image (lines, conics, points,
// reprojections) and residual plots over all images.
#pragma once

#include <string>
#include <vector>

#include "syclop/algo/calibration/calibrator.hpp"
#include "syclop/algo/core/image.hpp"
#include "syclop/algo/core/result.hpp"

namespace syclop::cli {

// One calibrated image as the report shows it.
struct ReportImage {
  std::string name;  // the file, for the titles
  const Image* image = nullptr;
  const PatternDetection* detection = nullptr;
  const ImageCalibration* calibration = nullptr;  // of the joint solve
};

// `stem`.png and `stem`.svg: the overlay on the grey image, enlarged twice: identified radial lines
// (green; others orange), the kept conic of every arc (blue), the mark (magenta), each calibration
// point (cyan) with its residual vector magnified `gain` times (yellow; red for an outlier).
Status writeOverlay(const std::string& stem, const ReportImage& r, double gain);

// Two charts over all images, one colour per image, each as PNG and SVG in `dir`: residuals.*,
// the residual vectors (du, dv) as a scatter with the RMS circle, and residual-norm.*, the
// residual norm against the distance from the image centre.
Status writeResidualPlots(const std::string& dir, const std::vector<ReportImage>& images,
                          double rmsPx);

}  // namespace syclop::cli

// The table of one instruction set's Hausdorff kernels, behind HausdorffKernel (internal).
#pragma once

#include <cstdint>
#include <span>

#include "syclop/algo/matching/hausdorff.hpp"

namespace syclop::detail {

struct HausdorffOps {
  HausdorffIsa isa;
  // k is kRankAll or >= 1; sizes are checked by the caller.
  std::int32_t (*partialDirectedSq)(const PointSet16& a, const PointSet16& b, int k,
                                    std::int32_t boundSq);
  ScanResult (*scan)(std::span<const BaseEntry16> base, const PointSet16& image,
                     const ScanParams& params);
};

// Each returns nullptr when its instruction set is not compiled for this architecture or the
// CPU lacks it; the scalar one never does.
const HausdorffOps* hausdorffOpsScalar();
const HausdorffOps* hausdorffOpsSse41();
const HausdorffOps* hausdorffOpsAvx2();
const HausdorffOps* hausdorffOpsNeon();

}  // namespace syclop::detail

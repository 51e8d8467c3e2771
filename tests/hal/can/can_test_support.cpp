// Field map, per-kind dispatch and the reference CRC for the CAN tests.
#include "can_test_support.hpp"

#include <algorithm>

namespace syclop::test {

using can::MessageKind;
using can::PoseGroup;

namespace {

const Field kFields[] = {
    {MessageKind::kStatus, "Valid", Expect::kFlag,
     [](const PoseGroup& g) { return g.status.valid ? 1.0 : 0.0; },
     [](PoseGroup& g, double v) { g.status.valid = v != 0; }},
    {MessageKind::kStatus, "Reason", Expect::kCount,
     [](const PoseGroup& g) { return static_cast<double>(g.status.reason); },
     [](PoseGroup& g, double v) {
       // Through the underlying type: a double beyond it would not convert.
       g.status.reason = static_cast<can::Reason>(static_cast<std::uint8_t>(std::min(v, 255.0)));
     }},
    {MessageKind::kStatus, "FrameSeq", Expect::kModulo,
     [](const PoseGroup& g) { return static_cast<double>(g.status.frameSeq); },
     [](PoseGroup& g, double v) { g.status.frameSeq = static_cast<std::uint32_t>(v); }},
    {MessageKind::kStatus, "Latency", Expect::kMagnitude,
     [](const PoseGroup& g) { return g.status.latencyMs; },
     [](PoseGroup& g, double v) { g.status.latencyMs = v; }},
    {MessageKind::kStatus, "Source", Expect::kCount,
     [](const PoseGroup& g) { return static_cast<double>(g.status.source); },
     [](PoseGroup& g, double v) {
       g.status.source = static_cast<can::Source>(static_cast<std::uint8_t>(std::min(v, 255.0)));
     }},
    {MessageKind::kPoseXy, "X", Expect::kClamp, [](const PoseGroup& g) { return g.xy.xMm; },
     [](PoseGroup& g, double v) { g.xy.xMm = v; }},
    {MessageKind::kPoseXy, "Y", Expect::kClamp, [](const PoseGroup& g) { return g.xy.yMm; },
     [](PoseGroup& g, double v) { g.xy.yMm = v; }},
    {MessageKind::kPoseZRz, "Z", Expect::kClamp, [](const PoseGroup& g) { return g.zRz.zMm; },
     [](PoseGroup& g, double v) { g.zRz.zMm = v; }},
    {MessageKind::kPoseZRz, "Rz", Expect::kWrap, [](const PoseGroup& g) { return g.zRz.rzDeg; },
     [](PoseGroup& g, double v) { g.zRz.rzDeg = v; }},
    {MessageKind::kPoseTilt, "Rx", Expect::kWrap, [](const PoseGroup& g) { return g.tilt.rxDeg; },
     [](PoseGroup& g, double v) { g.tilt.rxDeg = v; }},
    {MessageKind::kPoseTilt, "Ry", Expect::kWrap, [](const PoseGroup& g) { return g.tilt.ryDeg; },
     [](PoseGroup& g, double v) { g.tilt.ryDeg = v; }},
    {MessageKind::kSigmaPos, "SigmaX", Expect::kMagnitude,
     [](const PoseGroup& g) { return g.sigmaPos.xMm; },
     [](PoseGroup& g, double v) { g.sigmaPos.xMm = v; }},
    {MessageKind::kSigmaPos, "SigmaY", Expect::kMagnitude,
     [](const PoseGroup& g) { return g.sigmaPos.yMm; },
     [](PoseGroup& g, double v) { g.sigmaPos.yMm = v; }},
    {MessageKind::kSigmaPos, "SigmaZ", Expect::kMagnitude,
     [](const PoseGroup& g) { return g.sigmaPos.zMm; },
     [](PoseGroup& g, double v) { g.sigmaPos.zMm = v; }},
    {MessageKind::kSigmaRot, "SigmaRx", Expect::kMagnitude,
     [](const PoseGroup& g) { return g.sigmaRot.rxDeg; },
     [](PoseGroup& g, double v) { g.sigmaRot.rxDeg = v; }},
    {MessageKind::kSigmaRot, "SigmaRy", Expect::kMagnitude,
     [](const PoseGroup& g) { return g.sigmaRot.ryDeg; },
     [](PoseGroup& g, double v) { g.sigmaRot.ryDeg = v; }},
    {MessageKind::kSigmaRot, "SigmaRz", Expect::kMagnitude,
     [](const PoseGroup& g) { return g.sigmaRot.rzDeg; },
     [](PoseGroup& g, double v) { g.sigmaRot.rzDeg = v; }},
    {MessageKind::kQuality, "ReprojRms", Expect::kMagnitude,
     [](const PoseGroup& g) { return g.quality.reprojRmsPx; },
     [](PoseGroup& g, double v) { g.quality.reprojRmsPx = v; }},
    {MessageKind::kQuality, "Inliers", Expect::kCount,
     [](const PoseGroup& g) { return static_cast<double>(g.quality.inliers); },
     [](PoseGroup& g, double v) { g.quality.inliers = static_cast<std::uint32_t>(v); }},
    {MessageKind::kQuality, "DroppedFrames", Expect::kCount,
     [](const PoseGroup& g) { return static_cast<double>(g.quality.droppedFrames); },
     [](PoseGroup& g, double v) { g.quality.droppedFrames = static_cast<std::uint32_t>(v); }},
};

}  // namespace

std::span<const Field> fields() {
  return kFields;
}

CanFrame encodeKind(MessageKind kind, const PoseGroup& g, can::E2eHeader h, std::uint32_t baseId) {
  switch (kind) {
    case MessageKind::kStatus:
      return can::encode(g.status, h, baseId);
    case MessageKind::kPoseXy:
      return can::encode(g.xy, h, baseId);
    case MessageKind::kPoseZRz:
      return can::encode(g.zRz, h, baseId);
    case MessageKind::kPoseTilt:
      return can::encode(g.tilt, h, baseId);
    case MessageKind::kSigmaPos:
      return can::encode(g.sigmaPos, h, baseId);
    case MessageKind::kSigmaRot:
      return can::encode(g.sigmaRot, h, baseId);
    case MessageKind::kQuality:
      return can::encode(g.quality, h, baseId);
  }
  return {};
}

void decodeKind(MessageKind kind, const CanFrame& f, PoseGroup& g) {
  can::decodeInto(kind, f, g);
}

std::uint8_t referenceCrc8(std::span<const std::uint8_t> bytes) {
  // Register preset to 0xFF; each message bit enters at the top; the result is inverted.
  unsigned reg = 0xFF;
  for (std::uint8_t b : bytes) {
    for (int i = 7; i >= 0; --i) {
      const unsigned in = (b >> i) & 1u;
      const unsigned top = (reg >> 7) & 1u;
      reg = (reg << 1) & 0xFFu;
      if (top ^ in) reg ^= 0x1Du;
    }
  }
  return static_cast<std::uint8_t>(reg ^ 0xFFu);
}

}  // namespace syclop::test

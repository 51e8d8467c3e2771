// The outputs syclopd was configured with ([can], [output.udp]) as the one output the loop sees:
// every report goes to each of them, in the order they were added.
#pragma once

#include <cstddef>
#include <vector>

#include "syclop/hal/pose_output.hpp"

namespace syclop {

class PoseOutputs final : public PoseOutput {
 public:
  // Start-up only (the list allocates); `output` outlives this.
  void add(PoseOutput& output) { outputs_.push_back(&output); }
  std::size_t size() const { return outputs_.size(); }

  void publish(const PoseReport& report) override;
  void poll(MonoNs now) override;
  // Each output's state, "; " between them.
  void formatState(char* out, std::size_t size) const override;
  void report(Log& log) const override;
  // The first output's that failed for good: one dead output ends the loop, since the daemon
  // would otherwise run on without what it was configured to deliver.
  const char* fatalError() const override;

 private:
  std::vector<PoseOutput*> outputs_;
};

}  // namespace syclop

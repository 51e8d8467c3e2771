// The fan-out of reports to the configured outputs.
#include "pose_outputs.hpp"

#include <cstring>

namespace syclop {

void PoseOutputs::publish(const PoseReport& report) {
  for (PoseOutput* output : outputs_) output->publish(report);
}

void PoseOutputs::poll(MonoNs now) {
  for (PoseOutput* output : outputs_) output->poll(now);
}

void PoseOutputs::formatState(char* out, std::size_t size) const {
  if (size == 0) return;
  out[0] = '\0';
  std::size_t used = 0;
  for (std::size_t i = 0; i < outputs_.size(); ++i) {
    if (i > 0) {
      if (used + 3 >= size) return;  // no room for "; " and a character: end at an output
      out[used++] = ';';
      out[used++] = ' ';
      out[used] = '\0';
    }
    outputs_[i]->formatState(out + used, size - used);
    used += std::strlen(out + used);
  }
}

void PoseOutputs::report(Log& log) const {
  for (const PoseOutput* output : outputs_) output->report(log);
}

const char* PoseOutputs::fatalError() const {
  for (const PoseOutput* output : outputs_) {
    const char* error = output->fatalError();
    if (error[0] != '\0') return error;
  }
  return "";
}

}  // namespace syclop

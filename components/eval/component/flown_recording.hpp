#pragma once
// Reads what the path that flies recorded (an MCAP of bringup/eval_pipeline.yaml's recorder) into the
// evaluation's inputs: the estimates of every configuration (named by each BaselineEstimate's `mode`),
// their covariances and health, the depth maps the depth component published (loaded on demand, one
// chunk at a time), and counts of depth summaries, vision measurements and diagnostics.
#include <map>
#include <string>
#include <vector>

#include "flexstereo/eval/evaluate.hpp"

namespace flexstereo::eval {

struct FlownRecording {
  std::map<std::string, std::vector<StampedPose>> estimates;  // per configuration, strictly increasing
  FlownRecord record;
  size_t dropped_out_of_order = 0;  // estimates not after their predecessor (left out, counted)
};

/// Throws std::runtime_error naming the file and what is wrong (no estimates, a mode on two topics, a
/// payload that does not decode, ...). A recording cut short is read to its last complete chunk.
FlownRecording read_flown_recording(const std::string& mcap_path, const EvalOptions& options);

}  // namespace flexstereo::eval

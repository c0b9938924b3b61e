#pragma once
// Offline runner for evaluation: feeds recorded streams to a RelativeEkf as they would arrive live.
#include <vector>

#include "flexstereo/common/baseline_prior.hpp"
#include "flexstereo/common/measurements.hpp"
#include "flexstereo/filter/relative_ekf.hpp"

namespace flexstereo::filter {

/// Runs the filter in `mode` (overrides options.mode). IMU samples (both rigs, any order) and
/// measurements are fed merged by stamp, a measurement right after the IMU samples up to its stamp
/// (zero vision latency). Returns every estimate produced, in time order: IMU rate in the IMU modes,
/// one per measurement in visual_prior, one per input stamp in fixed. Diagnostics go to *diag if given.
std::vector<Estimate> run_filter_on(const BaselinePrior& prior, const std::vector<ImuSample>& imu,
                                    const std::vector<RelativePoseMeasurement>& measurements, Mode mode,
                                    const RelativeEkfOptions& options, Diagnostics* diag = nullptr);

}  // namespace flexstereo::filter

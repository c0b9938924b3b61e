#include "flexstereo/filter/run.hpp"

#include <algorithm>

namespace flexstereo::filter {

std::vector<Estimate> run_filter_on(const BaselinePrior& prior, const std::vector<ImuSample>& imu_in,
                                    const std::vector<RelativePoseMeasurement>& meas_in, Mode mode,
                                    const RelativeEkfOptions& options, Diagnostics* diag) {
  RelativeEkfOptions opt = options;
  opt.mode = mode;
  RelativeEkf ekf(prior, opt);
  std::vector<Estimate> out;
  out.reserve(imu_in.size() + meas_in.size());
  ekf.set_output([&out](const Estimate& e) { out.push_back(e); });
  std::vector<ImuSample> imu = imu_in;
  std::stable_sort(imu.begin(), imu.end(), [](const ImuSample& a, const ImuSample& b) { return a.t_ns < b.t_ns; });
  std::vector<RelativePoseMeasurement> meas = meas_in;
  std::stable_sort(meas.begin(), meas.end(),
                   [](const RelativePoseMeasurement& a, const RelativePoseMeasurement& b) { return a.t_ns < b.t_ns; });
  size_t j = 0;
  for (const ImuSample& s : imu) {
    while (j < meas.size() && meas[j].t_ns < s.t_ns) ekf.add_measurement(meas[j++]);
    ekf.add_imu(s);
  }
  ekf.flush();
  while (j < meas.size()) ekf.add_measurement(meas[j++]);
  if (diag) *diag = ekf.diagnostics();
  return out;
}

}  // namespace flexstereo::filter

#pragma once
// Summary statistics of samples, shared by the evaluation, the monitor and the benchmarks. Non-finite
// entries are skipped; an empty (or all non-finite) input gives NaN.
#include <vector>

namespace flexstereo {

double mean(const std::vector<double>& v);
double median(std::vector<double> v);
/// Linear interpolation between order statistics at q in [0, 1] (q = 0.5 is the median).
double percentile(std::vector<double> v, double q);

}  // namespace flexstereo

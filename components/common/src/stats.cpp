#include "flexstereo/common/stats.hpp"

#include <algorithm>
#include <cmath>

namespace flexstereo {
namespace {
std::vector<double> finite_only(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  return v;
}
}  // namespace

double mean(const std::vector<double>& v_in) {
  const std::vector<double> v = finite_only(v_in);
  if (v.empty()) return NAN;
  double s = 0;
  for (double x : v) s += x;
  return s / double(v.size());
}

double percentile(std::vector<double> v, double q) {
  v = finite_only(std::move(v));
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const double pos = std::clamp(q, 0.0, 1.0) * double(v.size() - 1);
  const size_t i = size_t(pos);
  const double f = pos - double(i);
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

double median(std::vector<double> v) { return percentile(std::move(v), 0.5); }

}  // namespace flexstereo

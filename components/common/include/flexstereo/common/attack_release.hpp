#pragma once
// The average behind the wing prior's covariance matching (the filter's prior update and the vision
// stage's gate): it follows a rising input over `attack_s` and a falling one over `release_s`, so a gust
// widens the prior within a fraction of a second and the calm after it narrows it again slowly.
#include <algorithm>

namespace flexstereo {

/// One step of the average `avg` towards `x` after `dt_s` seconds (time constants > 0).
inline void attack_release_step(double& avg, double x, double dt_s, double attack_s, double release_s) {
  const double a = std::clamp(dt_s / (x > avg ? attack_s : release_s), 0.0, 1.0);
  avg += a * (x - avg);
}

}  // namespace flexstereo

#pragma once
// Shared by the vision tests and benchmark: seeded options and error metrics.
#include <cmath>

#include "flexstereo/vision/vision.hpp"

namespace flexstereo::vision::test {

inline VisionOptions seeded_options(SolverType solver = SolverType::kOpenGv) {
  VisionOptions o;
  o.seed = 42;
  o.solver = solver;
  return o;
}

inline double rotation_error_rad(const Quat& a, const Quat& b) { return log_so3(a.conjugate() * b).norm(); }
inline double rad2deg(double r) { return r * 180.0 / M_PI; }

}  // namespace flexstereo::vision::test

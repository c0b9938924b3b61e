#pragma once
// The paper's published numbers that the reports stand beside (Table "est", the box plot's medians, the
// depth section). One place for report.md and summary.md.
#include <cmath>
#include <string>

namespace flexstereo::eval::paper {

struct PoseRmse {
  const char* config;
  double rot_deg[3], pos_mm[3];
};
inline constexpr PoseRmse kRmse[] = {{"fixed", {1.96, 0.0071, 0.0102}, {0.269, 3.06, 51.2}},
                                     {"imu_prior", {0.083, 0.0070, 0.0095}, {0.375, 2.83, 14.7}}};
inline constexpr const PoseRmse& kImuPrior = kRmse[1];  // its table has no per-axis full row

struct Depth {
  double dz_mean_m, dz_median_m, incomplete_mean, incomplete_median;
};
inline constexpr Depth kDepthFull{2.18, 1.48, 0.115, 0.073}, kDepthFixed{16.07, 8.51, 0.738, 0.843};
inline constexpr double kSceneDepthM = 122.0;

inline double nrmse_median(const std::string& c) {
  if (c == "full") return 0.124;
  if (c == "imu_prior") return 0.128;
  if (c == "visual_prior") return 0.578;
  if (c == "fixed") return 0.667;
  return NAN;
}

}  // namespace flexstereo::eval::paper

#pragma once
// Small helpers shared by the RelativeEkf translation units (not installed).
#include <cmath>
#include <cstdint>

#include "flexstereo/filter/relative_ekf.hpp"

namespace flexstereo::filter::detail {

constexpr double kNsPerS = 1e9;
inline int64_t to_ns(double s) { return static_cast<int64_t>(std::llround(s * kNsPerS)); }
inline int rig_index(RigId r) { return r == RigId::kRig1 ? 0 : 1; }
inline int omega_offset(int rig) { return rig == 0 ? kOmega1 : kOmega2; }
inline int accel_offset(int rig) { return rig == 0 ? kAcc1 : kAcc2; }
/// Modes driven by the IMUs, and modes that apply the wing prior.
inline bool prior_mode(Mode m) { return m == Mode::kImuPrior || m == Mode::kFull; }

}  // namespace flexstereo::filter::detail

#pragma once
// Where a component gets the wing prior and the rig calibration from: YAML files named by its
// parameters `prior` / `sensor`, or, when those are absent, the network: the latched `prior` topic
// (BaselinePrior with the camera-IMU extrinsics) and the CameraInfos inside each stereo pair. When
// both come from files, ready() holds right after construction; otherwise `on_ready` is called (on the
// component's executor) once everything is known, and again whenever a new prior arrives.
#include <functional>
#include <memory>
#include <optional>

#include "flexstereo/common/baseline_prior.hpp"
#include "flexstereo/common/camera.hpp"
#include "flexstereo/core/component.hpp"
#include "flexstereo/core/diagnostics.hpp"
#include "flexstereo/core/messages.hpp"

namespace flexstereo::core {

class RigSource {
 public:
  using ReadyFn = std::function<void(const BaselinePrior&, const StereoRig&)>;
  /// needs_cameras=false: only the prior and the camera-IMU extrinsics are needed (the filter).
  RigSource(Context& ctx, ReadyFn on_ready, bool needs_cameras = true);
  /// Feed the camera infos of a received pair (used only when no `sensor` file was given).
  void observe_pair(const msg::StereoImagePair& pair);
  /// observe_pair() that reports a bad CameraInfo to `diag` and returns false instead of throwing.
  bool accept_pair(const msg::StereoImagePair& pair, Diagnostics& diag);
  bool ready() const { return prior_.has_value() && rig_.has_value(); }
  const BaselinePrior& prior() const { return *prior_; }
  const StereoRig& rig() const { return *rig_; }

 private:
  void maybe_ready();
  void adopt_geometry(StereoRig& rig) const;  // the prior message's extrinsics, nominal pose and imus
  Context& ctx_;
  ReadyFn on_ready_;
  std::optional<BaselinePrior> prior_;
  std::optional<StereoRig> rig_;
  std::optional<StereoRig> geometry_;  // from the prior message: extrinsics, nominal pose, imus (no intrinsics)
  bool rig_from_file_ = false;
  bool needs_cameras_ = true;
  std::unique_ptr<Subscription<msg::BaselinePrior>> prior_sub_;
};

}  // namespace flexstereo::core

#include "flexstereo/core/rig_source.hpp"

#include "flexstereo/core/convert.hpp"

namespace flexstereo::core {

RigSource::RigSource(Context& ctx, ReadyFn on_ready, bool needs_cameras) : ctx_(ctx), on_ready_(std::move(on_ready)) {
  needs_cameras_ = needs_cameras;
  const ConfigNode& p = ctx.params();
  if (p.has("sensor")) {
    rig_ = StereoRig::load(p.resolve_path(p.require<std::string>("sensor")));
    rig_from_file_ = true;
  }
  if (p.has("prior")) {
    prior_ = BaselinePrior::load(p.resolve_path(p.require<std::string>("prior")));
    // The extrinsics travel with the prior message; with a prior file they must come from a file too.
    if (!rig_) throw p.error("prior", "a prior file needs a `sensor` file too (camera-IMU extrinsics)");
  } else {
    prior_sub_ = ctx.create_subscription<msg::BaselinePrior>(
        "prior", "latched", [this](const msg::BaselinePrior& m, const MessageInfo&) {
          try {
            prior_ = from_prior_msg(m);
            Pose e1, e2;
            extrinsics_from_prior_msg(m, e1, e2);
            extrinsics_ = std::make_pair(e1, e2);
            if (rig_ && !rig_from_file_) {
              rig_->T_i1_c1 = e1;
              rig_->T_i2_c2 = e2;
            }
            if (!rig_ && !needs_cameras_) {
              StereoRig rig;  // intrinsics unused by this component
              rig.T_i1_c1 = e1;
              rig.T_i2_c2 = e2;
              rig.T_i1_i2_nominal = prior_->T_mu;
              rig_ = rig;
            }
            ctx_.log().info("prior received ({} samples)", prior_->num_samples);
            maybe_ready();
          } catch (const std::exception& e) {
            ctx_.log().error("rejected prior message: {}", e.what());
          }
        });
    ctx.log().info("waiting for the latched prior on {}", prior_sub_->ros_topic());
  }
}

void RigSource::observe_pair(const msg::StereoImagePair& pair) {
  if (rig_ || !extrinsics_) return;
  StereoRig rig;
  rig.cam1 = from_camera_info_msg(pair.left_info());
  rig.cam2 = from_camera_info_msg(pair.right_info());
  rig.T_i1_c1 = extrinsics_->first;
  rig.T_i2_c2 = extrinsics_->second;
  rig.T_i1_i2_nominal = prior_->T_mu;
  rig_ = rig;
  ctx_.log().info("rig calibration taken from the pair's camera infos and the prior's extrinsics");
  maybe_ready();
}

bool RigSource::accept_pair(const msg::StereoImagePair& pair, Diagnostics& diag) {
  try {
    observe_pair(pair);
    return true;
  } catch (const std::exception& e) {
    diag.set(DiagLevel::kError, std::string("bad camera_info: ") + e.what());
    return false;
  }
}

void RigSource::maybe_ready() {
  if (ready()) on_ready_(*prior_, *rig_);
}

}  // namespace flexstereo::core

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
    // The extrinsics travel with the prior message; with a prior file they must come from a file too.
    if (!rig_) throw p.error("prior", "a prior file needs a `sensor` file too (camera-IMU extrinsics)");
    prior_ = BaselinePrior::load_for_rig(p.resolve_path(p.require<std::string>("prior")), *rig_);
  } else {
    prior_sub_ = ctx.create_subscription<msg::BaselinePrior>(
        "prior", "latched", [this](const msg::BaselinePrior& m, const MessageInfo&) {
          try {
            const BaselinePrior prior = from_prior_msg(m);
            const StereoRig geometry = rig_from_prior_msg(m);
            if (rig_from_file_ && geometry.imus != rig_->imus) {
              throw std::invalid_argument("the prior's rig has " + std::to_string(static_cast<int>(geometry.imus)) +
                                          " IMUs, the sensor file's " + std::to_string(static_cast<int>(rig_->imus)));
            }
            prior_ = prior;
            geometry_ = geometry;
            if (rig_ && !rig_from_file_) adopt_geometry(*rig_);
            if (!rig_ && !needs_cameras_) {
              StereoRig rig;  // intrinsics unused by this component
              adopt_geometry(rig);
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
  if (rig_ || !geometry_) return;
  StereoRig rig;
  rig.cam1 = from_camera_info_msg(pair.left_info());
  rig.cam2 = from_camera_info_msg(pair.right_info());
  adopt_geometry(rig);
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

void RigSource::adopt_geometry(StereoRig& rig) const {
  rig.T_i1_c1 = geometry_->T_i1_c1;
  rig.T_i2_c2 = geometry_->T_i2_c2;
  rig.T_i1_i2_nominal = geometry_->T_i1_i2_nominal;
  rig.imus = geometry_->imus;
}

void RigSource::maybe_ready() {
  if (ready()) on_ready_(*prior_, *rig_);
}

}  // namespace flexstereo::core

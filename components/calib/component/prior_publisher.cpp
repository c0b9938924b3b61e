// prior_publisher: publishes the wing model (a `flexstereo calib` YAML) and the rig extrinsics as the
// latched flexstereo_msgs/BaselinePrior on `prior`, so components started later still get it.
// Parameters: prior (YAML), and the rig from `sensor` (sensor.yaml) or `dataset` (a dataset folder,
// flexstereo or EuRoC layout, whose calibration is read as the player reads it). A T_c1_c2 model is
// published in rig frames. It also publishes the rig's fixed TF edges on /tf_static (latched, like
// ROS 2's static_transform_publisher): base_link -> i1 when sensor.yaml has T_b_i1, i1 -> c1 and
// i2 -> c2 optical frames; parameter `publish_tf_static` (default true) switches that off.
#include "flexstereo/core/component.hpp"
#include "flexstereo/calib/components.hpp"
#include "flexstereo/core/convert.hpp"
#include "flexstereo/dataset/dataset.hpp"

namespace flexstereo::calib {
namespace {

class PriorPublisher : public core::Component {
 public:
  explicit PriorPublisher(core::Context& ctx) : Component(ctx) {
    const ConfigNode& p = ctx.params();
    if (p.has("sensor") == p.has("dataset")) throw p.error("sensor", "give exactly one of `sensor` and `dataset`");
    const StereoRig rig = p.has("sensor") ? StereoRig::load(p.resolve_path(p.require<std::string>("sensor")))
                                          : dataset::Dataset::open(p.resolve_path(p.require<std::string>("dataset"))).rig();
    const std::string prior_path = p.resolve_path(p.require<std::string>("prior"));
    const BaselinePrior stored = BaselinePrior::load(prior_path);
    stored.validate_baseline(prior_path, rig.imus);
    const BaselinePrior prior = stored.in_rig_frames(rig);
    const int64_t now = ctx.ros_now_ns();
    pub_ = ctx.create_publisher<msg::BaselinePrior>("prior", "latched");
    pub_->publish(core::to_prior_msg(prior, rig, now, ctx.frames()));
    if (p.get<bool>("publish_tf_static", true)) {
      tf_static_ = ctx.create_publisher<msg::TFMessage>("/tf_static", "latched");
      tf_static_->publish(core::static_transforms(rig, ctx.frames(), now));
    }
    ctx.log().info("prior of {} published on {} for a rig of {} IMUs (sigma roll {:.3f} deg, z {:.1f} mm)",
                   to_string(stored.frames), pub_->ros_topic(), static_cast<int>(rig.imus),
                   stored.sigma(0) * 180.0 / M_PI, stored.sigma(5) * 1e3);
  }

 private:
  std::unique_ptr<core::Publisher<msg::BaselinePrior>> pub_;
  std::unique_ptr<core::Publisher<msg::TFMessage>> tf_static_;
};

}  // namespace

void register_calib_components() {
  core::register_component<PriorPublisher>("prior_publisher", "publishes the wing prior (latched) from a calib YAML");
}

}  // namespace flexstereo::calib

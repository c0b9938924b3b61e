// prior_publisher: publishes the wing model (a `flexstereo calib` YAML) and the rig extrinsics as the
// latched flexstereo_msgs/BaselinePrior on `prior`, so components started later still get it.
#include "flexstereo/core/component.hpp"
#include "flexstereo/core/convert.hpp"

namespace flexstereo::calib {
namespace {

class PriorPublisher : public core::Component {
 public:
  explicit PriorPublisher(core::Context& ctx) : Component(ctx) {
    const ConfigNode& p = ctx.params();
    const BaselinePrior prior = BaselinePrior::load(p.resolve_path(p.require<std::string>("prior")));
    const StereoRig rig = StereoRig::load(p.resolve_path(p.require<std::string>("sensor")));
    pub_ = ctx.create_publisher<msg::BaselinePrior>("prior", "latched");
    pub_->publish(core::to_prior_msg(prior, rig, core::Context::now_ns()));
    ctx.log().info("prior published on {} (sigma roll {:.3f} deg, z {:.1f} mm)", pub_->ros_topic(),
                   prior.sigma(0) * 180.0 / M_PI, prior.sigma(5) * 1e3);
  }

 private:
  std::unique_ptr<core::Publisher<msg::BaselinePrior>> pub_;
};

}  // namespace

void register_calib_components() {
  core::register_component<PriorPublisher>("prior_publisher", "publishes the wing prior (latched) from a calib YAML");
}

}  // namespace flexstereo::calib

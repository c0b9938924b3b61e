// prior_publisher: publishes the wing model (a `flexstereo calib` YAML) and the rig extrinsics as the
// latched flexstereo_msgs/BaselinePrior on `prior`, so components started later still get it.
// Parameters: prior (YAML), and the rig from `sensor` (sensor.yaml) or `dataset` (a dataset folder,
// flexstereo or EuRoC layout, whose calibration is read as the player reads it). A T_c1_c2 model is
// published in rig frames. It also publishes the rig's fixed TF edges on /tf_static (latched, like
// ROS 2's static_transform_publisher): base_link -> i1 when sensor.yaml has T_b_i1, i1 -> c1 and
// i2 -> c2 optical frames; parameter `publish_tf_static` (default true) switches that off.
// Service ~/reload_prior (std_srvs/Trigger): reads the files again, validates them as at start and
// republishes the prior and /tf_static; a file that does not load or validate, or a rig whose number
// of IMUs changed (the filter's mode depends on it: restart instead), is refused with the reason and
// the published prior stays. The filter restarts from a new prior, vision_pose re-matches the day to it.
#include "flexstereo/core/component.hpp"
#include "flexstereo/calib/components.hpp"
#include "flexstereo/core/convert.hpp"
#include "flexstereo/core/services.hpp"
#include "flexstereo/dataset/dataset.hpp"

namespace flexstereo::calib {
namespace {

class PriorPublisher : public core::Component {
 public:
  explicit PriorPublisher(core::Context& ctx) : Component(ctx) {
    const ConfigNode& p = ctx.params();
    if (p.has("sensor") == p.has("dataset")) throw p.error("sensor", "give exactly one of `sensor` and `dataset`");
    prior_path_ = p.resolve_path(p.require<std::string>("prior"));
    Loaded l = load();
    pub_ = ctx.create_publisher<msg::BaselinePrior>("prior", "latched");
    if (p.get<bool>("publish_tf_static", true)) tf_static_ = ctx.create_publisher<msg::TFMessage>("/tf_static", "latched");
    publish(l);
    ctx.log().info("prior of {} published on {} for a rig of {} IMUs ({})", to_string(l.stored.frames),
                   pub_->ros_topic(), static_cast<int>(l.rig.imus), describe(l));
    rig_imus_ = l.rig.imus;
    reload_srv_ = ctx.create_service<srv::Trigger>(
        "~/reload_prior",
        [this](const std_srvs::srv::dds_::Trigger_Request_&, std_srvs::srv::dds_::Trigger_Response_& res) { reload(res); });
  }

 private:
  struct Loaded {
    StereoRig rig;
    BaselinePrior stored;  // as in the file (for the log)
    BaselinePrior prior;   // in rig frames, as published
  };

  /// Reads and validates the files; throws (naming file and key) on anything wrong.
  Loaded load() const {
    const ConfigNode& p = ctx_.params();
    Loaded l;
    l.rig = p.has("sensor") ? StereoRig::load(p.resolve_path(p.require<std::string>("sensor")))
                            : dataset::Dataset::open(p.resolve_path(p.require<std::string>("dataset"))).rig();
    l.stored = BaselinePrior::load(prior_path_);
    l.stored.validate_baseline(prior_path_, l.rig.imus);
    l.prior = l.stored.in_rig_frames(l.rig);
    return l;
  }

  static std::string describe(const Loaded& l) {
    char buf[96];
    std::snprintf(buf, sizeof(buf), "sigma roll %.3f deg, z %.1f mm", l.stored.sigma(0) * 180.0 / M_PI,
                  l.stored.sigma(5) * 1e3);
    return buf;
  }

  void publish(const Loaded& l) {
    const int64_t now = ctx_.ros_now_ns();
    pub_->publish(core::to_prior_msg(l.prior, l.rig, now, ctx_.frames()));
    if (tf_static_) tf_static_->publish(core::static_transforms(l.rig, ctx_.frames(), now));
  }

  void reload(std_srvs::srv::dds_::Trigger_Response_& res) {
    Loaded l;
    try {
      l = load();
      if (l.rig.imus != rig_imus_) {
        throw std::invalid_argument("the rig now has " + std::to_string(static_cast<int>(l.rig.imus)) + " IMUs, " +
                                    std::to_string(static_cast<int>(rig_imus_)) +
                                    " when started (the filter's mode depends on it): restart the pipeline instead");
      }
    } catch (const std::exception& e) {
      ctx_.log().error("reload_prior refused, the published prior stays: {}", e.what());
      res.success(false);
      res.message(std::string("refused, the published prior stays: ") + e.what());
      return;
    }
    publish(l);
    ctx_.log().info("prior reloaded from {} and republished on {} ({})", prior_path_, pub_->ros_topic(), describe(l));
    res.success(true);
    res.message("prior reloaded from " + prior_path_ + " (" + describe(l) + ") and republished on " + pub_->ros_topic());
  }

  std::string prior_path_;
  RigImus rig_imus_ = RigImus::kTwo;
  std::unique_ptr<core::Publisher<msg::BaselinePrior>> pub_;
  std::unique_ptr<core::Publisher<msg::TFMessage>> tf_static_;
  std::unique_ptr<core::ServiceServer<srv::Trigger>> reload_srv_;
};

}  // namespace

void register_calib_components() {
  core::register_component<PriorPublisher>("prior_publisher", "publishes the wing prior (latched) from a calib YAML");
}

}  // namespace flexstereo::calib

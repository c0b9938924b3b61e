// vision_pose: per stereo pair, the vision relative pose fused with and gated by the wing prior
// (flexstereo::vision), published as flexstereo_msgs/VisualRelativePose for the filter.
//   in:  stereo/pair [image_pair], prior [latched] (unless `prior`+`sensor` files are given)
//   out: vision/relative_pose [state], /diagnostics
//   live parameters (core/parameters.hpp), read per pair: gate.k, gate.direction_nis,
//        quality.min_matches, quality.min_inliers, quality.min_inlier_ratio, ransac.threshold_rad,
//        ransac.max_iterations, max_stamp_skew_s; checked as the start-up options are
#include <opencv2/imgproc.hpp>

#include "flexstereo/core/convert.hpp"
#include "flexstereo/vision/components.hpp"
#include "flexstereo/core/diagnostics.hpp"
#include "flexstereo/core/parameters.hpp"
#include "flexstereo/core/rig_source.hpp"
#include "flexstereo/vision/vision.hpp"

namespace flexstereo::vision {
namespace {

/// Library options from an inline `vision:` map or a `vision_file:` YAML (exclusive).
VisionOptions load_options(const ConfigNode& p) {
  if (p.has("vision_file")) return VisionOptions::load(p.resolve_path(p.require<std::string>("vision_file")));
  return VisionOptions::from_config(p.child("vision"));
}

class VisionPoseComponent : public core::Component {
 public:
  explicit VisionPoseComponent(core::Context& ctx) : Component(ctx), options_(load_options(ctx.params())), diag_(ctx) {
    max_stamp_skew_s_ = ctx.params().get_in_range("max_stamp_skew_s", max_stamp_skew_s_, 0.0, 1.0);
    rig_source_ =
        std::make_unique<core::RigSource>(ctx, [this](const BaselinePrior& p, const StereoRig& r) { init(p, r); });
    if (rig_source_->ready()) init(rig_source_->prior(), rig_source_->rig());
    pub_ = ctx.create_publisher<msg::VisualRelativePose>("vision/relative_pose", "state");
    sub_ = ctx.create_subscription<msg::StereoImagePair>(
        "stereo/pair", "image_pair", [this](const msg::StereoImagePair& m, const core::MessageInfo&) { on_pair(m); });
    declare_live_parameters();
  }

 private:
  static bool same_model(const BaselinePrior& a, const BaselinePrior& b) {
    return a.T_mu.p == b.T_mu.p && a.T_mu.q.coeffs() == b.T_mu.q.coeffs() && a.sigma == b.sigma &&
           a.correlation == b.correlation;
  }

  void init(const BaselinePrior& prior, const StereoRig& rig) {
    if (vp_ && same_model(vp_->prior(), prior)) return;  // re-delivered: keep the day matched so far
    if (vp_) {
      vp_->set_prior(prior);
    } else {
      vp_ = std::make_unique<VisionRelativePose>(options_, rig, prior);
    }
    ctx_.log().info("vision relative pose ready");
  }

  /// Applies `change` to a copy of the options, checks it (VisionOptions::validate, and that only per-pair
  /// options changed) and keeps it; "" or why it was refused.
  std::string change_options(const std::function<void(VisionOptions&)>& change) {
    VisionOptions next = options_;
    change(next);
    if (vp_) vp_->set_options(next);  // throws ConfigError naming the conflict: nothing changed
    else next.validate("vision parameters");
    options_ = next;
    return "";
  }

  void declare_live_parameters() {
    params_ = std::make_unique<core::ParameterServer>(ctx_);
    params_->declare_double("gate.k", options_.gate_k, "k-sigma gate of the solution against the prior",
                            {0.1, 100.0, 0.0}, [this](double v) { return change_options([v](VisionOptions& o) { o.gate_k = v; }); });
    params_->declare_double("gate.direction_nis", options_.gate_direction_nis,
                            "per-block gate of the translation direction (3-dof NIS)", {0.01, 1e6, 0.0},
                            [this](double v) { return change_options([v](VisionOptions& o) { o.gate_direction_nis = v; }); });
    params_->declare_int("quality.min_matches", options_.min_matches, "matches needed (>= min_inliers)", {5, 100000, 0},
                         [this](int64_t v) { return change_options([v](VisionOptions& o) { o.min_matches = static_cast<int>(v); }); });
    params_->declare_int("quality.min_inliers", options_.min_inliers, "RANSAC inliers needed", {6, 100000, 0},
                         [this](int64_t v) { return change_options([v](VisionOptions& o) { o.min_inliers = static_cast<int>(v); }); });
    params_->declare_double("quality.min_inlier_ratio", options_.min_inlier_ratio, "inliers / matches needed",
                            {0.0, 1.0, 0.0},
                            [this](double v) { return change_options([v](VisionOptions& o) { o.min_inlier_ratio = v; }); });
    params_->declare_double("ransac.threshold_rad", options_.ransac_threshold_rad, "inlier threshold as an angle [rad]",
                            {1e-6, 0.1, 0.0},
                            [this](double v) { return change_options([v](VisionOptions& o) { o.ransac_threshold_rad = v; }); });
    params_->declare_int("ransac.max_iterations", options_.ransac_max_iterations, "RANSAC iterations at most",
                         {1, 1000000, 0}, [this](int64_t v) {
                           return change_options([v](VisionOptions& o) { o.ransac_max_iterations = static_cast<int>(v); });
                         });
    params_->declare_double("max_stamp_skew_s", max_stamp_skew_s_, "left/right stamps further apart are refused",
                            {0.0, 1.0, 0.0}, [this](double v) {
                              max_stamp_skew_s_ = v;
                              return std::string();
                            });
  }

  static cv::Mat to_gray(const cv::Mat& img, bool rgb) {
    if (img.type() == CV_8UC1) return img;
    if (img.type() != CV_8UC3) throw std::invalid_argument("vision needs mono8, bgr8 or rgb8 images");
    cv::Mat g;
    cv::cvtColor(img, g, rgb ? cv::COLOR_RGB2GRAY : cv::COLOR_BGR2GRAY);
    return g;
  }

  void on_pair(const msg::StereoImagePair& m) {
    if (!rig_source_->accept_pair(m, diag_)) return;
    if (!vp_) {
      diag_.set(core::DiagLevel::kWarn, "waiting for the prior");
      ++skipped_;
      return;
    }
    const int64_t t_ns = msg::to_ns(m.header().stamp());
    VisionResult r;
    try {
      const cv::Mat left = to_gray(core::view_image_msg(m.left()), m.left().encoding() == "rgb8");
      const cv::Mat right = to_gray(core::view_image_msg(m.right()), m.right().encoding() == "rgb8");
      if (msg::to_ns(m.stamp_left()) != msg::to_ns(m.stamp_right())) {
        const double dt = std::abs(msg::to_ns(m.stamp_left()) - msg::to_ns(m.stamp_right())) * 1e-9;
        if (dt > max_stamp_skew_s_) throw std::invalid_argument("left/right stamps " + std::to_string(dt) + " s apart");
      }
      r = vp_->process(left, right, t_ns);
    } catch (const std::exception& e) {
      diag_.set(core::DiagLevel::kError, std::string("pair rejected: ") + e.what());
      ++invalid_;
      return;  // nothing published: the filter keeps its state (no confident garbage)
    }
    publish(m, r);
    ++counts_[r.status];
    if (r.status == VisionStatus::kAccepted && r.dropped_rotation_axes) ++axis_left_to_prior_;
    diag_.set(r.status == VisionStatus::kAccepted ? core::DiagLevel::kOk : core::DiagLevel::kWarn,
              std::string(to_string(r.status)) + (r.message.empty() ? "" : ": " + r.message));
    diag_.value("last_inliers", static_cast<double>(r.num_inliers));
    diag_.value("last_total_ms", r.timings.total_ms);
    diag_.value("prior_scale", r.prior_scale);  // alpha: the day-matched prior is alpha x the calm day's
    for (const auto& [s, n] : counts_) diag_.count(std::string("pairs_") + to_string(s), n);
    diag_.count("pairs_invalid", invalid_);
    diag_.count("pairs_waiting_for_prior", skipped_);
    diag_.count("pairs_accepted_with_an_axis_left_to_prior", axis_left_to_prior_);
  }

  void publish(const msg::StereoImagePair& m, const VisionResult& r) {
    msg::VisualRelativePose out;
    out.header().stamp(msg::to_time(ctx_.ros_now_ns()));  // the node's clock: /clock under use_sim_time
    out.header().frame_id(ctx_.frames().cam1());
    out.stamp_pair(m.header().stamp());
    const Pose cam(r.q_c1_c2, r.t_dir_c1_c2);
    const auto pm = core::to_pose_msg(cam);
    out.q_c1_c2(pm.orientation());
    out.t_dir_c1_c2().x(r.t_dir_c1_c2.x());
    out.t_dir_c1_c2().y(r.t_dir_c1_c2.y());
    out.t_dir_c1_c2().z(r.t_dir_c1_c2.z());
    // Camera-frame covariance in ROS order: the direction's 2-D tangent variance spread isotropically
    // over the plane normal to t (the 5-DOF solution has no variance along t), rotation block as is.
    Mat6 c = Mat6::Zero();
    if (r.has_solution) {
      const double dir_var = 0.5 * r.Sigma_cam.block<2, 2>(3, 3).trace();
      c.block<3, 3>(0, 0) = r.Sigma_cam.block<3, 3>(0, 0);
      c.block<3, 3>(3, 3) = dir_var * (Mat3::Identity() - r.t_dir_c1_c2 * r.t_dir_c1_c2.transpose());
    }
    out.covariance(core::to_ros_covariance(c));
    out.num_features_left(r.num_features1);
    out.num_features_right(r.num_features2);
    out.num_matches(r.num_matches);
    out.num_inliers(r.num_inliers);
    out.status(static_cast<uint8_t>(r.status));
    std::array<double, 6> gate{};
    // ROS order [x y z rx ry rz] of our [theta, p] ratios.
    for (int i = 0; i < 3; ++i) {
      gate[i] = r.measurement.gate_ratio(3 + i);
      gate[3 + i] = r.measurement.gate_ratio(i);
    }
    out.gate_ratio(gate);
    out.pose_i1_i2(core::to_pose_msg(r.measurement.T_i1_i2));
    out.pose_i1_i2_covariance(core::to_ros_covariance(r.measurement.covariance));
    out.pose_i1_i2_vision(core::to_pose_msg(r.measurement.T_i1_i2_vision));
    out.pose_i1_i2_vision_covariance(core::to_ros_covariance(r.measurement.covariance_vision));
    pub_->publish(out);
  }

  VisionOptions options_;
  core::Diagnostics diag_;
  std::unique_ptr<core::RigSource> rig_source_;
  std::unique_ptr<VisionRelativePose> vp_;
  std::unique_ptr<core::Publisher<msg::VisualRelativePose>> pub_;
  std::unique_ptr<core::Subscription<msg::StereoImagePair>> sub_;
  std::unique_ptr<core::ParameterServer> params_;
  std::map<VisionStatus, uint64_t> counts_;
  uint64_t invalid_ = 0, skipped_ = 0, axis_left_to_prior_ = 0;
  double max_stamp_skew_s_ = 1e-3;
};

}  // namespace

void register_vision_components() {
  core::register_component<VisionPoseComponent>(
      "vision_pose", "vision relative pose per stereo pair, fused with and gated by the wing prior");
}

}  // namespace flexstereo::vision

// baseline_filter: the relative EKF (flexstereo::filter) over DDS.
//   in:  imu1, imu2 [sensor] (sensor_msgs/Imu from any driver: frame_id checked when imuK_frame_id is
//        set, covariance honoured when set, stamps shifted to camera time by timeshift_cam_imuK_s),
//        vision/relative_pose [state], prior [latched] (or `prior`+`sensor` files)
//   out: baseline [state] (flexstereo_msgs/BaselineEstimate at IMU rate, or publish_rate_hz),
//        /tf [state] (the estimated i1->i2 at tf_rate_hz; the rest of the tree is prior_publisher's
//        /tf_static and stereo_depth's rectified frames), /diagnostics (every diagnostics_period_s,
//        default 0.5 s: status, every rejection counter by reason, silent IMUs by arrival time)
//   services: ~/reset (std_srvs/Trigger): re-initialises the filter from its prior now; the next
//        estimate carries status RESET, and the reset is counted (diagnostics resets, resets_requested)
// Several instances with different `mode`s can run side by side (remap `baseline`), as the
// evaluation does for the paper's four configurations. `mode: auto` runs full on a rig with two IMUs
// and visual_prior on one whose cameras share one IMU or have none (the rig's `imus`, from the sensor
// file or the prior message); a mode the rig cannot feed is refused when the rig becomes known.
#include <algorithm>
#include <string>
#include <vector>

#include "flexstereo/core/convert.hpp"
#include "flexstereo/filter/components.hpp"
#include "flexstereo/core/diagnostics.hpp"
#include "flexstereo/core/rig_source.hpp"
#include "flexstereo/core/services.hpp"
#include "flexstereo/filter/frames.hpp"
#include "flexstereo/filter/relative_ekf.hpp"

namespace flexstereo::filter {
namespace {

// `ekf_file` (or an inline `ekf` map), then every file of `ekf_overlays` on top in order: the IMU figures
// of a Kalibr import (filter_imu.yaml), a noisier IMU (`imu: {noise_scale: k}`). Empty entries are
// skipped so a launch file can pass an optional `${filter_overlay:-}`.
RelativeEkfOptions load_options(const ConfigNode& p) {
  RelativeEkfOptions o = p.has("ekf_file") ? RelativeEkfOptions::load(p.resolve_path(p.require<std::string>("ekf_file")))
                                           : RelativeEkfOptions::from_config(p.child("ekf"));
  for (const std::string& f : p.get<std::vector<std::string>>("ekf_overlays", {})) {
    if (!f.empty()) o = o.overlay(p.resolve_path(f));
  }
  return o;
}

class BaselineFilterComponent : public core::Component {
 public:
  explicit BaselineFilterComponent(core::Context& ctx)
      : Component(ctx),
        options_(load_options(ctx.params())),
        requested_mode_(ctx.params().get<std::string>("mode", to_string(options_.mode))),
        diag_period_s_(ctx.params().get_in_range("diagnostics_period_s", 0.5, 0.01, 60.0)),
        diag_(ctx, diag_period_s_) {
    const ConfigNode& p = ctx.params();
    if (requested_mode_ != "auto") options_.mode = mode_from_string(requested_mode_);  // a bad name fails at start
    ctx.log().info("IMU model: gyro {:.3g} rad/s/sqrt(Hz), accel {:.3g} m/s^2/sqrt(Hz), bias walks {:.3g} / {:.3g}",
                   options_.gyro_noise_density, options_.accel_noise_density, options_.gyro_bias_random_walk,
                   options_.accel_bias_random_walk);
    publish_period_ns_ = static_cast<int64_t>(1e9 / p.get_in_range("publish_rate_hz", 1000.0, 0.1, 10000.0));
    const double tf_rate_hz = p.get_in_range("tf_rate_hz", 50.0, 0.0, 10000.0);  // 0: no /tf
    tf_period_ns_ = tf_rate_hz > 0.0 ? static_cast<int64_t>(1e9 / tf_rate_hz) : INT64_MAX;
    for (int k = 0; k < 2; ++k) {
      const std::string n = std::to_string(k + 1);
      imu_frame_id_[k] = p.get<std::string>("imu" + n + "_frame_id", "");  // "": any frame_id
      // Kalibr's timeshift_cam_imu: t_imu = t_cam + shift. The filter runs on camera time.
      imu_shift_ns_[k] = static_cast<int64_t>(std::llround(1e9 * p.get_in_range("timeshift_cam_imu" + n + "_s", 0.0, -1.0, 1.0)));
    }
    pub_ = ctx.create_publisher<msg::BaselineEstimate>("baseline", "state");
    tf_ = p.get<bool>("publish_tf", true) && tf_rate_hz > 0.0 ? ctx.create_publisher<msg::TFMessage>("/tf", "state")
                                                                : nullptr;
    rig_source_ = std::make_unique<core::RigSource>(
        ctx,
        [this](const BaselinePrior& pr, const StereoRig& r) {
          try {
            init(pr, r);
          } catch (const std::exception& e) {
            init_error_ = e.what();  // RigSource logs it; diagnostics keep saying it
            throw;
          }
        },
        false);
    if (rig_source_->ready()) init(rig_source_->prior(), rig_source_->rig());
    imu1_ = ctx.create_subscription<msg::Imu>(
        "imu1", "sensor", [this](const msg::Imu& m, const core::MessageInfo& i) { on_imu(m, RigId::kRig1, i); });
    imu2_ = ctx.create_subscription<msg::Imu>(
        "imu2", "sensor", [this](const msg::Imu& m, const core::MessageInfo& i) { on_imu(m, RigId::kRig2, i); });
    vision_ = ctx.create_subscription<msg::VisualRelativePose>(
        "vision/relative_pose", "state",
        [this](const msg::VisualRelativePose& m, const core::MessageInfo&) { on_vision(m); });
    reset_srv_ = ctx.create_service<srv::Trigger>(
        "~/reset", [this](const std_srvs::srv::dds_::Trigger_Request_&, std_srvs::srv::dds_::Trigger_Response_& res) {
          on_reset(res);
        });
    // On a timer, not per sample: silent IMUs (no callbacks at all) must show up too.
    ctx.create_timer(std::chrono::nanoseconds(static_cast<int64_t>(diag_period_s_ * 1e9)),
                     [this] { update_diagnostics(); });
    ctx.log().info("mode {}", requested_mode_);
  }

 private:
  void init(const BaselinePrior& prior, const StereoRig& rig) {
    const Mode mode = mode_for_rig(requested_mode_, rig.imus);  // throws: refused before anything changes
    if (ekf_ && mode != options_.mode) throw ConfigError("a new prior changes the rig's IMUs: restart the filter");
    if (!ekf_ && mode != options_.mode) ctx_.log().info("mode {} for a rig of {} IMUs", to_string(mode), static_cast<int>(rig.imus));
    options_.mode = mode;
    rig_ = rig;
    if (ekf_) {
      ctx_.log().warn("new prior received: filter restarts from it");
    }
    ekf_ = std::make_unique<RelativeEkf>(prior, options_);
    ekf_->set_output([this](const Estimate& e) { on_estimate(e); });
  }

  void on_reset(std_srvs::srv::dds_::Trigger_Response_& res) {
    if (!ekf_) {
      res.success(false);
      res.message(init_error_.empty() ? "no prior yet: nothing to reset" : "no filter: prior refused: " + init_error_);
      return;
    }
    ekf_->reset("requested on " + reset_srv_->service_name());
    const uint64_t n = ekf_->diagnostics().resets_requested;
    ctx_.log().warn("filter reset to the prior on request (#{})", n);
    res.success(true);
    res.message("filter reset to the prior (requested reset #" + std::to_string(n) +
                "); the next estimate carries status RESET");
  }

  void on_imu(const msg::Imu& m, RigId rig, const core::MessageInfo& info) {
    if (info.lost_before) lost_imu_ += info.lost_before;
    last_arrival_ns_[rig == RigId::kRig1 ? 0 : 1] = core::Context::now_ns();
    if (!ekf_) return;
    const int k = rig == RigId::kRig1 ? 0 : 1;
    if (!imu_frame_id_[k].empty() && m.header().frame_id() != imu_frame_id_[k]) {
      ++imu_wrong_frame_[k];
      last_wrong_frame_ = "imu" + std::to_string(k + 1) + " sample in frame '" + m.header().frame_id() +
                          "', expected '" + imu_frame_id_[k] + "': rejected";
      return;
    }
    ImuSample s = core::from_imu_msg(m, rig);  // plausibility checks and counting are the filter's
    s.t_ns -= imu_shift_ns_[k];
    ekf_->add_imu(s);
  }

  void on_vision(const msg::VisualRelativePose& m) {
    if (!ekf_) return;
    RelativePoseMeasurement meas;
    try {
      meas.t_ns = msg::to_ns(m.stamp_pair());
      meas.T_i1_i2 = core::from_pose_msg(m.pose_i1_i2());
      meas.covariance = core::from_ros_covariance(m.pose_i1_i2_covariance());
      // Accepted, or rejected by the prior's k-sigma gate but with its solution attached (a non-zero
      // vision covariance): the full filter gates the latter against its own prediction.
      const auto& cv = m.pose_i1_i2_vision_covariance();
      const bool raw_attached = std::any_of(cv.begin(), cv.end(), [](double c) { return c != 0.0; });
      const std::optional<VisionStatus> status = vision_status_from_code(m.status());
      if (!status) throw std::invalid_argument("status code " + std::to_string(m.status()) + " is not defined");
      meas.status = *status;
      if (meas.status == VisionStatus::kAccepted || (meas.status == VisionStatus::kRejectedGate && raw_attached)) {
        meas.T_i1_i2_vision = core::from_pose_msg(m.pose_i1_i2_vision());
        meas.covariance_vision = core::from_ros_covariance(cv);
        meas.raw_vision_valid = true;
      }
    } catch (const std::exception& e) {
      diag_.set(core::DiagLevel::kError, std::string("bad vision message: ") + e.what());
      ++bad_vision_;
      return;
    }
    meas.from_vision = meas.status == VisionStatus::kAccepted;
    meas.num_matches = static_cast<int>(m.num_matches());
    meas.num_inliers = static_cast<int>(m.num_inliers());
    ekf_->add_measurement(meas);
  }

  void on_estimate(const Estimate& e) {
    if (e.t_ns - last_pub_ns_ >= publish_period_ns_ || e.health.status == HealthStatus::kReset) {
      last_pub_ns_ = e.t_ns;
      pub_->publish(to_msg(e));
    }
    if (tf_ && e.t_ns - last_tf_ns_ >= tf_period_ns_) {
      last_tf_ns_ = e.t_ns;
      msg::TFMessage tf;
      tf.transforms().push_back(core::to_transform_stamped(e.T_i1_i2, ctx_.frames().rig1(), ctx_.frames().rig2(), e.t_ns));
      tf_->publish(tf);
    }
  }

  msg::BaselineEstimate to_msg(const Estimate& e) const {
    msg::BaselineEstimate m;
    m.header().stamp(msg::to_time(e.t_ns));
    m.header().frame_id(ctx_.frames().cam1());
    m.pose_i1_i2().pose(core::to_pose_msg(e.T_i1_i2));
    m.pose_i1_i2().covariance(core::to_ros_covariance(e.covariance));
    m.pose_c1_c2().pose(core::to_pose_msg(rig_.T_c1_c2(e.T_i1_i2)));
    m.pose_c1_c2().covariance(core::to_ros_covariance(covariance_c1_c2(rig_, e.T_i1_i2, e.covariance)));
    m.v().x(e.v_i1.x());
    m.v().y(e.v_i1.y());
    m.v().z(e.v_i1.z());
    m.omega_i1().x(e.omega_i1.x());
    m.omega_i1().y(e.omega_i1.y());
    m.omega_i1().z(e.omega_i1.z());
    m.omega_i2().x(e.omega_i2.x());
    m.omega_i2().y(e.omega_i2.y());
    m.omega_i2().z(e.omega_i2.z());
    m.sources(e.sources);
    m.status(static_cast<uint8_t>(e.health.status));  // the enum holds the message codes
    m.nis_vision(e.health.nis);
    m.max_sigma_rot_rad(e.health.max_sigma_rot_rad);
    m.max_sigma_pos_m(e.health.max_sigma_pos_m);
    m.imu_rejected(static_cast<uint32_t>(e.health.rejected_imu));
    m.vision_rejected(static_cast<uint32_t>(e.health.rejected_measurements));
    m.resets(static_cast<uint32_t>(e.health.resets));
    m.mode(to_string(options_.mode));
    return m;
  }

  void update_diagnostics() {
    // An IMU silent on the wire (arrival time): the filter only notices from the stamps it does get.
    const int64_t now = core::Context::now_ns();
    std::string silent;
    // Before the rig is known both are expected; then only the IMUs the rig has and the mode reads.
    const int watched = !ekf_ ? 2 : (options_.mode == Mode::kVisualPrior ? 0 : static_cast<int>(rig_.imus));
    for (int k = 0; k < watched; ++k) {
      const int64_t since = last_arrival_ns_[k] ? now - last_arrival_ns_[k] : now - start_ns_;
      if (since > static_cast<int64_t>(options_.imu_silent_timeout_s * 1e9)) {
        silent += (silent.empty() ? "" : ", ") + std::string(k == 0 ? "imu1" : "imu2") + " silent for " +
                  std::to_string(since / 1000000) + " ms";
      }
    }
    if (!ekf_) {
      if (!init_error_.empty()) diag_.set(core::DiagLevel::kError, "prior refused: " + init_error_);
      else diag_.set(core::DiagLevel::kWarn, "waiting for the prior" + (silent.empty() ? "" : "; " + silent));
      return;
    }
    const Diagnostics& d = ekf_->diagnostics();
    const Estimate e = ekf_->latest();
    // Any rejection, reset or silent IMU since the last report is a warning naming the latest one, even
    // when the filter itself stayed healthy (the good state is kept; the bad input is still worth seeing).
    const uint64_t wrong_frame = imu_wrong_frame_[0] + imu_wrong_frame_[1];
    const uint64_t rejected = d.imu_rejected() + d.meas_rejected() + bad_vision_ + wrong_frame;
    const uint64_t events = rejected + d.resets() + d.imu1_silent_events + d.imu2_silent_events;
    core::DiagLevel level = e.health.status == HealthStatus::kOk ? core::DiagLevel::kOk : core::DiagLevel::kWarn;
    std::string text = to_string(e.health.status);
    if (events > reported_events_) {
      level = core::DiagLevel::kWarn;
      text += ": " + (rejected > reported_rejected_
                          ? std::to_string(rejected - reported_rejected_) + " input(s) rejected, latest: "
                          : std::string()) +
              (wrong_frame > reported_wrong_frame_ ? last_wrong_frame_ : d.last_message);
    }
    reported_rejected_ = rejected;
    reported_wrong_frame_ = wrong_frame;
    reported_events_ = events;
    if (!silent.empty()) {
      level = core::DiagLevel::kWarn;
      text += "; " + silent;
    }
    diag_.set(level, text);
    diag_.count("imu_accepted", d.imu_accepted);
    diag_.count("imu_rejected", d.imu_rejected());
    diag_.count("imu_rejected_nonfinite", d.imu_rejected_nonfinite);
    diag_.count("imu_rejected_saturated", d.imu_rejected_saturated);
    diag_.count("imu_rejected_duplicate", d.imu_rejected_duplicate);
    diag_.count("imu_rejected_out_of_order", d.imu_rejected_out_of_order);
    diag_.count("imu_rejected_late", d.imu_rejected_late);
    diag_.count("imu_rejected_time_jump", d.imu_rejected_time_jump);
    diag_.count("imu_resyncs", d.imu_resyncs);
    diag_.count("imu_rejected_frame_id", wrong_frame);
    diag_.count("imu1_silent_events", d.imu1_silent_events);
    diag_.count("imu2_silent_events", d.imu2_silent_events);
    diag_.count("imu_lost_on_network", lost_imu_);
    diag_.count("vision_applied", d.vision_applied);
    diag_.count("vision_held", d.vision_held);  // visual_prior: pairs without a solution that held the last one
    diag_.count("bias_hold_events", d.bias_hold_events);  // full: vision lost long enough to hold the biases
    diag_.count("prior_applied", d.prior_applied);
    // The wing flexed beyond the calm-day model (a gust): the prior is down-weighted, the IMUs carry it.
    diag_.count("prior_downweighted", d.prior_downweighted);
    diag_.value("nis_prior", e.health.nis_prior);
    // > 1: the day is gustier than the calibration flight and the prior was widened to match.
    diag_.value("prior_scale", e.health.prior_scale);
    diag_.count("measurements_rejected", d.meas_rejected());
    diag_.count("vision_messages_invalid", bad_vision_);
    diag_.count("resets", d.resets());
    diag_.count("resets_requested", d.resets_requested);  // ~/reset calls
    diag_.value("nis_vision", e.health.nis);
    diag_.value("max_sigma_rot_deg", e.health.max_sigma_rot_rad * 180.0 / M_PI);
    diag_.value("max_sigma_pos_mm", e.health.max_sigma_pos_m * 1e3);
  }

  RelativeEkfOptions options_;
  std::string requested_mode_;  // the `mode` parameter: a mode name or "auto", resolved per rig in init()
  std::string init_error_;      // why the last prior was refused ("" = none)
  double diag_period_s_;
  core::Diagnostics diag_;
  StereoRig rig_;
  std::unique_ptr<core::RigSource> rig_source_;
  std::unique_ptr<RelativeEkf> ekf_;
  std::unique_ptr<core::Publisher<msg::BaselineEstimate>> pub_;
  std::unique_ptr<core::Publisher<msg::TFMessage>> tf_;
  std::unique_ptr<core::Subscription<msg::Imu>> imu1_, imu2_;
  std::unique_ptr<core::Subscription<msg::VisualRelativePose>> vision_;
  std::unique_ptr<core::ServiceServer<srv::Trigger>> reset_srv_;
  int64_t publish_period_ns_ = 0, tf_period_ns_ = 0, last_pub_ns_ = INT64_MIN / 2, last_tf_ns_ = INT64_MIN / 2;
  uint64_t lost_imu_ = 0, bad_vision_ = 0, reported_rejected_ = 0, reported_events_ = 0;
  std::string imu_frame_id_[2];
  int64_t imu_shift_ns_[2] = {0, 0};
  uint64_t imu_wrong_frame_[2] = {0, 0}, reported_wrong_frame_ = 0;
  std::string last_wrong_frame_;
  const int64_t start_ns_ = core::Context::now_ns();
  int64_t last_arrival_ns_[2] = {0, 0};
};

}  // namespace

void register_filter_components() {
  core::register_component<BaselineFilterComponent>(
      "baseline_filter", "relative EKF of the two rigs (modes fixed, visual_prior, imu_prior, full, imu_only)");
}

}  // namespace flexstereo::filter

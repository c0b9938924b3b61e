// stereo_depth: rectifies each stereo pair with the baseline estimate *at the pair's capture stamp*
// (which estimate and when: PairMatcher, depth/estimate_matcher.hpp) and publishes depth products
// (flexstereo::depth).
//   in:  stereo/pair [image_pair], baseline [state], prior [latched] (or `prior`+`sensor` files)
//   out: depth/image (sensor_msgs/Image 32FC1, NaN invalid) [image], depth/disparity [image],
//        depth/points (PointCloud2, optional) [image], depth/preview/compressed (JPEG) [image],
//        depth/summary (flexstereo_msgs/DepthSummary) [state], depth/camera_info (the raw left camera:
//        depth/image is on its grid) [image], /tf [state] (c1 -> c1_rect -> c2_rect: the rectification
//        of each frame, publish_tf), and only while someone subscribes, at most rect_image_rate_hz:
//        depth/left|right/image_rect (mono8, frames c1_rect/c2_rect) with depth/left|right/camera_info
//        (the rectified pinhole: no distortion, R = I, P with the right camera's -f·B), /diagnostics
//   live parameters (~/set_parameters etc., core/parameters.hpp): preview_rate_hz, preview_jpeg_quality,
//        rect_image_rate_hz, max_estimate_wait_s, fallback_to_prior, matcher.uniqueness_ratio,
//        matcher.speckle_size, matcher.speckle_range, matcher.texture_threshold (BM),
//        matcher.disp12_max_diff: applied between frames on the executor

#include <chrono>
#include <cstdlib>

#include "flexstereo/core/convert.hpp"
#include "flexstereo/depth/components.hpp"
#include "flexstereo/core/diagnostics.hpp"
#include "flexstereo/core/parameters.hpp"
#include "flexstereo/core/rig_source.hpp"
#include "flexstereo/depth/estimate_matcher.hpp"
#include "flexstereo/depth/stamp_decimator.hpp"
#include "flexstereo/depth/stereo_depth.hpp"
#include "flexstereo/imageio/image_io.hpp"

namespace flexstereo::depth {
namespace {

DepthOptions load_options(const ConfigNode& p) {
  DepthOptions o;
  if (p.has("depth_file")) {
    const ConfigNode f = ConfigNode::load_file(p.resolve_path(p.require<std::string>("depth_file")));
    o = DepthOptions::from_config(f);
    f.check_all_used();
  } else {
    o = DepthOptions::from_config(p.child("depth"));
  }
  o.output_point_cloud = p.get<bool>("publish_point_cloud", false);
  // The preview is colour-mapped here, only for the frames that get one (preview_rate_hz), not in the library.
  o.output_preview = false;
  o.output_disparity = false;  // per frame, while depth/disparity has a reader (set_output_disparity)
  o.output_obstacle = true;
  o.validate();
  return o;
}

EstimateMatchOptions load_match_options(const ConfigNode& p) {
  EstimateMatchOptions o;
  o.max_wait_s = p.get_in_range("max_estimate_wait_s", o.max_wait_s, 0.0, 10.0);
  o.max_gap_s = p.get_in_range("max_estimate_gap_s", o.max_gap_s, 0.001, 10.0);
  o.history_s = p.get_in_range("estimate_history_s", o.history_s, 0.1, 60.0);
  o.max_estimate_rate_hz = p.get_in_range("max_estimate_rate_hz", o.max_estimate_rate_hz, 1.0, 100000.0);
  o.fallback_to_prior = p.get<bool>("fallback_to_prior", o.fallback_to_prior);
  o.validate();
  return o;
}

class DepthComponent : public core::Component {
 public:
  explicit DepthComponent(core::Context& ctx)
      : Component(ctx), options_(load_options(ctx.params())), diag_(ctx), pairs_(load_match_options(ctx.params())) {
    const ConfigNode& p = ctx.params();
    publish_preview_ = p.get<bool>("publish_preview", true);
    jpeg_quality_ = p.get_int_in_range("preview_jpeg_quality", 80, 1, 100);
    // 0: a preview per depth map; else at most this rate, chosen by capture stamp (StampDecimator).
    preview_gate_ = StampDecimator(p.get_in_range("preview_rate_hz", 0.0, 0.0, 1000.0));
    max_stamp_skew_s_ = p.get_in_range("max_stamp_skew_s", 1e-3, 0.0, 1.0);  // as vision_pose
    rig_source_ = std::make_unique<core::RigSource>(ctx, [this](const BaselinePrior&, const StereoRig& r) { init(r); });
    warm_up(p);
    if (rig_source_->ready()) init(rig_source_->rig());
    depth_pub_ = ctx.create_publisher<msg::Image>("depth/image", "image");
    disp_pub_ = ctx.create_publisher<msg::DisparityImage>("depth/disparity", "image");
    if (options_.output_point_cloud) cloud_pub_ = ctx.create_publisher<msg::PointCloud2>("depth/points", "image");
    if (publish_preview_)
      preview_pub_ = ctx.create_publisher<msg::CompressedImage>("depth/preview/compressed", "image");
    summary_pub_ = ctx.create_publisher<msg::DepthSummary>("depth/summary", "state");
    info_pub_ = ctx.create_publisher<msg::CameraInfo>("depth/camera_info", "image");
    if (p.get<bool>("publish_tf", true)) tf_pub_ = ctx.create_publisher<msg::TFMessage>("/tf", "state");
    // Rectified views for viewers and image_geometry consumers: created always, written only while a
    // reader is matched (a matched-count check per frame), so they cost nothing on board when unused.
    rect_gate_ = StampDecimator(p.get_in_range("rect_image_rate_hz", 0.0, 0.0, 1000.0));
    for (int k = 0; k < 2; ++k) {
      const std::string side = k == 0 ? "left" : "right";
      rect_pub_[k] = ctx.create_publisher<msg::Image>("depth/" + side + "/image_rect", "image");
      rect_info_pub_[k] = ctx.create_publisher<msg::CameraInfo>("depth/" + side + "/camera_info", "image");
    }
    est_sub_ = ctx.create_subscription<msg::BaselineEstimate>(
        "baseline", "state", [this](const msg::BaselineEstimate& m, const core::MessageInfo&) { on_estimate(m); });
    // Far behind (a pair waited longer than this for the stage while a newer one waits), the older pair
    // is dropped for the newer (frames_superseded): a depth map is worth something only fresh, and
    // matching a backlog in order makes every map as old as the backlog. 0: every pair, in order.
    core::SubscriptionOptions pair_options;
    pair_options.supersede_after_s = p.get_in_range("supersede_pair_after_s", 0.1, 0.0, 60.0);
    pair_sub_ = ctx.create_subscription<msg::StereoImagePair>(
        "stereo/pair", "image_pair", [this](const msg::StereoImagePair& m, const core::MessageInfo&) { on_pair(m); },
        pair_options);
    declare_live_parameters(p);
  }

 private:
  /// The first pair would otherwise pay the process's lazy set-up (tens of ms, and the next pairs queue
  /// behind it): a throw-away stage runs at start on a synthetic pair of the cameras' size (the sensor
  /// file's, else `warm_up_image_size`), and the preview's colour map and JPEG encoder with it.
  void warm_up(const ConfigNode& p) {
    const std::vector<double> wh = p.get_vector("warm_up_image_size", {720.0, 480.0}, 2);
    for (double v : wh)
      if (!(v >= 16.0 && v <= 16384.0 && v == std::floor(v)))
        throw p.error("warm_up_image_size", "[width, height] must be whole pixels in 16..16384");
    if (!p.get<bool>("warm_up", true)) return;
    cv::Size size{static_cast<int>(wh[0]), static_cast<int>(wh[1])};
    if (rig_source_->ready()) size = cv::Size(rig_source_->rig().cam1.width, rig_source_->rig().cam1.height);
    // On the executor, ahead of any pair: the thread that will process them, so its allocator arena
    // keeps the warmed pages.
    ctx_.executor().post([this, size] {
      double ms = 0.0;
      const DepthFrame f = depth::warm_up(options_, size, &ms);
      if (publish_preview_) preview_jpeg(f.depth_m);
      ctx_.log().info("warmed up on a synthetic {}x{} pair in {:.1f} ms", size.width, size.height, ms);
    });
  }

  /// The preview's payload: colour-mapped inverse depth as JPEG.
  std::vector<uint8_t> preview_jpeg(const cv::Mat& depth_m) const {
    return imageio::encode_jpeg(colorize_depth(depth_m, options_.preview_min_depth_m, options_.preview_max_depth_m),
                                jpeg_quality_);
  }

  void init(const StereoRig& rig) {
    // The intrinsics do not change with a new prior; the pose comes with each estimate.
    if (!depth_) depth_ = std::make_unique<StereoDepth>(rig, options_);
  }

  /// What can change between frames (docs/runtime.md, "Parameters"); ranges as the start-up checks.
  void declare_live_parameters(const ConfigNode& p) {
    params_ = std::make_unique<core::ParameterServer>(ctx_);
    auto ok = [] { return std::string(); };
    params_->declare_double("preview_rate_hz", p.get_in_range("preview_rate_hz", 0.0, 0.0, 1000.0),
                            "JPEG previews per second (0: one per depth map)", {0.0, 1000.0, 0.0},
                            [this, ok](double v) { preview_gate_ = StampDecimator(v); return ok(); });
    params_->declare_int("preview_jpeg_quality", jpeg_quality_, "JPEG quality of the preview", {1, 100, 0},
                         [this, ok](int64_t v) { jpeg_quality_ = static_cast<int>(v); return ok(); });
    params_->declare_double("rect_image_rate_hz", p.get_in_range("rect_image_rate_hz", 0.0, 0.0, 1000.0),
                            "rectified views per second while subscribed (0: every frame)", {0.0, 1000.0, 0.0},
                            [this, ok](double v) { rect_gate_ = StampDecimator(v); return ok(); });
    EstimateMatcher& matcher = pairs_.matcher();
    params_->declare_double("max_estimate_wait_s", matcher.options().max_wait_s,
                            "how long a pair waits for the estimate at its stamp", {0.0, 10.0, 0.0},
                            [&matcher, ok](double v) { matcher.set_max_wait_s(v); return ok(); });
    params_->declare_bool("fallback_to_prior", matcher.options().fallback_to_prior,
                          "rectify with the prior mean when no estimate",
                          [&matcher, ok](bool v) { matcher.set_fallback_to_prior(v); return ok(); });
    const MatcherOptions& m = options_.matcher;
    struct Threshold {
      const char* name;
      int MatcherOptions::*field;
      core::IntRange range;
      const char* description;
    };
    std::vector<Threshold> thresholds = {
        {"matcher.uniqueness_ratio", &MatcherOptions::uniqueness_ratio, {0, 100, 0}, "best match margin [%]"},
        {"matcher.speckle_size", &MatcherOptions::speckle_size, {0, 100000, 0}, "speckle filter window [px], 0 off"},
        {"matcher.speckle_range", &MatcherOptions::speckle_range, {0, 1024, 0}, "disparity range in a speckle [px]"},
        {"matcher.disp12_max_diff", &MatcherOptions::disp12_max_diff, {-1, 1024, 0}, "left-right check [px], -1 off"}};
    if (m.type == MatcherType::kBM)
      thresholds.push_back({"matcher.texture_threshold", &MatcherOptions::texture_threshold, {0, 100000, 0},
                            "minimum texture of a block (BM)"});
    for (const Threshold& t : thresholds) {
      params_->declare_int(t.name, m.*(t.field), t.description, t.range, [this, field = t.field](int64_t v) {
        MatcherOptions next = options_.matcher;
        next.*field = static_cast<int>(v);
        if (depth_) depth_->set_matcher_thresholds(next);  // throws with the reason: refused, nothing changed
        options_.matcher = next;  // also what a stage built later starts with
        return std::string();
      });
    }
  }

  void on_estimate(const msg::BaselineEstimate& m) {
    try {
      pairs_.add_estimate(msg::to_ns(m.header().stamp()), core::from_pose_msg(m.pose_c1_c2().pose()));  // stale: ignored
    } catch (const std::exception& e) {
      diag_.set(core::DiagLevel::kError, std::string("bad baseline estimate: ") + e.what());
      return;
    }
    process_pending();
  }

  void on_pair(const msg::StereoImagePair& m) {
    if (!rig_source_->accept_pair(m, diag_)) return;
    pairs_.add_pair(msg::to_ns(m.header().stamp()), ctx_.ros_now_ns(), m);
    process_pending();
  }

  void process_pending() {
    if (!depth_) return;
    const Pose T_c1_c2_prior = rig_source_->rig().T_c1_c2(rig_source_->prior().T_mu);
    pairs_.poll(ctx_.ros_now_ns(), T_c1_c2_prior, [this](const msg::StereoImagePair& pair, const PairMatch& r) {
      if (r.source == PairSource::kSkipped)
        diag_.set(core::DiagLevel::kWarn, "no baseline estimate at the pair stamp: frame skipped");
      else
        compute(pair, r.T_c1_c2);
    });
  }

  void compute(const msg::StereoImagePair& m, const Pose& T_c1_c2) {
    const auto t0 = std::chrono::steady_clock::now();
    cv::Mat left, right;
    try {
      left = core::view_image_msg(m.left());
      right = core::view_image_msg(m.right());
      // Left and right from different instants: the rectification with this baseline is wrong.
      const double skew_s = std::abs(msg::to_ns(m.stamp_left()) - msg::to_ns(m.stamp_right())) * 1e-9;
      if (skew_s > max_stamp_skew_s_)
        throw std::invalid_argument("left/right stamps " + std::to_string(skew_s) + " s apart");
    } catch (const std::exception& e) {
      ++bad_input_;
      diag_.set(core::DiagLevel::kError, std::string("pair rejected: ") + e.what());
      return;
    }
    depth_->set_output_disparity(disp_pub_->matched() > 0);  // 1.4 MB per pair: only for a reader
    depth_->process(left, right, T_c1_c2, frame_);
    if (!frame_.ok()) {
      ++bad_input_;
      diag_.set(core::DiagLevel::kError, std::string(to_string(frame_.status)) + ": " + frame_.message);
      return;
    }
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    publish(m, ms);
    ++frames_;
    // An all-black, all-sky or otherwise textureless view has no depth: published as such (NaN, summary
    // invalid), and said so here, so an empty depth map is never mistaken for a clear sky ahead.
    if (options_.output_obstacle && !frame_.obstacle.valid) {
      ++no_depth_;
      diag_.set(core::DiagLevel::kWarn, "no valid depth in the obstacle ROI (" +
                                           std::to_string(100.0 * frame_.obstacle.valid_fraction_roi) +
                                           " % valid): textureless view (all black / all sky?)");
    }
    diag_.count("frames_without_valid_depth", no_depth_);
    diag_.value("last_processing_ms", ms);
    diag_.count("frames", frames_);
    diag_.count("frames_without_estimate", pairs_.skipped());
    diag_.count("frames_bad_input", bad_input_);
    diag_.count("frames_dropped_backlog", pairs_.dropped());
    diag_.count("frames_superseded", pair_sub_->superseded());
    diag_.count("map_rebuilds", static_cast<uint64_t>(depth_->map_rebuilds()));
    // Which row grid the pair was matched on (near_ground: every row low over the ground).
    diag_.value("row_binning", frame_.search.row_binning);
  }

  void publish(const msg::StereoImagePair& m, double ms) {
    const int64_t t = msg::to_ns(m.header().stamp());
    depth_pub_->publish(core::to_image_msg(frame_.depth_m, t, ctx_.frames().cam1()));
    if (!frame_.disparity_px.empty()) publish_disparity(t);
    if (cloud_pub_ && !frame_.points_c1.empty()) cloud_pub_->publish(to_cloud(frame_.points_c1, t));
    // Colour-mapped and JPEG-encoded only for a reader (a ground station): ~0.02 cores at 5 Hz otherwise.
    if (preview_pub_ && preview_pub_->matched() > 0 && preview_gate_.pass(t)) {
      msg::CompressedImage c;
      c.header().stamp(msg::to_time(t));
      c.header().frame_id(ctx_.frames().cam1());
      c.format("jpeg");
      c.data(preview_jpeg(frame_.depth_m));
      preview_pub_->publish(c);
    }
    msg::CameraInfo info = m.left_info();  // the calibration this pair came with, distortion included
    info.header().stamp(msg::to_time(t));
    info.header().frame_id(ctx_.frames().cam1());
    info_pub_->publish(info);
    if (tf_pub_) tf_pub_->publish(rectified_transforms(t));
    publish_rectified(t);
    const ObstacleSummary& o = frame_.obstacle;
    msg::DepthSummary s;
    s.header().stamp(msg::to_time(t));
    s.header().frame_id(ctx_.frames().cam1());
    s.valid(o.valid);
    s.nearest_depth_m(static_cast<float>(o.nearest_depth_m));
    s.nearest_bearing_azimuth_rad(static_cast<float>(o.azimuth_rad));
    s.nearest_bearing_elevation_rad(static_cast<float>(o.elevation_rad));
    s.median_depth_m(static_cast<float>(o.median_depth_m));
    s.valid_fraction(static_cast<float>(o.valid_fraction_image));
    s.roi_valid_fraction(static_cast<float>(o.valid_fraction_roi));
    s.roi().x_offset(o.roi.x);
    s.roi().y_offset(o.roi.y);
    s.roi().width(o.roi.width);
    s.roi().height(o.roi.height);
    s.frame_seq(static_cast<uint32_t>(frames_));
    s.processing_ms(static_cast<float>(ms));
    summary_pub_->publish(s);
  }

  void publish_disparity(int64_t t) {
    msg::DisparityImage d;
    d.header().stamp(msg::to_time(t));
    d.header().frame_id(ctx_.frames().rect1());
    d.image(core::to_image_msg(frame_.disparity_px, t, ctx_.frames().rect1()));
    d.f(frame_.disparity_info.f);
    d.t(frame_.disparity_info.t);
    d.min_disparity(frame_.disparity_info.min_disparity);
    d.max_disparity(frame_.disparity_info.max_disparity);
    d.delta_d(frame_.disparity_info.delta_d);
    d.valid_window().x_offset(frame_.disparity_info.valid_window.x);
    d.valid_window().y_offset(frame_.disparity_info.valid_window.y);
    d.valid_window().width(frame_.disparity_info.valid_window.width);
    d.valid_window().height(frame_.disparity_info.valid_window.height);
    disp_pub_->publish(d);
  }

  /// c1 -> c1_rect (the rotation the maps of this frame rectified with) -> c2_rect (the baseline).
  msg::TFMessage rectified_transforms(int64_t t) const {
    const cv::Matx33d& R1 = depth_->R1();  // x_rect = R1 x_c1
    Mat3 R_c1_rect;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) R_c1_rect(r, c) = R1(c, r);
    const core::Frames& f = ctx_.frames();
    msg::TFMessage tf;
    tf.transforms().push_back(core::to_transform_stamped(Pose(Quat(R_c1_rect), Vec3::Zero()), f.cam1(), f.rect1(), t));
    const Vec3 p_rect(frame_.disparity_info.t, 0.0, 0.0);
    tf.transforms().push_back(core::to_transform_stamped(Pose(Quat::Identity(), p_rect), f.rect1(), f.rect2(), t));
    return tf;
  }

  void publish_rectified(int64_t t) {
    const bool wanted = rect_pub_[0]->matched() + rect_pub_[1]->matched() + rect_info_pub_[0]->matched() +
                            rect_info_pub_[1]->matched() > 0;
    if (!wanted || !rect_gate_.pass(t)) return;
    const cv::Matx34d P1 = depth_->rectified_P1();  // the published images' grid (binned rows: half fy, cy)
    for (int k = 0; k < 2; ++k) {
      const std::string frame = k == 0 ? ctx_.frames().rect1() : ctx_.frames().rect2();
      const cv::Mat& img = k == 0 ? depth_->rectified_left() : depth_->rectified_right();
      PinholeCamera cam;
      cam.width = img.cols;
      cam.height = img.rows;
      cam.fx = P1(0, 0);
      cam.fy = P1(1, 1);
      cam.cx = P1(0, 2);
      cam.cy = P1(1, 2);
      msg::CameraInfo info = core::to_camera_info_msg(cam, t, frame);
      if (k == 1) info.p()[3] = -cam.fx * frame_.disparity_info.t;  // ROS stereo: Tx = -fx' * B
      if (rect_pub_[k]->matched() > 0) rect_pub_[k]->publish(core::to_image_msg(img, t, frame));
      rect_info_pub_[k]->publish(info);
    }
  }

  msg::PointCloud2 to_cloud(const cv::Mat& xyz, int64_t t) {
    msg::PointCloud2 c;
    c.header().stamp(msg::to_time(t));
    c.header().frame_id(ctx_.frames().cam1());
    c.height(xyz.rows);
    c.width(xyz.cols);
    const char* names[3] = {"x", "y", "z"};
    for (int i = 0; i < 3; ++i) {
      sensor_msgs::msg::dds_::PointField_ f;
      f.name(names[i]);
      f.offset(4 * i);
      f.datatype(7);  // FLOAT32
      f.count(1);
      c.fields().push_back(f);
    }
    c.is_bigendian(false);
    c.point_step(12);
    c.row_step(12 * xyz.cols);
    c.is_dense(false);  // NaN where invalid
    c.data().resize(size_t(12) * xyz.cols * xyz.rows);
    for (int r = 0; r < xyz.rows; ++r)
      std::memcpy(c.data().data() + size_t(r) * 12 * xyz.cols, xyz.ptr(r), 12 * xyz.cols);
    return c;
  }

  DepthOptions options_;
  core::Diagnostics diag_;
  std::unique_ptr<core::RigSource> rig_source_;
  std::unique_ptr<StereoDepth> depth_;
  DepthFrame frame_;
  PairMatcher<msg::StereoImagePair> pairs_;
  double max_stamp_skew_s_ = 1e-3;
  int jpeg_quality_ = 80;
  bool publish_preview_ = true;
  StampDecimator preview_gate_;
  uint64_t frames_ = 0, bad_input_ = 0, no_depth_ = 0;
  std::unique_ptr<core::Publisher<msg::Image>> depth_pub_;
  std::unique_ptr<core::Publisher<msg::DisparityImage>> disp_pub_;
  std::unique_ptr<core::Publisher<msg::PointCloud2>> cloud_pub_;
  std::unique_ptr<core::Publisher<msg::CompressedImage>> preview_pub_;
  std::unique_ptr<core::Publisher<msg::DepthSummary>> summary_pub_;
  std::unique_ptr<core::Publisher<msg::CameraInfo>> info_pub_;
  std::unique_ptr<core::Publisher<msg::TFMessage>> tf_pub_;
  std::unique_ptr<core::Publisher<msg::Image>> rect_pub_[2];
  std::unique_ptr<core::Publisher<msg::CameraInfo>> rect_info_pub_[2];
  StampDecimator rect_gate_;
  std::unique_ptr<core::Subscription<msg::BaselineEstimate>> est_sub_;
  std::unique_ptr<core::Subscription<msg::StereoImagePair>> pair_sub_;
  std::unique_ptr<core::ParameterServer> params_;
};

}  // namespace

void register_depth_components() {
  core::register_component<DepthComponent>(
      "stereo_depth", "depth maps from stereo pairs rectified with the baseline estimate at their stamp");
}

}  // namespace flexstereo::depth

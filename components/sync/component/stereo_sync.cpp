// stereo_sync: a stereo pair from two standard ROS 2 cameras. Subscribes to each camera's
// sensor_msgs/Image and sensor_msgs/CameraInfo with sensor-data QoS (best-effort readers, which match
// best-effort and reliable drivers alike), pairs the images by stamp (flexstereo::sync), converts them
// to mono8 and publishes the StereoImagePair that vision and depth consume.
//   in:  left/image_raw, left/camera_info, right/image_raw, right/camera_info [camera] (names: `topics`)
//   out: stereo/pair (flexstereo_msgs/StereoImagePair) [image_pair], /diagnostics (pairing counters)
// Parameters: `sync_file` (bringup/params/sync.yaml) or the same keys inline under `sync`.
#include <memory>
#include <optional>
#include <string>

#include "flexstereo/core/convert.hpp"
#include "flexstereo/sync/components.hpp"
#include "flexstereo/core/diagnostics.hpp"
#include "flexstereo/sync/encoding.hpp"
#include "flexstereo/sync/pairing.hpp"

namespace flexstereo::sync {
namespace {

struct Options {
  SyncOptions pairing;
  ConvertOptions convert;
  std::string topic_image[2], topic_info[2];
};

Options load_options(const ConfigNode& p) {
  if (p.has("sync_file") && p.has("sync")) throw p.error("sync_file", "give either sync_file or sync, not both");
  const ConfigNode c = p.has("sync_file") ? ConfigNode::load_file(p.resolve_path(p.require<std::string>("sync_file")))
                                          : p.child("sync");
  Options o;
  o.pairing = SyncOptions::from_config(c);
  o.convert.mono16_max_value = c.get_in_range("mono16_max_value", o.convert.mono16_max_value, 1.0, 65535.0);
  const ConfigNode t = c.child("topics");
  o.topic_image[0] = t.get<std::string>("left_image", "left/image_raw");
  o.topic_info[0] = t.get<std::string>("left_camera_info", "left/camera_info");
  o.topic_image[1] = t.get<std::string>("right_image", "right/image_raw");
  o.topic_info[1] = t.get<std::string>("right_camera_info", "right/camera_info");
  if (p.has("sync_file")) c.check_all_used();
  return o;
}

/// A converted frame waiting for its partner: the grey image and the calibration it came with.
struct Frame {
  cv::Mat mono8;
  std::shared_ptr<const msg::CameraInfo> info;
};

class StereoSyncComponent : public core::Component {
 public:
  explicit StereoSyncComponent(core::Context& ctx)
      : Component(ctx), options_(load_options(ctx.params())), pairer_(options_.pairing), diag_(ctx) {
    pair_pub_ = ctx.create_publisher<msg::StereoImagePair>("stereo/pair", "image_pair");
    for (int s = 0; s < 2; ++s) {
      const Side side = static_cast<Side>(s);
      image_sub_[s] = ctx.create_subscription<msg::Image>(
          options_.topic_image[s], "camera",
          [this, side](const msg::Image& m, const core::MessageInfo&) { on_image(side, m); });
      info_sub_[s] = ctx.create_subscription<msg::CameraInfo>(
          options_.topic_info[s], "camera",
          [this, side](const msg::CameraInfo& m, const core::MessageInfo&) { on_info(side, m); });
    }
    ctx.log().info("pairing {} + {} ({}, tolerance {} s, queue {})", image_sub_[0]->ros_topic(),
                   image_sub_[1]->ros_topic(), to_string(options_.pairing.policy), options_.pairing.tolerance_s,
                   options_.pairing.queue_size);
    publish_counters();
  }

 private:
  static const char* side_name(int s) { return s == 0 ? "left" : "right"; }

  void on_info(Side side, const msg::CameraInfo& m) {
    const int s = static_cast<int>(side);
    try {
      core::from_camera_info_msg(m);  // validates intrinsics and distortion (the core owns the conversion)
      info_[s] = std::make_shared<const msg::CameraInfo>(m);
    } catch (const std::exception& e) {
      ++bad_info_[s];
      diag_.set(core::DiagLevel::kError, std::string("bad ") + side_name(s) + " camera_info: " + e.what());
      publish_counters();
    }
  }

  void on_image(Side side, const msg::Image& m) {
    const int s = static_cast<int>(side);
    ++received_[s];
    if (!info_[s]) {
      ++no_info_[s];
      diag_.set(core::DiagLevel::kWarn, std::string(side_name(s)) + " image before any valid camera_info: dropped");
      publish_counters();
      return;
    }
    Frame f;
    try {
      if (m.width() != info_[s]->width() || m.height() != info_[s]->height()) {
        throw std::invalid_argument("image " + std::to_string(m.width()) + "x" + std::to_string(m.height()) +
                                    " but camera_info " + std::to_string(info_[s]->width()) + "x" +
                                    std::to_string(info_[s]->height()));
      }
      RawImage raw;
      raw.encoding = m.encoding();
      raw.width = m.width();
      raw.height = m.height();
      raw.step = m.step();
      raw.is_bigendian = m.is_bigendian() != 0;
      raw.data = m.data().data();
      raw.size = m.data().size();
      f.mono8 = to_mono8(raw, options_.convert);
      f.info = info_[s];
    } catch (const std::exception& e) {
      ++bad_image_[s];
      diag_.set(core::DiagLevel::kError, std::string(side_name(s)) + " image rejected: " + e.what());
      publish_counters();
      return;
    }
    const SyncCounters before = pairer_.counters();
    auto pair = pairer_.add(side, msg::to_ns(m.header().stamp()), std::move(f));
    const SyncCounters& after = pairer_.counters();
    for (int k = 0; k < 2; ++k) {
      if (after.late[k] > before.late[k])
        diag_.set(core::DiagLevel::kWarn, std::string(side_name(k)) + " frame not newer than the last pair: late");
      if (after.unpaired[k] > before.unpaired[k])
        diag_.set(core::DiagLevel::kWarn, std::string(side_name(k)) + " frame without a partner: unpaired");
    }
    if (pair) publish(*pair);
    publish_counters();
  }

  void publish(const FramePair<Frame>& p) {
    msg::StereoImagePair m;
    m.header().stamp(msg::to_time(p.left.t_ns));
    m.header().frame_id(ctx_.frames().cam1());
    m.stamp_left(msg::to_time(p.left.t_ns));
    m.stamp_right(msg::to_time(p.right.t_ns));
    m.left(core::to_image_msg(p.left.payload.mono8, p.left.t_ns, ctx_.frames().cam1()));
    m.right(core::to_image_msg(p.right.payload.mono8, p.right.t_ns, ctx_.frames().cam2()));
    // The drivers' calibration as sent (distortion included), in flexstereo's frames.
    msg::CameraInfo li = *p.left.payload.info, ri = *p.right.payload.info;
    li.header().stamp(msg::to_time(p.left.t_ns));
    li.header().frame_id(ctx_.frames().cam1());
    ri.header().stamp(msg::to_time(p.right.t_ns));
    ri.header().frame_id(ctx_.frames().cam2());
    m.left_info(std::move(li));
    m.right_info(std::move(ri));
    pair_pub_->publish(m);
  }

  void publish_counters() {
    const SyncCounters& c = pairer_.counters();
    diag_.count("pairs", c.pairs);
    diag_.value("max_pair_skew_s", double(c.max_skew_ns) * 1e-9);
    for (int s = 0; s < 2; ++s) {
      const std::string n = side_name(s);
      diag_.count(n + "_frames", received_[s]);
      diag_.count(n + "_unpaired", c.unpaired[s]);
      diag_.count(n + "_late", c.late[s]);
      diag_.count(n + "_bad_image", bad_image_[s]);
      diag_.count(n + "_bad_camera_info", bad_info_[s]);
      diag_.count(n + "_without_camera_info", no_info_[s]);
      diag_.count(n + "_queued", pairer_.queued(static_cast<Side>(s)));
    }
  }

  Options options_;
  StereoPairer<Frame> pairer_;
  core::Diagnostics diag_;
  std::unique_ptr<core::Publisher<msg::StereoImagePair>> pair_pub_;
  std::unique_ptr<core::Subscription<msg::Image>> image_sub_[2];
  std::unique_ptr<core::Subscription<msg::CameraInfo>> info_sub_[2];
  std::shared_ptr<const msg::CameraInfo> info_[2];
  uint64_t received_[2] = {0, 0}, bad_image_[2] = {0, 0}, bad_info_[2] = {0, 0}, no_info_[2] = {0, 0};
};

}  // namespace

void register_sync_components() {
  core::register_component<StereoSyncComponent>(
      "stereo_sync", "stereo pair from two ROS 2 cameras (Image + CameraInfo each), paired by stamp");
}

}  // namespace flexstereo::sync

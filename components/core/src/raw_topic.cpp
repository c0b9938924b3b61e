#include "flexstereo/core/raw_topic.hpp"

#include <algorithm>
#include <map>
#include <stdexcept>

#include "flexstereo/core/cdr.hpp"
#include "flexstereo/core/messages.hpp"

namespace flexstereo::core {
namespace {

template <class MsgT>
std::unique_ptr<SubscriptionBase> subscribe(Context& ctx, const std::string& topic, const std::string& role,
                                            RawCallback cb) {
  auto ts = std::make_shared<typename TypeSupportOf<MsgT>::type>();
  return ctx.create_subscription<MsgT>(topic, role, [ts, cb, topic](const MsgT& m, const MessageInfo& info) {
    with_cdr(m, *ts, topic, [&](const uint8_t* d, std::size_t n) { cb(d, n, info); });
  });
}

template <class MsgT>
class TypedRawPublisher : public RawPublisher {
 public:
  TypedRawPublisher(Context& ctx, const std::string& topic, const std::string& role)
      : pub_(ctx.create_publisher<MsgT>(topic, role)) {}
  bool publish(const uint8_t* cdr, std::size_t size) override {
    return pub_->publish(decode_cdr<MsgT>(cdr, size, pub_->ros_topic()));
  }
  PublisherBase& base() override { return *pub_; }

 private:
  std::unique_ptr<Publisher<MsgT>> pub_;
};

template <class MsgT>
std::unique_ptr<RawPublisher> advertise(Context& ctx, const std::string& topic, const std::string& role) {
  return std::make_unique<TypedRawPublisher<MsgT>>(ctx, topic, role);
}

struct Support {
  std::unique_ptr<SubscriptionBase> (*subscribe)(Context&, const std::string&, const std::string&, RawCallback);
  std::unique_ptr<RawPublisher> (*advertise)(Context&, const std::string&, const std::string&);
};

template <class MsgT>
constexpr Support support() {
  return {&subscribe<MsgT>, &advertise<MsgT>};
}

const std::map<std::string, Support>& table() {
  static const std::map<std::string, Support> m = {
      {"builtin_interfaces/msg/Time", support<msg::Time>()},
      {"diagnostic_msgs/msg/DiagnosticArray", support<msg::DiagnosticArray>()},
      {"flexstereo_msgs/msg/BaselineEstimate", support<msg::BaselineEstimate>()},
      {"flexstereo_msgs/msg/BaselinePrior", support<msg::BaselinePrior>()},
      {"flexstereo_msgs/msg/DepthSummary", support<msg::DepthSummary>()},
      {"flexstereo_msgs/msg/StereoImagePair", support<msg::StereoImagePair>()},
      {"flexstereo_msgs/msg/VisualRelativePose", support<msg::VisualRelativePose>()},
      {"geometry_msgs/msg/PoseWithCovarianceStamped", support<msg::PoseWithCovarianceStamped>()},
      {"geometry_msgs/msg/TransformStamped", support<msg::TransformStamped>()},
      {"rmw_dds_common/msg/ParticipantEntitiesInfo", support<msg::ParticipantEntitiesInfo>()},
      {"rosgraph_msgs/msg/Clock", support<msg::Clock>()},
      {"sensor_msgs/msg/CameraInfo", support<msg::CameraInfo>()},
      {"sensor_msgs/msg/CompressedImage", support<msg::CompressedImage>()},
      {"sensor_msgs/msg/Image", support<msg::Image>()},
      {"sensor_msgs/msg/Imu", support<msg::Imu>()},
      {"sensor_msgs/msg/PointCloud2", support<msg::PointCloud2>()},
      {"stereo_msgs/msg/DisparityImage", support<msg::DisparityImage>()},
      {"tf2_msgs/msg/TFMessage", support<msg::TFMessage>()},
  };
  return m;
}

const Support& find(const std::string& ros_type) {
  const auto it = table().find(ros_type);
  if (it == table().end()) throw std::invalid_argument("type '" + ros_type + "' has no type support here");
  return it->second;
}

}  // namespace

std::unique_ptr<SubscriptionBase> create_raw_subscription(Context& ctx, const std::string& ros_type,
                                                          const std::string& topic, const std::string& role,
                                                          RawCallback cb) {
  return find(ros_type).subscribe(ctx, topic, role, std::move(cb));
}

std::unique_ptr<RawPublisher> create_raw_publisher(Context& ctx, const std::string& ros_type,
                                                   const std::string& topic, const std::string& role) {
  return find(ros_type).advertise(ctx, topic, role);
}

std::vector<std::string> raw_topic_types() {
  std::vector<std::string> out;
  for (const auto& kv : table()) out.push_back(kv.first);
  return out;
}

const std::set<std::string>& default_large_types() {
  static const std::set<std::string> s = {"flexstereo_msgs/msg/StereoImagePair", "sensor_msgs/msg/Image",
                                          "sensor_msgs/msg/CompressedImage", "sensor_msgs/msg/PointCloud2",
                                          "stereo_msgs/msg/DisparityImage"};
  return s;
}

bool has_raw_type_support(const std::string& ros_type) { return table().count(ros_type) > 0; }

std::string ros_type_from_dds(const std::string& dds_type) {
  // pkg::msg::dds_::Name_  (also srv/action interfaces: pkg::srv::dds_::Name_Request_)
  const std::string dds = "::dds_::";
  const auto d = dds_type.find(dds);
  if (d == std::string::npos || dds_type.size() < d + dds.size() + 2 || dds_type.back() != '_') return "";
  const auto first = dds_type.find("::");
  if (first == d) return "";
  const std::string pkg = dds_type.substr(0, first);
  const std::string kind = dds_type.substr(first + 2, d - first - 2);
  const std::string name = dds_type.substr(d + dds.size(), dds_type.size() - d - dds.size() - 1);
  if (pkg.empty() || kind.empty() || kind.find("::") != std::string::npos || name.find("::") != std::string::npos)
    return "";
  return pkg + "/" + kind + "/" + name;
}

}  // namespace flexstereo::core

// The link QoS as Fast DDS parsed it (bringup/qos/telemetry_qos.xml, secure_qos.xml) and the launch
// files that load them through `qos_overlays`. No participant is created: no network, no root (the
// network suite is deploy_suite).
#include <gtest/gtest.h>

#include <fastrtps/attributes/ParticipantAttributes.h>
#include <fastrtps/attributes/PublisherAttributes.h>
#include <fastrtps/xmlparser/XMLProfileManager.h>

#include <fstream>

#include "flexstereo/core/component.hpp"
#include "flexstereo/core/launch.hpp"
#include "flexstereo/core/qos.hpp"

namespace core = flexstereo::core;
namespace xml = eprosima::fastrtps::xmlparser;

namespace {
const std::string kBringup = std::string(FLEXSTEREO_SOURCE_DIR) + "/bringup/";

core::QosLibrary& link_library() {
  static core::QosLibrary q = [] {
    core::QosLibrary l;
    for (const char* f : {"flexstereo_qos.xml", "telemetry_qos.xml", "secure_qos.xml"}) l.load(kBringup + "qos/" + f);
    return l;
  }();
  return q;
}

eprosima::fastrtps::PublisherAttributes writer(const std::string& profile) {
  link_library();
  eprosima::fastrtps::PublisherAttributes a;
  EXPECT_EQ(xml::XMLProfileManager::fillPublisherAttributes(profile, a, false), xml::XMLP_ret::XML_OK) << profile;
  return a;
}

eprosima::fastrtps::ParticipantAttributes participant(const std::string& profile) {
  link_library();
  eprosima::fastrtps::ParticipantAttributes a;
  EXPECT_EQ(xml::XMLProfileManager::fillParticipantAttributes(profile, a, false), xml::XMLP_ret::XML_OK) << profile;
  return a;
}

std::string property(const eprosima::fastrtps::ParticipantAttributes& a, const std::string& name) {
  for (const auto& p : a.rtps.properties.properties()) {
    if (p.name() == name) return p.value();
  }
  return "";
}
}  // namespace

TEST(LinkProfiles, RolesAndParticipantsExist) {
  auto& q = link_library();
  for (const char* role : {"telemetry_state", "telemetry_preview"}) {
    EXPECT_NO_THROW(q.check_role(role, true)) << role;
    EXPECT_NO_THROW(q.check_role(role, false)) << role;
  }
  for (const char* p : {"flexstereo_link", "flexstereo_ground", "flexstereo_link_secure", "flexstereo_ground_secure"})
    EXPECT_TRUE(q.has_participant_profile(p)) << p;
}

TEST(LinkProfiles, PreviewsAsyncAndRateCappedEstimatesRepairFast) {
  const auto preview = writer("telemetry_preview");
  EXPECT_EQ(preview.qos.m_publishMode.kind, eprosima::fastdds::dds::ASYNCHRONOUS_PUBLISH_MODE);
  EXPECT_EQ(preview.throughputController.bytesPerPeriod, 20000u);  // 1 MB/s
  EXPECT_EQ(preview.throughputController.periodMillisecs, 20u);
  const auto state = writer("telemetry_state");
  EXPECT_EQ(state.qos.m_reliability.kind, eprosima::fastdds::dds::RELIABLE_RELIABILITY_QOS);
  EXPECT_EQ(state.qos.m_publishMode.kind, eprosima::fastdds::dds::SYNCHRONOUS_PUBLISH_MODE);
  EXPECT_EQ(state.times.heartbeatPeriod.to_ns(), 20'000'000);
}

TEST(LinkProfiles, LinkParticipantsReannounceTwiceASecond) {
  for (const char* p : {"flexstereo_link", "flexstereo_ground", "flexstereo_link_secure", "flexstereo_ground_secure"}) {
    const auto a = participant(p);
    EXPECT_EQ(a.rtps.builtin.discovery_config.leaseDuration_announcementperiod.to_ns(), 500'000'000) << p;
    EXPECT_FALSE(a.rtps.useBuiltinTransports) << p;
  }
  EXPECT_EQ(participant("flexstereo_link").rtps.userTransports.size(), 2u);    // SHM + link UDP
  EXPECT_EQ(participant("flexstereo_ground").rtps.userTransports.size(), 1u);  // link UDP
}

TEST(LinkProfiles, SecureProfilesNameTheirOwnIdentity) {
  for (const std::string id : {"onboard", "ground"}) {
    const auto a = participant(id == "onboard" ? "flexstereo_link_secure" : "flexstereo_ground_secure");
    EXPECT_EQ(property(a, "dds.sec.auth.plugin"), "builtin.PKI-DH");
    EXPECT_EQ(property(a, "dds.sec.access.plugin"), "builtin.Access-Permissions");
    EXPECT_EQ(property(a, "dds.sec.crypto.plugin"), "builtin.AES-GCM-GMAC");
    EXPECT_EQ(property(a, "dds.sec.auth.builtin.PKI-DH.identity_certificate"),
              "file:///etc/flexstereo/security/" + id + ".cert.pem");
    EXPECT_EQ(property(a, "dds.sec.access.builtin.Access-Permissions.permissions"),
              "file:///etc/flexstereo/security/" + id + ".permissions.p7s");
  }
}

// LaunchSpec::load only checks that component types exist; the real ones live in the stage libraries.
class Stub : public core::Component {
 public:
  using Component::Component;
};

TEST(LinkProfiles, LaunchFilesLoadTheOverlays) {
  for (const char* t : {"live_sim", "prior_publisher", "vision_pose", "baseline_filter", "stereo_depth", "mcap_recorder",
                        "foxglove_bridge"}) {
    if (!core::ComponentRegistry::instance().has(t)) core::register_component<Stub>(t, "stub");
  }
  const std::map<std::string, std::string> args{{"prior", "/p.yaml"}, {"sensor", "/s.yaml"}, {"out", "/o.mcap"}};
  for (const char* f : {"onboard.yaml", "ground.yaml"}) {
    const auto spec = core::LaunchSpec::load(kBringup + f, args);
    ASSERT_EQ(spec.qos_overlays.size(), 2u) << f;
    EXPECT_EQ(spec.qos_overlays[0], kBringup + "qos/telemetry_qos.xml");
    EXPECT_EQ(spec.topic_roles.at("/flexstereo/depth/preview/compressed"), "telemetry_preview");
  }
  EXPECT_EQ(core::LaunchSpec::load(kBringup + "onboard.yaml", args).participant_profile, "flexstereo_link");
  // Secure boot: onboard participants meet one new peer at a time (docs/deployment.md).
  EXPECT_GE(core::LaunchSpec::load(kBringup + "onboard.yaml", args).start_interval_s, 0.3);
  auto secure = args;
  secure["participant"] = "flexstereo_ground_secure";
  EXPECT_EQ(core::LaunchSpec::load(kBringup + "ground.yaml", secure).participant_profile, "flexstereo_ground_secure");
}

TEST(LinkProfiles, OverlaysMustBeAList) {
  const std::string path = ::testing::TempDir() + "overlay_scalar.yaml";
  std::ofstream(path) << "qos: a.xml\nqos_overlays: b.xml\nprocesses: [{name: p, components: [{type: live_sim}]}]\n";
  try {
    core::LaunchSpec::load(path);
    FAIL() << "a scalar qos_overlays was accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("qos_overlays"), std::string::npos) << e.what();
  }
}

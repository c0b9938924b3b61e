// flexstereo_monitor statistics, rendering and the health verdict with known inputs (no DDS).
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fastdds/rtps/common/SerializedPayload.h>

#include "flexstereo/monitor/health.hpp"
#include "flexstereo/monitor/stats.hpp"
#include "sensor_msgs/msg/dds_/Imu_PubSubTypes.h"

using namespace flexstereo;
using namespace flexstereo::monitor;

namespace {
constexpr int64_t kT0 = 1'700'000'000'000'000'000;
constexpr int64_t kMs = 1'000'000;

BaselinePrior wing_prior() {
  BaselinePrior p;
  p.T_mu = Pose(quat_from_rpy(Vec3(-0.51 * M_PI / 180, 0, 0)), Vec3(-8.7e-6, -3.0, 0.0134));
  p.sigma << 1.9 * M_PI / 180, 7.1e-3 * M_PI / 180, 1.3e-2 * M_PI / 180, 0.27e-3, 3.0e-3, 50.5e-3;
  return p;
}
}  // namespace

TEST(TopicStats, RateOverSlidingWindow) {
  TopicStats s(StatsOptions{2.0, 1000});
  for (int i = 0; i <= 300; ++i) s.add(kT0 + i * 10 * kMs - kMs, kT0 + i * 10 * kMs);  // 100 Hz for 3 s
  const int64_t last = kT0 + 300 * 10 * kMs;
  EXPECT_NEAR(s.rate_hz(last), 100.0, 1e-9);
  EXPECT_EQ(s.count(), 301u);
  // 20 Hz afterwards: the window forgets the 100 Hz part.
  for (int i = 1; i <= 60; ++i) s.add(0, last + i * 50 * kMs);
  EXPECT_NEAR(s.rate_hz(last + 60 * 50 * kMs), 20.0, 1e-9);
  EXPECT_EQ(s.rate_hz(last + 60 * 50 * kMs + 2100 * kMs), 0.0);  // silent for longer than the window
}

TEST(TopicStats, LatencyPercentilesAndDrops) {
  TopicStats s(StatsOptions{2.0, 100});
  for (int i = 1; i <= 150; ++i) {
    // transport latency i ms (only the last 100 kept: 51..150); header stamp 2·i ms before reception
    const int64_t rx = kT0 + i * kMs * 10;
    s.add(rx - i * kMs, rx, rx - 2 * i * kMs, i == 40 ? 3 : 0, uint64_t(i < 100 ? i : i + 5));
  }
  const Percentiles lat = s.transport_latency();
  EXPECT_EQ(lat.n, 100u);
  EXPECT_NEAR(lat.p50_ms, 100.5, 1e-9);       // median of 51..150
  EXPECT_NEAR(lat.p99_ms, 149.01, 1e-9);      // linear interpolation at 0.99·99
  EXPECT_NEAR(s.stamp_age().p50_ms, 201.0, 1e-9);
  EXPECT_EQ(s.lost(), 3u);
  EXPECT_EQ(s.seq_gaps(), 5u);                // 99 -> 105
  // Stamps far from the wall clock (simulated time) are not ages.
  TopicStats sim(StatsOptions{2.0, 100, 3600.0});
  sim.add(kT0 - kMs, kT0, int64_t(5'000'000'000));
  EXPECT_EQ(sim.stamp_age().n, 0u);
  EXPECT_EQ(sim.transport_latency().n, 1u);
}

TEST(TopicStats, ReplayedHistoryIsCountedButIsNoLatency) {
  // A latched sample written 100 s before the reader existed, then a live one 1 ms in transit.
  TopicStats s(StatsOptions{}, kT0);
  s.add(kT0 - 100'000 * kMs, kT0 + kMs, kT0 - 100'000 * kMs);
  s.add(kT0 + 5 * kMs, kT0 + 6 * kMs, kT0 + 5 * kMs);
  EXPECT_EQ(s.count(), 2u);
  EXPECT_EQ(s.historical(), 1u);
  EXPECT_EQ(s.transport_latency().n, 1u);
  EXPECT_NEAR(s.transport_latency().p50_ms, 1.0, 1e-9);
  EXPECT_EQ(s.stamp_age().n, 1u);
}

TEST(HeaderStamp, ReadsSerializedImu) {
  sensor_msgs::msg::dds_::Imu_ m;
  m.header().stamp().sec(1234);
  m.header().stamp().nanosec(567);
  sensor_msgs::msg::dds_::Imu_PubSubType ts;
  eprosima::fastrtps::rtps::SerializedPayload_t p(ts.getSerializedSizeProvider(&m)());
  ASSERT_TRUE(ts.serialize(&m, &p));
  EXPECT_EQ(header_stamp_ns(p.data, p.length), std::optional<int64_t>(1234 * 1'000'000'000ll + 567));
  EXPECT_FALSE(header_stamp_ns(p.data, 8).has_value());
  const uint8_t be[12] = {0, 0, 0, 0, 0, 0, 0, 2, 0, 0, 0, 9};  // CDR_BE: sec 2, nanosec 9
  EXPECT_EQ(header_stamp_ns(be, 12), std::optional<int64_t>(2'000'000'009));
  EXPECT_TRUE(starts_with_header("sensor_msgs/msg/Imu"));
  EXPECT_FALSE(starts_with_header("tf2_msgs/msg/TFMessage"));
}

TEST(Deviation, AgainstKnownPriorSigma) {
  const BaselinePrior prior = wing_prior();
  Vec6 sig_units;
  sig_units << 2.0, -0.5, 0.0, 1.0, 0.0, -3.0;  // deviation in units of σ
  const Vec6 delta = sig_units.cwiseProduct(prior.sigma);
  const Deviation d = deviation(prior, pose_perturb(prior.T_mu, delta));
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(d.in_sigma[i], sig_units[i], 1e-6) << i;
  EXPECT_NEAR(d.rot_deg[0], 2.0 * 1.9, 1e-6);      // 2σ of roll, σ = 1.9°
  EXPECT_NEAR(d.pos_mm[2], -3.0 * 50.5, 1e-6);     // −3σ of z, σ = 50.5 mm
  EXPECT_NEAR(d.max_abs_sigma, 3.0, 1e-6);
  const Deviation none = deviation(prior, prior.T_mu);
  EXPECT_NEAR(none.max_abs_sigma, 0.0, 1e-9);
}

TEST(Render, JsonAndText) {
  TopicStats st;
  for (int i = 0; i < 10; ++i) st.add(kT0 + i * 100 * kMs, kT0 + i * 100 * kMs + 2 * kMs);
  Snapshot s;
  s.now_ns = kT0 + 900 * kMs;
  s.topics.push_back(TopicRow{"/flexstereo/baseline", "flexstereo_msgs/msg/BaselineEstimate", 1, 0, true, false, "", &st});
  s.topics.push_back(TopicRow{"/flexstereo/stereo/pair", "flexstereo_msgs/msg/StereoImagePair", 1, 2, true, false,
                              "heavy type, --all subscribes", nullptr});
  s.prior = wing_prior();
  Vec6 d = Vec6::Zero();
  d[0] = s.prior->sigma[0];
  s.estimate_T_i1_i2 = pose_perturb(s.prior->T_mu, d);
  s.health = FilterHealth{0, "OK", "full", {"IMU1", "IMU2"}, 1.5, 0.05, 3.0, 0, 2, 0};
  s.obstacle = Obstacle{0, true, 87.5, 2.0, -1.0, 120.0, 0.8, 42};
  s.diagnostics["stereo_depth"] = DiagnosticEntry{1, "slow", 0};
  const auto j = nlohmann::json::parse(render_json(s));
  EXPECT_EQ(j["topics"][0]["topic"], "/flexstereo/baseline");
  EXPECT_NEAR(j["topics"][0]["rate_hz"].get<double>(), 10.0, 1e-9);
  EXPECT_NEAR(j["topics"][0]["latency_ms"]["p50"].get<double>(), 2.0, 1e-9);
  EXPECT_FALSE(j["topics"][1]["subscribed"].get<bool>());
  EXPECT_NEAR(j["deviation"]["in_sigma"][0].get<double>(), 1.0, 1e-6);
  EXPECT_NEAR(j["prior"]["sigma_pos_mm"][2].get<double>(), 50.5, 1e-9);
  EXPECT_EQ(j["filter"]["vision_rejected"], 2);
  EXPECT_EQ(j["obstacle"]["frame_seq"], 42);
  EXPECT_EQ(j["diagnostics"]["stereo_depth"]["level"], "WARN");
  const std::string text = render_text(s, false);
  EXPECT_NE(text.find("/flexstereo/baseline"), std::string::npos);
  EXPECT_NE(text.find("roll +1.900 deg (+1.0 sigma)"), std::string::npos) << text;
  EXPECT_NE(text.find("heavy type"), std::string::npos);
  EXPECT_NE(text.find("stereo_depth WARN: slow"), std::string::npos);
  EXPECT_EQ(text.find("\033["), std::string::npos);
  EXPECT_EQ(render_text(s, true).rfind("\033[H\033[2J", 0), 0u);
}

TEST(Health, RequiredComponentsMustReportAtMostWarn) {
  std::map<std::string, DiagnosticEntry> d;
  const HealthOptions o{{"/flexstereo/filter", "/flexstereo/depth"}, 1};
  HealthVerdict v = evaluate_health(d, o);
  EXPECT_FALSE(v.healthy);
  EXPECT_FALSE(v.complete);
  d["/flexstereo/filter"] = DiagnosticEntry{1, "no vision", kT0};
  d["/flexstereo/other"] = DiagnosticEntry{2, "broken", kT0};  // not required: ignored
  v = evaluate_health(d, o);
  EXPECT_FALSE(v.healthy);
  ASSERT_EQ(v.lines.size(), 2u);
  EXPECT_EQ(v.lines[1], "/flexstereo/depth silent");
  d["/flexstereo/depth"] = DiagnosticEntry{0, "ok", kT0};
  v = evaluate_health(d, o);
  EXPECT_TRUE(v.healthy);
  EXPECT_EQ(v.lines[0], "/flexstereo/filter WARN: no vision");
  d["/flexstereo/depth"] = DiagnosticEntry{3, "stale", kT0};
  EXPECT_FALSE(evaluate_health(d, o).healthy);
  EXPECT_TRUE(evaluate_health(d, o).complete);
  // No names given: every status heard counts, and silence is unhealthy.
  EXPECT_FALSE(evaluate_health({}, HealthOptions{}).healthy);
  EXPECT_FALSE(evaluate_health(d, HealthOptions{}).healthy);
  EXPECT_TRUE(evaluate_health({{"/a", DiagnosticEntry{1, "", kT0}}}, HealthOptions{}).healthy);
  EXPECT_TRUE(evaluate_health({{"/a", DiagnosticEntry{0, "", kT0}}}, HealthOptions{{""}, 1}).healthy);  // "" names nothing
}

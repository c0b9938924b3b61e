// baseline_filter in its own process (`flexstereo launch`), fed over DDS by this test like two IMUs
// would: clean 200 Hz streams of a wing at rest with NaN/Inf, saturated, duplicated, backwards and
// forward-jumped samples mixed in, then one IMU silent. Asserts what reached /diagnostics (each fault
// named and counted) and that the published estimates stay at the true pose, with no reset.
#include <cmath>
#include <limits>

#include "flexstereo/core/convert.hpp"
#include "robust_util.hpp"

using namespace flexstereo;
using namespace flexstereo::robust;
using Clock = std::chrono::steady_clock;

TEST(BadImuOverDds, FilterNamesAndCountsEachFaultAndKeepsItsState) {
  const std::string dir = scratch("bad_imu");
  const std::string launch = dir + "/filter.yaml";
  std::ofstream(launch) << "qos: " << kSrc << "/bringup/qos/flexstereo_qos.xml\nprocesses:\n  - name: p\n"
                        << "    components:\n      - {type: baseline_filter, name: filter, parameters: {mode: imu_prior, "
                        << "ekf_file: " << kSrc << "/bringup/params/filter.yaml, prior: " << dir << "/prior.yaml, sensor: "
                        << dir << "/sensor.yaml, publish_rate_hz: 50, diagnostics_period_s: 0.1}}\n";
  auto participant = participant_on(test::test_domain(200, 15), "bad_imu_source");
  core::Context ctx("bad_imu_source", "/flexstereo", participant, ConfigNode());
  DiagLog diag(ctx);
  std::mutex m;
  std::vector<msg::BaselineEstimate> estimates;
  auto est = ctx.create_subscription<msg::BaselineEstimate>(
      "baseline", "state", [&](const msg::BaselineEstimate& e, const core::MessageInfo&) {
        std::lock_guard<std::mutex> lock(m);
        estimates.push_back(e);
      });
  auto imu1 = ctx.create_publisher<msg::Imu>("imu1", "sensor");
  auto imu2 = ctx.create_publisher<msg::Imu>("imu2", "sensor");
  Launched filter(launch, 14);
  ASSERT_TRUE(imu1->wait_for_matched(1, std::chrono::seconds(10)));
  ASSERT_TRUE(imu2->wait_for_matched(1, std::chrono::seconds(10)));

  // A wing at rest: both IMUs read gravity, no rotation (rig frames parallel at rest).
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  auto sample = [](int64_t t_ns, RigId rig) {
    ImuSample s;
    s.t_ns = t_ns;
    s.rig = rig;
    s.specific_force = Vec3(0.0, 0.0, 9.81);
    return s;
  };
  auto send = [&](const ImuSample& s) {
    (s.rig == RigId::kRig1 ? imu1 : imu2)->publish(core::to_imu_msg(s, s.rig == RigId::kRig1 ? "i1" : "i2"));
  };
  const int64_t dt_ns = 5'000'000, t0 = core::Context::now_ns();
  const auto wall0 = Clock::now();
  const int n = 900, silent_from = 600, silent_to = 720;  // 4.5 s; imu2 silent 0.6 s
  for (int k = 0; k < n; ++k) {
    std::this_thread::sleep_until(wall0 + std::chrono::nanoseconds(k * dt_ns));
    const int64_t t = t0 + k * dt_ns;
    send(sample(t, RigId::kRig1));
    if (k < silent_from || k >= silent_to) send(sample(t, RigId::kRig2));
    // One fault every 0.25 s, each with a fresh stamp between two good ones (except the stamp faults).
    ImuSample bad = sample(t + dt_ns / 2, RigId::kRig1);
    switch (k) {
      case 200: bad.omega.x() = nan; send(bad); break;
      case 250: bad.rig = RigId::kRig2; bad.specific_force.z() = inf; send(bad); break;
      case 300: bad.omega.z() = 1e3; send(bad); break;                       // 1000 rad/s: saturated
      case 350: send(sample(t, RigId::kRig1)); break;                        // duplicate stamp
      case 400: send(sample(t - 500'000'000, RigId::kRig2)); break;          // 0.5 s backwards
      case 450:
        for (int j = 1; j <= 3; ++j) send(sample(t + j * 5'000'000'000LL, RigId::kRig1));  // +5 s, +10 s, +15 s
        break;
      default: break;
    }
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(600));  // last diagnostics
  filter.join();
  ctx.stop();
  EXPECT_EQ(filter.rc, 0) << "the filter must survive bad input and stop cleanly on SIGTERM\n" << filter.out;

  // Counted: every fault sent (sensor QoS is best effort: exactly, unless DDS reported samples lost).
  const std::string node = "/flexstereo/filter";
  const bool lossless = diag.counter(node, "imu_lost_on_network") == 0;
  auto expect_count = [&](const std::string& key, uint64_t sent) {
    if (lossless) EXPECT_EQ(diag.counter(node, key), sent) << key;
    else EXPECT_LE(diag.counter(node, key), sent) << key;
  };
  expect_count("imu_rejected_nonfinite", 2);
  expect_count("imu_rejected_saturated", 1);
  expect_count("imu_rejected_duplicate", 1);
  expect_count("imu_rejected_out_of_order", 1);
  expect_count("imu_rejected_time_jump", 3);
  EXPECT_EQ(diag.counter(node, "imu_resyncs"), 0u);
  EXPECT_EQ(diag.counter(node, "resets"), 0u);
  EXPECT_GE(diag.counter(node, "imu2_silent_events"), 1u);
  EXPECT_GT(diag.counter(node, "imu_accepted"), static_cast<uint64_t>(n));

  // Named: each fault shows up as a warning whose message says what it was.
  const std::string warnings = diag.messages(node, 1);
  for (const char* what : {"NaN/Inf", "saturated", "duplicate", "out-of-order", "jumped forward", "imu2 silent"})
    EXPECT_NE(warnings.find(what), std::string::npos) << what << " not reported; warnings:\n" << warnings;

  // The good state is kept: every estimate finite and at the true (rest) pose, none a reset.
  std::lock_guard<std::mutex> lock(m);
  ASSERT_GT(estimates.size(), 100u);
  for (const auto& e : estimates) {
    const auto& p = e.pose_i1_i2().pose().position();
    const auto& q = e.pose_i1_i2().pose().orientation();
    ASSERT_TRUE(std::isfinite(p.x()) && std::isfinite(p.y()) && std::isfinite(p.z()) && std::isfinite(q.w()));
    EXPECT_NEAR(p.y(), -3.0, 0.01);
    EXPECT_NEAR(p.z(), 0.0134, 0.05);
    EXPECT_GT(std::abs(q.w()), std::cos(0.5 * 0.5 * M_PI / 180.0));  // within 0.5 deg
    EXPECT_NE(e.status(), 3) << "reset";
    EXPECT_EQ(e.resets(), 0u);
  }
  EXPECT_EQ(estimates.back().status(), 1) << "OK again once imu2 is back";
  std::filesystem::remove_all(dir);
}

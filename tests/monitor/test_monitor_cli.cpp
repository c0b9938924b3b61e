// `flexstereo monitor --json --duration 4` as a subprocess against a small pipeline source in this
// process (latched BaselinePrior, BaselineEstimate at 100 Hz with a known deviation, DepthSummary with a
// skipped frame, a WARN diagnostic): its JSON lists the topics with rates and the deviation in σ.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <fstream>
#include <thread>

#include "flexstereo/core/component.hpp"
#include "flexstereo/core/convert.hpp"
#include "flexstereo/core/messages.hpp"
#include "dds_participant.hpp"

using namespace flexstereo;
using namespace std::chrono_literals;

namespace {

const std::string kQos = test::bringup_qos_file();
const std::string kNs = "/flexstereo_mon_test";

std::string run(const std::string& cmd) {
  std::string out;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return out;
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  ::pclose(p);
  return out;
}

const nlohmann::json* find_topic(const nlohmann::json& j, const std::string& topic) {
  for (const auto& t : j["topics"])
    if (t["topic"] == topic) return &t;
  return nullptr;
}

}  // namespace

/// Publishes the source in this process and checks the last report of `flexstereo monitor --json`.
void check_monitor() {
  const int domain = test::test_domain(100, 100);
  test::export_domain(domain);
  auto participant = test::test_participant(domain, "monitor_test_source", kQos);
  core::Context ctx("source", kNs, participant, ConfigNode());
  auto prior_pub = ctx.create_publisher<msg::BaselinePrior>("prior", "latched");
  auto est_pub = ctx.create_publisher<msg::BaselineEstimate>("baseline", "state");
  auto sum_pub = ctx.create_publisher<msg::DepthSummary>("depth/summary", "state");
  auto diag_pub = ctx.create_publisher<msg::DiagnosticArray>("/diagnostics", "state");

  // The prior (σ as in the paper's wing) and an estimate 2σ off in roll and −1σ in z.
  const Pose T_mu(quat_from_rpy(Vec3(-0.51 * M_PI / 180, 0, 0)), Vec3(0, -3.0, 0.0134));
  const double sigma[6] = {1.9 * M_PI / 180, 7.1e-3 * M_PI / 180, 1.3e-2 * M_PI / 180, 0.27e-3, 3.0e-3, 50.5e-3};
  msg::BaselinePrior prior;
  prior.header().stamp(msg::to_time(core::Context::now_ns()));
  prior.parent_frame("i1");
  prior.child_frame("i2");
  prior.mean_i1_i2(core::to_transform_msg(T_mu));
  for (int i = 0; i < 3; ++i) {
    prior.sigma_rot_rad()[i] = sigma[i];
    prior.sigma_pos_m()[i] = sigma[3 + i];
  }
  prior.variance_inflation(1.1);
  prior.transform_i1_c1(core::to_transform_msg(Pose()));
  prior.transform_i2_c2(core::to_transform_msg(Pose()));
  ASSERT_TRUE(prior_pub->publish(prior));  // before the monitor exists: it must get it as a late joiner
  Eigen::Matrix<double, 6, 1> delta = Eigen::Matrix<double, 6, 1>::Zero();
  delta[0] = 2 * sigma[0];
  delta[5] = -1 * sigma[5];
  const Pose T = pose_perturb(T_mu, delta);

  std::atomic<bool> stop{false};
  std::atomic<int64_t> est_sent{0};
  std::atomic<int64_t> t_first{0}, t_last{0};
  std::thread source([&] {
    uint32_t frame = 0;
    for (int k = 0; !stop; ++k) {
      const int64_t now = core::Context::now_ns();
      msg::BaselineEstimate e;
      e.header().stamp(msg::to_time(now));
      e.header().frame_id("c1");
      e.pose_i1_i2().pose(core::to_pose_msg(T));
      e.status(1);
      e.sources(1 | 2);
      e.mode("full");
      e.vision_rejected(3);
      est_pub->publish(e);
      if (est_sent++ == 0) t_first = now;
      t_last = now;
      if (k % 10 == 0) {  // 10 Hz summary; every fifth frame number never leaves (visible sequence gaps)
        frame += frame % 5 == 3 ? 2 : 1;
        msg::DepthSummary s;
        s.header().stamp(msg::to_time(now));
        s.valid(true);
        s.nearest_depth_m(87.5f);
        s.frame_seq(frame);
        sum_pub->publish(s);
        msg::DiagnosticArray d;
        d.header().stamp(msg::to_time(now));
        diagnostic_msgs::msg::dds_::DiagnosticStatus_ st;
        st.level(1);
        st.name("source/stereo_depth");
        st.message("slow");
        d.status().push_back(st);
        diag_pub->publish(d);
      }
      std::this_thread::sleep_for(10ms);  // 100 Hz nominal; the real rate is measured below
    }
  });

  const std::string err_file = ::testing::TempDir() + "monitor_stderr_" + std::to_string(::getpid()) + ".txt";
  const std::string out = run(std::string(FLEXSTEREO_BIN) + " monitor --json --duration 4 --namespace " + kNs +
                              " --qos " + kQos + " 2>" + err_file);
  std::ifstream err_in(err_file);
  const std::string err((std::istreambuf_iterator<char>(err_in)), {});
  std::remove(err_file.c_str());
  const int64_t sent = est_sent, span_ns = t_last - t_first;
  stop = true;
  source.join();

  // The last line is the final report (one JSON object per period). 4 s, not 2: multicast discovery of a
  // late joiner took up to ~2 s here on a loaded machine (Fast DDS's periodic announcement), and the last
  // report should still cover a full 2 s rate window.
  const auto last_nl = out.find_last_of('\n', out.size() - 2);
  const std::string last = out.substr(last_nl == std::string::npos ? 0 : last_nl + 1);
  nlohmann::json j;
  ASSERT_NO_THROW(j = nlohmann::json::parse(last)) << out << err;

  const auto* est = find_topic(j, kNs + "/baseline");
  ASSERT_NE(est, nullptr) << "domain " << domain << "\n" << out << err;
  EXPECT_EQ((*est)["type"], "flexstereo_msgs/msg/BaselineEstimate");
  EXPECT_TRUE((*est)["subscribed"].get<bool>());
  const double sent_hz = double(sent - 1) / (double(span_ns) * 1e-9);  // what the source achieved
  EXPECT_NEAR((*est)["rate_hz"].get<double>(), sent_hz, 0.15 * sent_hz) << last;
  EXPECT_GT((*est)["latency_ms"]["n"].get<int>(), 0);

  const auto* pr = find_topic(j, kNs + "/prior");
  ASSERT_NE(pr, nullptr);
  EXPECT_TRUE((*pr)["transient_local"].get<bool>());
  EXPECT_EQ((*pr)["count"], 1);  // the latched sample, received as a late joiner
  EXPECT_EQ((*pr)["historical"], 1);
  EXPECT_EQ((*pr)["latency_ms"]["n"], 0) << "a replayed sample's age is not a latency";

  const auto* sum = find_topic(j, kNs + "/depth/summary");
  ASSERT_NE(sum, nullptr);
  EXPECT_GE((*sum)["seq_gaps"].get<int>(), 1) << last;

  ASSERT_TRUE(j.contains("deviation")) << last;
  const double want[6] = {2, 0, 0, 0, 0, -1};
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(j["deviation"]["in_sigma"][i].get<double>(), want[i], 1e-6) << i;
  EXPECT_NEAR(j["deviation"]["rot_deg"][0].get<double>(), 3.8, 1e-6);
  EXPECT_NEAR(j["deviation"]["pos_mm"][2].get<double>(), -50.5, 1e-6);
  EXPECT_EQ(j["filter"]["status"], "OK");
  EXPECT_EQ(j["filter"]["vision_rejected"], 3);
  EXPECT_NEAR(j["obstacle"]["nearest_depth_m"].get<double>(), 87.5, 1e-6);
  EXPECT_EQ(j["diagnostics"]["source/stereo_depth"]["level"], "WARN");
}

TEST(MonitorCli, ReportsTopicsRatesAndDeviation) { check_monitor(); }

// No multicast discovery: a Discovery Server; the source is a plain client (ROS_DISCOVERY_SERVER), the
// monitor must still see every topic (it joins as a SUPER_CLIENT).
TEST(MonitorCli, WorksThroughDiscoveryServer) {
  const std::string port = std::to_string(20000 + ::getpid() % 20000);
  const pid_t server = ::fork();
  if (server == 0) {
    ::execlp("fast-discovery-server", "fast-discovery-server", "-i", "0", "-l", "127.0.0.1", "-p", port.c_str(),
             static_cast<char*>(nullptr));
    ::_exit(127);
  }
  ASSERT_GT(server, 0);
  std::this_thread::sleep_for(300ms);
  int status = 0;
  ASSERT_EQ(::waitpid(server, &status, WNOHANG), 0) << "fast-discovery-server (fastdds-tools) did not start";
  ::setenv("ROS_DISCOVERY_SERVER", ("127.0.0.1:" + port).c_str(), 1);
  check_monitor();
  ::unsetenv("ROS_DISCOVERY_SERVER");
  ::kill(server, SIGTERM);
  ::waitpid(server, &status, 0);
}

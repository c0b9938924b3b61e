// The whole product on a short simulated flight: `flexstereo sim`, `calib`, then the eval pipeline
// launched as separate processes over DDS while this test listens on the depth topics like a ground
// station would. Asserts what reached the wire, then scores the pipeline's own MCAP recording with
// `flexstereo eval --mcap` (estimates, covariances, the published depth maps).
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <future>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "flexstereo/core/component.hpp"
#include "flexstereo/core/convert.hpp"
#include "flexstereo/core/messages.hpp"
#include "flexstereo/dataset/dataset.hpp"
#include "dds_participant.hpp"
#include "euroc_export.hpp"
#include "viewer_configs.hpp"

namespace fs = std::filesystem;
using namespace flexstereo;

namespace {

const std::string kBin = FLEXSTEREO_BIN;
const std::string kSrc = FLEXSTEREO_SOURCE_DIR;

int run(const std::string& cmd, std::string* output = nullptr) {
  const std::string log = ::testing::TempDir() + "cmd_" + std::to_string(::getpid()) + ".log";
  const int rc = std::system((cmd + " >" + log + " 2>&1").c_str());
  std::ifstream f(log);
  std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  if (output) *output = text;
  if (rc != 0) std::cerr << "command failed: " << cmd << "\n" << text << std::endl;
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : 128;
}

class Pipeline : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = ::testing::TempDir() + "flexstereo_it_" + std::to_string(::getpid());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    ASSERT_EQ(run(kBin + " sim --out " + dir_ + "/dataset --duration 4 --seed 3"), 0);
    ASSERT_EQ(run(kBin + " sim --out " + dir_ + "/calibration --duration 60 --seed 11 --no-images"), 0);
    ASSERT_EQ(run(kBin + " calib --dataset " + dir_ + "/calibration --out " + dir_ + "/prior.yaml"), 0);
  }
  // Each run holds ~300 MB of flights; set FLEXSTEREO_KEEP_TEST_DIRS=1 to look at them afterwards.
  static void TearDownTestSuite() {
    if (!std::getenv("FLEXSTEREO_KEEP_TEST_DIRS")) fs::remove_all(dir_);
  }
  static std::string dir_;
};
std::string Pipeline::dir_;

/// A participant in this process on `domain` (bringup QoS), like a ground station's; child processes
/// started afterwards join the same domain through ROS_DOMAIN_ID.
std::shared_ptr<core::Participant> listener_on(int domain) {
  test::export_domain(domain);
  return test::test_participant(domain, "integration_listener");
}

/// estimates/<config>_T_i1_i2.csv of an evaluation: stamp -> pose.
std::map<int64_t, Pose> read_estimates(const std::string& path) {
  std::ifstream f(path);
  std::string line;
  std::getline(f, line);  // header
  std::map<int64_t, Pose> out;
  while (std::getline(f, line)) {
    std::istringstream in(line);
    std::string v[8];
    for (auto& x : v) std::getline(in, x, ',');
    const Pose T(Quat(std::stod(v[4]), std::stod(v[5]), std::stod(v[6]), std::stod(v[7])),
                 Vec3(std::stod(v[1]), std::stod(v[2]), std::stod(v[3])));
    out[std::stoll(v[0])] = T;
  }
  return out;
}

/// Listens like rviz2/Foxglove with fixed frame base_link: /tf and /tf_static, the depth image's
/// camera_info, the rectified views (subscribing is what makes the depth stage publish them), /clock.
struct RosView {
  std::mutex m;
  std::map<std::string, std::set<std::string>> parents;  // child -> every parent it was given
  std::set<std::string> static_children, dynamic_children;
  std::set<std::string> data_frames;                     // frame_ids the data topics carried
  int rect_left = 0, rect_right_info = 0, depth_info = 0;
  double rect_tx_over_f = 0.0;  // -P[3]/P[0] of the right rectified camera_info: the baseline [m]
  std::vector<int64_t> clock_ns;
  std::map<std::string, std::set<std::string>> graph;  // ROS topic -> ROS types of its remote writers
  core::Participant* participant = nullptr;

  void snapshot_graph() {  // caller holds m
    for (const auto& e : participant->topic_graph().endpoints())
      if (e.writer && !e.local && !e.ros_topic.empty()) graph[e.ros_topic].insert(e.ros_type);
  }

  std::vector<std::shared_ptr<void>> subscribe(core::Context& ctx) {
    participant = &ctx.participant();
    auto edges = [this](bool is_static) {
      return [this, is_static](const msg::TFMessage& tf, const core::MessageInfo&) {
        std::lock_guard<std::mutex> l(m);
        for (const auto& t : tf.transforms()) {
          parents[t.child_frame_id()].insert(t.header().frame_id());
          (is_static ? static_children : dynamic_children).insert(t.child_frame_id());
        }
      };
    };
    std::vector<std::shared_ptr<void>> subs;
    subs.emplace_back(ctx.create_subscription<msg::TFMessage>("/tf", "state", edges(false)));
    subs.emplace_back(ctx.create_subscription<msg::TFMessage>("/tf_static", "latched", edges(true)));
    subs.emplace_back(ctx.create_subscription<msg::CameraInfo>(
        "depth/camera_info", "image", [this](const msg::CameraInfo& i, const core::MessageInfo&) {
          std::lock_guard<std::mutex> l(m);
          data_frames.insert(i.header().frame_id());
          if (++depth_info % 5 == 1) snapshot_graph();  // every stage is up once depth flows
        }));
    subs.emplace_back(ctx.create_subscription<msg::Image>(
        "depth/left/image_rect", "image", [this](const msg::Image& i, const core::MessageInfo&) {
          std::lock_guard<std::mutex> l(m);
          data_frames.insert(i.header().frame_id());
          ++rect_left;
        }));
    subs.emplace_back(ctx.create_subscription<msg::CameraInfo>(
        "depth/right/camera_info", "image", [this](const msg::CameraInfo& i, const core::MessageInfo&) {
          std::lock_guard<std::mutex> l(m);
          data_frames.insert(i.header().frame_id());
          rect_tx_over_f = -i.p()[3] / i.p()[0];
          ++rect_right_info;
        }));
    subs.emplace_back(ctx.create_subscription<msg::DisparityImage>(
        "depth/disparity", "image", [this](const msg::DisparityImage& d, const core::MessageInfo&) {
          std::lock_guard<std::mutex> l(m);
          data_frames.insert(d.header().frame_id());
        }));
    subs.emplace_back(ctx.create_subscription<msg::Clock>("/clock", "clock", [this](const msg::Clock& c, const core::MessageInfo&) {
      std::lock_guard<std::mutex> l(m);
      clock_ns.push_back(msg::to_ns(c.clock()));
    }));
    return subs;
  }

  void check(const dataset::Dataset& ds) {
    std::lock_guard<std::mutex> l(m);
    const std::string root = "flexstereo/base_link";
    // A tree: every frame has exactly one parent, and every frame reaches the root.
    for (const auto& [child, ps] : parents) EXPECT_EQ(ps.size(), 1u) << child << " has several parents";
    auto reaches_root = [&](std::string f) {
      for (int hops = 0; hops < 16; ++hops) {
        if (f == root) return true;
        const auto it = parents.find(f);
        if (it == parents.end()) return false;
        f = *it->second.begin();
      }
      return false;
    };
    const std::set<std::string> want_static = {"flexstereo/i1", "flexstereo/c1_optical_frame", "flexstereo/c2_optical_frame"};
    const std::set<std::string> want_dynamic = {"flexstereo/i2", "flexstereo/c1_rect", "flexstereo/c2_rect"};
    for (const auto& f : want_static) EXPECT_TRUE(static_children.count(f)) << f << " not on /tf_static";
    for (const auto& f : want_dynamic) EXPECT_TRUE(dynamic_children.count(f)) << f << " not on /tf";
    for (const auto& f : want_static) EXPECT_TRUE(reaches_root(f)) << f;
    for (const auto& f : want_dynamic) EXPECT_TRUE(reaches_root(f)) << f;
    for (const auto& f : data_frames) EXPECT_TRUE(reaches_root(f)) << "data in frame '" << f << "' outside the TF tree";
    EXPECT_GT(depth_info, 0);
    EXPECT_GT(rect_left, 0) << "a subscribed depth/left/image_rect must be published";
    ASSERT_GT(rect_right_info, 0);
    EXPECT_NEAR(rect_tx_over_f, ds.rig().T_i1_i2_nominal.p.norm(), 0.2) << "right P's Tx is -f * baseline";
    // /clock runs with the data: never backwards, within the flight's stamps.
    ASSERT_GT(clock_ns.size(), 10u);
    for (size_t i = 1; i < clock_ns.size(); ++i) ASSERT_GE(clock_ns[i], clock_ns[i - 1]);
    EXPECT_GE(clock_ns.front(), ds.imu1().front().t_ns - 1000000000LL);
    EXPECT_LE(clock_ns.back(), ds.frames().back().t_ns + 1000000000LL);
    for (const char* file : {"/bringup/viewers/foxglove_layout.json", "/bringup/viewers/flexstereo.rviz"}) {
      SCOPED_TRACE(file);
      const std::string path = kSrc + file;
      const test::ViewerRefs refs = path.size() > 5 && path.substr(path.size() - 5) == ".json" ? test::foxglove_layout_refs(path)
                                                                                                : test::rviz_refs(path);
      for (const auto& e : refs.errors) ADD_FAILURE() << e;
      for (const auto& f : refs.frames) EXPECT_TRUE(reaches_root(f)) << "the view follows '" << f << "', not in the TF tree";
      for (const auto& [topic, allowed] : refs.topics) {
        const auto it = graph.find(topic);
        if (it == graph.end()) {
          ADD_FAILURE() << topic << " is shown but nothing published it";
          continue;
        }
        bool ok = allowed.empty();
        for (const auto& t : it->second) ok = ok || allowed.count(t);
        EXPECT_TRUE(ok) << topic << " has type " << *it->second.begin() << ", which its panel does not draw";
      }
      for (const auto& p : refs.plot_paths) {
        std::string topic;
        for (const auto& [t, types] : graph)
          if (p.rfind(t + ".", 0) == 0 && t.size() > topic.size()) topic = t;
        if (topic.empty()) {
          ADD_FAILURE() << "plot path " << p << " names no published topic";
          continue;
        }
        std::string why;
        EXPECT_TRUE(test::numeric_path(*graph[topic].begin(), p.substr(topic.size()), why)) << p << ": " << why;
      }
    }
  }
};

}  // namespace

TEST_F(Pipeline, ComponentsOverDdsProduceDepthAndAccurateEstimates) {
  auto participant = listener_on(150 + ::getpid() % 50);  // apart from other test runs on this machine
  core::Context ctx("listener", "/flexstereo", participant, ConfigNode());
  std::atomic<int> depth_images{0}, summaries{0}, valid_summaries{0}, estimates{0};
  std::atomic<bool> depth_has_nan_not_zero{true};
  auto depth_sub =
      ctx.create_subscription<msg::Image>("depth/image", "image", [&](const msg::Image& m, const core::MessageInfo&) {
        const cv::Mat d = core::view_image_msg(m);
        int zeros = 0;
        for (int r = 0; r < d.rows; ++r)
          for (int c = 0; c < d.cols; ++c) zeros += d.at<float>(r, c) == 0.0f;
        if (zeros > 0 || m.encoding() != "32FC1") depth_has_nan_not_zero = false;
        ++depth_images;
      });
  auto sum_sub = ctx.create_subscription<msg::DepthSummary>("depth/summary", "state",
                                                            [&](const msg::DepthSummary& s, const core::MessageInfo&) {
                                                              ++summaries;
                                                              if (s.valid() && s.nearest_depth_m() > 1.0f)
                                                                ++valid_summaries;
                                                            });
  auto est_sub = ctx.create_subscription<msg::BaselineEstimate>(
      "baseline", "state", [&](const msg::BaselineEstimate& e, const core::MessageInfo&) {
        if (e.mode() == "full") ++estimates;
      });
  // What a ROS 2 viewer binds to: the TF tree, the camera topics, /clock.
  RosView view;
  auto tf_subs = view.subscribe(ctx);

  std::string out;
  const std::string mcap = dir_ + "/flight.mcap";
  const int rc = run(kBin + " launch " + kSrc + "/bringup/eval_pipeline.yaml --arg dataset=" + dir_ +
                         "/dataset --arg prior=" + dir_ + "/prior.yaml --arg out=" + mcap + " --arg rate=0.25 --arg points=true",
                     &out);
  ctx.stop();
  ASSERT_EQ(rc, 0) << out;

  const auto ds = dataset::Dataset::open(dir_ + "/dataset");
  const size_t frames = ds.frames().size();
  // Depth for most pairs reached the listener (best effort: a few may be lost, none should be garbage).
  // Played at quarter speed so a loaded CI machine (other tests beside it on 2 cores, five filters,
  // vision and depth) keeps up; real-time rates are the benchmarks' business.
  EXPECT_GE(depth_images.load(), static_cast<int>(frames / 2)) << out;
  EXPECT_TRUE(depth_has_nan_not_zero.load()) << "invalid depth must be NaN, never 0";
  EXPECT_GE(summaries.load(), static_cast<int>(frames / 2));
  EXPECT_GE(valid_summaries.load(), summaries.load() / 2);
  EXPECT_GT(estimates.load(), 100);

  // The recording of what flew, scored like the main job scores it.
  ASSERT_EQ(run(kBin + " eval --dataset " + dir_ + "/dataset --mcap " + mcap + " --out " + dir_ +
                "/eval --no-plots --frames-step 5"),
            0);
  std::ifstream mf(dir_ + "/eval/metrics.json");
  ASSERT_TRUE(mf.good());
  const nlohmann::json m = nlohmann::json::parse(mf);
  const auto& c = m.at("configs");
  for (const char* config : {"fixed", "visual_prior", "imu_prior", "full", "imu_only"}) {
    ASSERT_TRUE(c.contains(config)) << config << " missing from the recording";
    EXPECT_GT(c.at(config).at("num_estimates").get<int>(), 0) << config;
  }
  const double fixed = c.at("fixed").at("rmse_rot_deg")[0].get<double>();
  const double imu_prior = c.at("imu_prior").at("rmse_rot_deg")[0].get<double>();
  const double full = c.at("full").at("rmse_rot_deg")[0].get<double>();
  std::cout << "roll RMSE [deg]: fixed " << fixed << ", imu_prior " << imu_prior << ", full " << full << std::endl;
  // A 4 s flight includes the filter's initial transient; the accuracy floors are for whole flights.
  EXPECT_LT(imu_prior, 0.5 * fixed);
  EXPECT_LT(full, 0.5 * fixed);
  // The full filter's covariance is not wildly off (a 6-dof NEES far above 6 would mean overconfidence).
  EXPECT_LT(c.at("full").at("nees_mean").get<double>(), 30.0);
  // Its depth row is the component's own maps: most pairs, every one scored.
  const auto& depth = c.at("full").at("depth");
  EXPECT_TRUE(depth.at("published").get<bool>());
  EXPECT_GE(m.at("flown").at("depth_maps").get<int>(), static_cast<int>(frames / 2));
  // Every recorded map is scored, but for frames whose true-pose map has no valid pixel (all sky).
  EXPECT_GE(depth.at("frames").get<double>(), 0.9 * m.at("flown").at("depth_maps").get<double>());
  EXPECT_LT(depth.at("incomplete_mean").get<double>(), c.at("fixed").at("depth").at("incomplete_mean").get<double>());

  view.check(ds);

  // The offline run (the same components in one process, in lockstep, on the same flight, prior and
  // parameters; vision.yaml's fixed RANSAC seed makes vision a function of the pair): what flew must be
  // what the offline run computes, but for latency.
  ASSERT_EQ(run(kBin + " eval --dataset " + dir_ + "/dataset --prior " + dir_ + "/prior.yaml --out " + dir_ +
                "/offline --no-plots --frames-step 5"),
            0);
  const int64_t frame_period = ds.frames()[1].t_ns - ds.frames()[0].t_ns;
  for (const char* config : {"fixed", "imu_prior", "imu_only", "visual_prior", "full"}) {
    SCOPED_TRACE(config);
    const auto flown = read_estimates(dir_ + "/eval/estimates/" + config + "_T_i1_i2.csv");
    const auto offline = read_estimates(dir_ + "/offline/estimates/" + config + "_T_i1_i2.csv");
    ASSERT_EQ(flown.size(), offline.size());
    size_t equal = 0, at_pairs = 0, equal_at_pairs = 0;
    for (const auto& [t, T] : flown) {
      const auto it = offline.find(t);
      ASSERT_NE(it, offline.end()) << "estimate at " << t << " ns only in the DDS run";
      const bool same = pose_error(T, it->second).norm() < 1e-7;  // rad / m: the same arithmetic
      equal += same;
      if (t % frame_period == 0) {
        ++at_pairs;
        equal_at_pairs += same;
      }
    }
    std::cout << config << ": " << equal << " of " << flown.size() << " estimates identical, " << equal_at_pairs
              << " of " << at_pairs << " at the pair stamps" << std::endl;
    if (std::string(config) != "full") {
      // No vision, or vision applied at its own rate with no prediction in between: identical, but for
      // the live filter's two-IMU merge, which waits at most merge_timeout_s of data time for the slower
      // stream; under CPU load a stream can fall further behind, and its samples then arrive late.
      EXPECT_GE(equal, flown.size() * 95 / 100) << "of " << flown.size();
    } else {
      // The live filter publishes its prediction between a pair's stamp and the arrival of that pair's
      // vision (in lockstep, vision arrives before the next IMU sample), then replays exactly: estimates
      // at the pair stamps coincide, and most others do.
      EXPECT_GE(equal_at_pairs, at_pairs * 9 / 10) << "of " << at_pairs << " pair stamps";
      EXPECT_GE(equal, flown.size() / 2) << "of " << flown.size();
    }
  }
}

// The offline run is a function of the flight: two runs at once on one domain (each on its own
// intra-process-only participant) publish the same estimates and depth, every pair gets vision and a
// depth map, and the study engine (the libraries without DDS) computes the same estimates.
TEST_F(Pipeline, OfflineRunIsDeterministicIsolatedAndMatchesTheStudyEngine) {
  test::export_domain(150 + ::getpid() % 50);
  const std::string common = " eval --dataset " + dir_ + "/dataset --prior " + dir_ + "/prior.yaml --no-plots --frames-step 5";
  auto a = std::async(std::launch::async, [&] { return run(kBin + common + " --out " + dir_ + "/lockstep_a"); });
  auto b = std::async(std::launch::async, [&] { return run(kBin + common + " --out " + dir_ + "/lockstep_b"); });
  ASSERT_EQ(a.get(), 0);
  ASSERT_EQ(b.get(), 0);
  ASSERT_EQ(run(kBin + common + " --engine libraries --out " + dir_ + "/libraries"), 0);

  const size_t frames = dataset::Dataset::open(dir_ + "/dataset").frames().size();
  const auto metrics = [&](const std::string& d) {
    std::ifstream f(dir_ + "/" + d + "/metrics.json");
    return nlohmann::json::parse(f);
  };
  const nlohmann::json ma = metrics("lockstep_a"), mb = metrics("lockstep_b");
  EXPECT_EQ(ma.at("configs"), mb.at("configs")) << "two offline runs of one flight differ";
  EXPECT_EQ(ma.at("flown").at("vision_measurements").get<size_t>(), frames);
  EXPECT_EQ(ma.at("flown").at("depth_maps").get<size_t>(), frames) << "lockstep drops no pair";
  for (const char* config : {"fixed", "imu_prior", "imu_only", "visual_prior", "full"}) {
    SCOPED_TRACE(config);
    const auto ea = read_estimates(dir_ + "/lockstep_a/estimates/" + config + "_T_i1_i2.csv");
    const auto eb = read_estimates(dir_ + "/lockstep_b/estimates/" + config + "_T_i1_i2.csv");
    const auto el = read_estimates(dir_ + "/libraries/estimates/" + config + "_T_i1_i2.csv");
    ASSERT_EQ(ea.size(), eb.size());
    ASSERT_EQ(ea.size(), el.size());
    size_t same_ab = 0, same_al = 0;
    for (const auto& [t, T] : ea) {
      same_ab += eb.count(t) && pose_error(T, eb.at(t)).norm() == 0.0;
      // The same libraries in the same order: equal but for the last bits of the arithmetic.
      same_al += el.count(t) && pose_error(T, el.at(t)).norm() < 1e-9;
    }
    EXPECT_EQ(same_ab, ea.size());
    EXPECT_EQ(same_al, ea.size());
  }
}

// A real-sensor rig shape: both cameras share one IMU, the lens distorts, the recording is in the
// EuRoC/ASL layout. The shipped single-host launch file takes it as it is: the prior is the model of
// T_c1_c2 (`calib --frames T_c1_c2`), the filter's `auto` mode becomes visual_prior, and depth is
// computed through the lens. The cameras' true relative pose comes from the simulated source flight.
TEST_F(Pipeline, EurocRecordingOfAOneImuRigRunsThroughTheComponents) {
  const std::string src = dir_ + "/distorted", euroc = dir_ + "/euroc";
  ASSERT_EQ(run(kBin + " sim --out " + src + " --duration 3 --seed 5 --scenario " + kSrc +
                "/bringup/scenarios/camera_realism.yaml"),
            0);
  const auto flight = dataset::Dataset::open(src);
  ASSERT_TRUE(flight.rig().cam1.has_distortion());
  test::write_euroc_one_imu(flight, euroc);
  const auto rec = dataset::Dataset::open(euroc);
  ASSERT_TRUE(rec.is_euroc());
  ASSERT_EQ(rec.rig().imus, RigImus::kOne);
  const std::string prior = dir_ + "/prior_c1_c2.yaml";
  ASSERT_EQ(run(kBin + " calib --dataset " + dir_ + "/calibration --frames T_c1_c2 --out " + prior), 0);

  auto participant = listener_on(150 + (::getpid() + 17) % 50);
  core::Context ctx("listener", "/flexstereo", participant, ConfigNode());
  std::mutex mu;
  std::vector<std::pair<int64_t, Pose>> estimates;  // visual_prior's T_c1_c2 per stamp
  std::atomic<int> other_modes{0}, depth_images{0}, depth_with_pixels{0};
  auto est_sub = ctx.create_subscription<msg::BaselineEstimate>(
      "baseline", "state", [&](const msg::BaselineEstimate& e, const core::MessageInfo&) {
        if (e.mode() != "visual_prior") {
          ++other_modes;
          return;
        }
        std::lock_guard<std::mutex> lock(mu);
        estimates.emplace_back(msg::to_ns(e.header().stamp()), core::from_pose_msg(e.pose_c1_c2().pose()));
      });
  auto depth_sub =
      ctx.create_subscription<msg::Image>("depth/image", "image", [&](const msg::Image& m, const core::MessageInfo&) {
        const cv::Mat d = core::view_image_msg(m);
        int finite = 0;
        for (int r = 0; r < d.rows; ++r)
          for (int c = 0; c < d.cols; ++c) finite += std::isfinite(d.at<float>(r, c));
        if (finite > static_cast<int>(d.total() / 20)) ++depth_with_pixels;
        ++depth_images;
      });
  std::string out;
  const int rc = run(kBin + " launch " + kSrc + "/bringup/single_host.yaml --arg dataset=" + euroc + " --arg prior=" +
                         prior + " --arg rate=0.25",
                     &out);
  ctx.stop();
  ASSERT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("mode visual_prior for a rig of 1 IMUs"), std::string::npos) << out;
  EXPECT_EQ(other_modes.load(), 0);
  const size_t frames = rec.frames().size();
  EXPECT_GE(depth_images.load(), static_cast<int>(frames / 2)) << out;
  EXPECT_GE(depth_with_pixels.load(), depth_images.load() / 2);

  // Against the truth: the estimate beats the calibration mean (what a fixed baseline would use).
  const BaselinePrior model = BaselinePrior::load(prior);
  ASSERT_EQ(model.frames, PriorFrames::kC1C2);
  const auto rotation_error_deg = [](const Quat& a, const Quat& b) { return log_so3(a.conjugate() * b).norm() * 180.0 / M_PI; };
  std::vector<double> err_est, err_fixed;
  {
    std::lock_guard<std::mutex> lock(mu);
    for (const auto& [t, T] : estimates) {
      const auto& gt = flight.gt_T_c1_c2();
      const auto it = std::lower_bound(gt.begin(), gt.end(), t, [](const auto& s, int64_t x) { return s.t_ns < x; });
      if (it == gt.end() || it->t_ns != t) continue;
      err_est.push_back(rotation_error_deg(it->T.q, T.q));
      err_fixed.push_back(rotation_error_deg(it->T.q, model.T_mu.q));
    }
  }
  ASSERT_GE(err_est.size(), frames / 3) << "estimates at frame stamps";
  const auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  const double est = median(err_est), fixed = median(err_fixed);
  std::cout << "one-IMU EuRoC rig, median rotation error of T_c1_c2 [deg]: visual_prior " << est << ", calibration mean "
            << fixed << " (" << err_est.size() << " estimates)" << std::endl;
  EXPECT_LT(est, 0.5 * fixed);
}

TEST_F(Pipeline, BadLaunchFileFailsNamingTheKey) {
  const std::string path = dir_ + "/bad.yaml";
  std::ofstream(path) << "qos: " << kSrc << "/bringup/qos/flexstereo_qos.xml\nprocesses:\n"
                      << "  - name: p\n    components:\n      - type: baseline_filter\n"
                      << "        parameters: {mode: full, prior: " << dir_ << "/prior.yaml, sensor: " << dir_
                      << "/dataset/sensor.yaml, publish_rate_hz: -5}\n";
  std::string out;
  EXPECT_NE(run(kBin + " launch " + path, &out), 0);
  EXPECT_NE(out.find("publish_rate_hz"), std::string::npos) << out;
  EXPECT_NE(out.find("bad.yaml"), std::string::npos) << out;
}

// No flights needed: a test of its own, without the Pipeline fixture's simulated flights (45 s under ASan).
TEST(PipelineCli, ErrorsNameTheInput) {
  const std::string tmp = ::testing::TempDir();
  std::string out;
  EXPECT_NE(run(kBin + " calib --dataset /nonexistent/dir --out " + tmp + "x.yaml", &out), 0);
  EXPECT_NE(out.find("/nonexistent/dir"), std::string::npos) << out;
  EXPECT_NE(run(kBin + " launch " + tmp + "nonexistent.yaml", &out), 0);
  EXPECT_EQ(run(kBin + " --help", &out), 0);
  EXPECT_NE(out.find("launch"), std::string::npos);
}

TEST(LiveSim, PublishesImuPairsAndGroundTruthOverDds) {
  auto participant = listener_on(100 + ::getpid() % 50);
  core::Context ctx("listener", "/flexstereo", participant, ConfigNode());
  std::atomic<int> imu1{0}, imu2{0}, pairs{0}, truth{0};
  std::atomic<bool> gravity_up{true};
  auto s1 = ctx.create_subscription<msg::Imu>("imu1", "sensor", [&](const msg::Imu& m, const core::MessageInfo&) {
    ++imu1;
    if (m.linear_acceleration().z() < 5.0) gravity_up = false;  // specific force, gravity included, z up
  });
  auto s2 = ctx.create_subscription<msg::Imu>("imu2", "sensor", [&](const msg::Imu&, const core::MessageInfo&) { ++imu2; });
  auto sp = ctx.create_subscription<msg::StereoImagePair>(
      "stereo/pair", "image_pair", [&](const msg::StereoImagePair& m, const core::MessageInfo&) {
        if (m.left().width() == 720 && m.right().height() == 480 && m.left_info().k()[0] > 0) ++pairs;
      });
  auto st = ctx.create_subscription<msg::PoseWithCovarianceStamped>(
      "ground_truth/pose_i1_i2", "state", [&](const msg::PoseWithCovarianceStamped&, const core::MessageInfo&) { ++truth; });
  const std::string path = ::testing::TempDir() + "live_sim_" + std::to_string(::getpid()) + ".yaml";
  std::ofstream(path) << "qos: " << kSrc << "/bringup/qos/flexstereo_qos.xml\nprocesses:\n  - name: sim\n"
                      << "    components:\n      - type: live_sim\n        parameters: {duration_s: 1.0, rate: 0.25, "
                      << "min_subscribers: 1}\n";
  std::string out;
  ASSERT_EQ(run(kBin + " launch " + path, &out), 0) << out;
  ctx.stop();
  EXPECT_GE(imu1.load(), 150) << out;  // 200 Hz for 1 s, best effort on loopback
  EXPECT_GE(imu2.load(), 150);
  EXPECT_GE(pairs.load(), 15);         // 20 Hz for 1 s
  EXPECT_GE(truth.load(), 25);         // 50 Hz
  EXPECT_TRUE(gravity_up.load());
}

TEST_F(Pipeline, BadPairsGiveDiagnosticsNotCrashes) {
  auto participant = listener_on(150 + (::getpid() + 25) % 50);
  core::Context ctx("bad_input_source", "/flexstereo", participant, ConfigNode());
  std::mutex m;
  std::vector<std::string> errors;
  auto diag = ctx.create_subscription<msg::DiagnosticArray>(
      "/diagnostics", "state", [&](const msg::DiagnosticArray& a, const core::MessageInfo&) {
        std::lock_guard<std::mutex> lock(m);
        for (const auto& s : a.status())
          if (s.level() == 2) errors.push_back(s.name() + ": " + s.message());
      });
  auto pub = ctx.create_publisher<msg::StereoImagePair>("stereo/pair", "image_pair");

  const std::string path = dir_ + "/bad_input.yaml";
  std::ofstream(path) << "qos: " << kSrc << "/bringup/qos/flexstereo_qos.xml\nprocesses:\n  - name: p\n    components:\n"
                      << "      - {type: vision_pose, name: vision, parameters: {vision_file: " << kSrc
                      << "/bringup/params/vision.yaml, prior: " << dir_ << "/prior.yaml, sensor: " << dir_
                      << "/dataset/sensor.yaml}}\n"
                      << "      - {type: stereo_depth, name: depth, parameters: {depth_file: " << kSrc
                      << "/bringup/params/depth.yaml, prior: " << dir_ << "/prior.yaml, sensor: " << dir_
                      << "/dataset/sensor.yaml, fallback_to_prior: true, max_estimate_wait_s: 0.0}}\n";
  std::string out;
  int rc = -1;
  std::thread launcher([&] { rc = run("timeout --preserve-status -s TERM 12 " + kBin + " launch " + path, &out); });
  ASSERT_TRUE(pub->wait_for_matched(2, std::chrono::seconds(10)));

  const auto ds = dataset::Dataset::open(dir_ + "/dataset");
  const cv::Mat left = ds.load_left(0), right = ds.load_right(0);
  msg::StereoImagePair good;
  good.header().stamp(msg::to_time(ds.frames()[0].t_ns));
  good.left(core::to_image_msg(left, 0, "c1"));
  good.right(core::to_image_msg(right, 0, "c2"));
  good.left_info(core::to_camera_info_msg(ds.rig().cam1, 0, "c1"));
  good.right_info(core::to_camera_info_msg(ds.rig().cam2, 0, "c2"));
  msg::StereoImagePair truncated = good;
  truncated.right().data().resize(1000);
  msg::StereoImagePair wrong_encoding = good;
  wrong_encoding.left().encoding("yuv422");
  msg::StereoImagePair wrong_size = good;
  wrong_size.left(core::to_image_msg(cv::Mat(100, 100, CV_8UC1, cv::Scalar(7)), 0, "c1"));
  for (const auto* p : {&truncated, &wrong_encoding, &wrong_size, &good}) {
    pub->publish(*p);
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));  // diagnostics publish at 1 Hz
  launcher.join();
  ctx.stop();
  EXPECT_EQ(rc, 0) << "components must survive bad input and stop cleanly on SIGTERM\n" << out;
  std::lock_guard<std::mutex> lock(m);
  std::string all;
  for (const auto& e : errors) all += e + "\n";
  EXPECT_NE(all.find("/flexstereo/depth"), std::string::npos) << all;
  EXPECT_NE(all.find("/flexstereo/vision"), std::string::npos) << all;
}

// The viewer-config check itself finds what it is there to find (the pipeline test above relies on it).
TEST(ViewerConfigs, CheckerFindsBrokenReferences) {
  std::string why;
  EXPECT_TRUE(test::numeric_path("flexstereo_msgs/msg/BaselineEstimate", ".pose_i1_i2.pose.position.z", why)) << why;
  EXPECT_TRUE(test::numeric_path("flexstereo_msgs/msg/BaselineEstimate", ".pose_i1_i2.covariance[0]", why)) << why;
  EXPECT_FALSE(test::numeric_path("flexstereo_msgs/msg/BaselineEstimate", ".pose_i1_i2.pose.position.w", why));
  EXPECT_FALSE(test::numeric_path("flexstereo_msgs/msg/BaselineEstimate", ".pose_i1_i2.pose", why));
  EXPECT_FALSE(test::numeric_path("flexstereo_msgs/msg/BaselineEstimate", ".pose_i1_i2.covariance", why));
  const std::string bad = ::testing::TempDir() + "broken_layout.json";
  std::ofstream(bad) << R"({"configById": {"Plot!a": {"paths": []}, "Nonsense!b": {}},
    "layout": {"direction": "row", "first": "Plot!a", "second": "Image!missing"},
    "globalVariables": {}, "userNodes": {}})";
  const auto refs = test::foxglove_layout_refs(bad);
  // no playbackConfig, Image!missing unconfigured, Nonsense!b unknown and not in the layout
  EXPECT_EQ(refs.errors.size(), 4u);
  std::remove(bad.c_str());
}

// Real ROS 2 camera traffic into the product: a Cyclone DDS process (cyclone_camera.c, idlc types from
// the ROS 2 definitions) plays a stereo camera + IMU driver: sensor_msgs/Image + CameraInfo per camera
// (left bayer_rggb8 on reliable writers, right mono16 on best-effort writers, 0.3 ms behind, every 10th
// right frame lost) and sensor_msgs/Imu for both rigs, from a short rendered simulator flight
// (360x240 cameras, so rendering and the pipeline stay fast on a shared machine).
// `flexstereo launch bringup/ros_camera.yaml` (Fast DDS) must pair them into StereoImagePairs, count
// the lost frames on /diagnostics, and produce depth that agrees with the simulator's ground truth and
// covers nearly as much as the depth library given the same pairs and the true baseline.
#include <gtest/gtest.h>
#include <unistd.h>

#include <opencv2/core.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <iterator>
#include <mutex>
#include <thread>

#include "dds_participant.hpp"
#include "flexstereo/core/component.hpp"
#include "flexstereo/core/convert.hpp"
#include "flexstereo/core/messages.hpp"
#include "flexstereo/dataset/dataset.hpp"
#include "flexstereo/depth/stereo_depth.hpp"
#include "peer_process.hpp"

namespace fs = std::filesystem;
using namespace flexstereo;
using std::chrono::milliseconds;

namespace {

const std::string kBin = FLEXSTEREO_BIN;
const std::string kSrc = FLEXSTEREO_SOURCE_DIR;
constexpr int64_t kRightOffsetNs = 300000;  // the right camera exposes 0.3 ms after the left
constexpr int kDropRightEvery = 10;

int run(const std::string& cmd) {
  const int rc = std::system((cmd + " >/dev/null 2>&1").c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : 128;
}

void write_raw(const std::string& path, const cv::Mat& grey) {
  std::ofstream f(path, std::ios::binary);
  const cv::Mat c = grey.isContinuous() ? grey : grey.clone();
  f.write(reinterpret_cast<const char*>(c.data), static_cast<std::streamsize>(c.total()));
}

/// The driver's script: both cameras, every IMU sample and every frame, in time order.
void write_script(const dataset::Dataset& ds, const std::string& dir) {
  std::ofstream s(dir + "/script.txt");
  const PinholeCamera* cams[2] = {&ds.rig().cam1, &ds.rig().cam2};
  for (int c = 0; c < 2; ++c) {
    s << "camera " << c << " " << cams[c]->width << " " << cams[c]->height << " " << cams[c]->fx << " " << cams[c]->fy
      << " " << cams[c]->cx << " " << cams[c]->cy << "\n";
  }
  const auto imu = ds.imu_merged();
  size_t k = 0;
  s.precision(17);
  for (size_t i = 0; i < ds.frames().size(); ++i) {
    const int64_t t = ds.frames()[i].t_ns;
    for (; k < imu.size() && imu[k].t_ns <= t; ++k) {
      const ImuSample& m = imu[k];
      s << "imu " << m.t_ns << " " << (m.rig == RigId::kRig1 ? 1 : 2) << " " << m.omega.x() << " " << m.omega.y() << " "
        << m.omega.z() << " " << m.specific_force.x() << " " << m.specific_force.y() << " " << m.specific_force.z()
        << "\n";
    }
    const std::string l = dir + "/" + std::to_string(i) + "_l.raw", r = dir + "/" + std::to_string(i) + "_r.raw";
    write_raw(l, ds.load_left(i));
    write_raw(r, ds.load_right(i));
    s << "frame " << t << " " << l << " " << r << "\n";
  }
}

/// Coverage of the true surface and the median relative error of depth maps against the simulator's.
struct DepthScore {
  std::vector<double> rel_err;
  size_t truth_px = 0;
  void add(const cv::Mat& depth, const cv::Mat& gt) {
    for (int r = 0; r < gt.rows; ++r)
      for (int c = 0; c < gt.cols; ++c) {
        const float z = gt.at<float>(r, c), e = depth.at<float>(r, c);
        if (!std::isfinite(z)) continue;
        ++truth_px;
        if (std::isfinite(e)) rel_err.push_back(std::abs(e - z) / z);
      }
  }
  double coverage() const { return truth_px ? double(rel_err.size()) / double(truth_px) : 0.0; }
  double median() {
    if (rel_err.empty()) return NAN;
    std::nth_element(rel_err.begin(), rel_err.begin() + rel_err.size() / 2, rel_err.end());
    return rel_err[rel_err.size() / 2];
  }
};

struct Received {
  std::mutex m;
  std::vector<msg::StereoImagePair> pairs;
  std::map<int64_t, cv::Mat> depth;  // by stamp, own copies
  std::map<std::string, std::string> sync_diag;
  std::map<std::string, std::string> last_status;  // node -> "level message key=value ..." (for failures)
  int summaries = 0;
};

}  // namespace

TEST(SyncRosCamera, CycloneCameraDriverToPairsAndDepth) {
  const std::string dir = ::testing::TempDir() + "flexstereo_sync_" + std::to_string(::getpid());
  fs::remove_all(dir);
  fs::create_directories(dir + "/script");
  // A short rendered flight and a prior identified from a separate calibration flight.
  ASSERT_EQ(run(kBin + " sim --out " + dir + "/dataset --duration 1.5 --seed 100 --scenario " + SYNC_TEST_DIR +
                "/small_camera.yaml"),
            0);
  ASSERT_EQ(run(kBin + " sim --out " + dir + "/calibration --duration 60 --seed 101 --no-images"), 0);
  ASSERT_EQ(run(kBin + " calib --dataset " + dir + "/calibration --out " + dir + "/prior.yaml"), 0);
  const auto ds = dataset::Dataset::open(dir + "/dataset");
  const size_t frames = ds.frames().size();
  ASSERT_GE(frames, 30u);
  write_script(ds, dir + "/script");

  const int domain = test::test_domain(200, 32);
  test::export_domain(domain);
  auto qos = test::load_qos();
  qos->load(std::string(SYNC_TEST_DIR) + "/qos_cyclone_loopback.xml");
  core::ParticipantOptions po;
  po.domain_id = domain;
  po.name = "sync_listener";
  po.participant_profile = "sync_loopback_participant";
  auto participant = std::make_shared<core::Participant>(po, qos);
  core::Context ctx("listener", "/flexstereo", participant, ConfigNode());
  Received rx;
  auto pair_sub = ctx.create_subscription<msg::StereoImagePair>(
      "stereo/pair", "image_pair", [&](const msg::StereoImagePair& m, const core::MessageInfo&) {
        std::lock_guard<std::mutex> lk(rx.m);
        rx.pairs.push_back(m);
      });
  auto depth_sub = ctx.create_subscription<msg::Image>("depth/image", "image", [&](const msg::Image& m,
                                                                                   const core::MessageInfo&) {
    std::lock_guard<std::mutex> lk(rx.m);
    rx.depth[msg::to_ns(m.header().stamp())] = core::view_image_msg(m).clone();
  });
  auto diag_sub = ctx.create_subscription<msg::DiagnosticArray>(
      "/diagnostics", "state", [&](const msg::DiagnosticArray& a, const core::MessageInfo&) {
        for (const auto& st : a.status()) {
          std::lock_guard<std::mutex> lk(rx.m);
          std::string text = std::to_string(st.level()) + " " + st.message();
          for (const auto& kv : st.values()) text += " " + kv.key() + "=" + kv.value();
          rx.last_status[st.name()] = text;
          if (st.name() != "/flexstereo/sync") continue;
          for (const auto& kv : st.values()) rx.sync_diag[kv.key()] = kv.value();
        }
      });

  auto summary_sub = ctx.create_subscription<msg::DepthSummary>(
      "depth/summary", "state", [&](const msg::DepthSummary&, const core::MessageInfo&) {
        std::lock_guard<std::mutex> lk(rx.m);
        ++rx.summaries;
      });

  const auto t_start = std::chrono::steady_clock::now();
  // The launcher's log goes to a file (a pipe nobody drains would block it).
  const std::string log = dir + "/launch.log";
  msgs_test::PeerProcess pipeline({"/bin/sh", "-c",
                                   "exec " + kBin + " launch " + kSrc + "/bringup/ros_camera.yaml --single-process" +
                                       " --arg prior=" + dir + "/prior.yaml --arg sensor=" + dir +
                                       "/dataset/sensor.yaml --arg qos_overlays=[" + SYNC_TEST_DIR +
                                       "/qos_cyclone_loopback.xml] --arg participant=sync_loopback_participant >" +
                                       log + " 2>&1"});
  auto launch_log = [&] {
    std::ifstream f(log);
    return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  };
  msgs_test::PeerProcess camera({CYCLONE_CAMERA_PATH, "--domain", std::to_string(domain), "--ns", "flexstereo",
                                 "--script", dir + "/script/script.txt", "--left-encoding", "bayer_rggb8",
                                 "--right-encoding", "mono16", "--right-offset-ns", std::to_string(kRightOffsetNs),
                                 "--drop-right-every", std::to_string(kDropRightEvery), "--start-delay-s", "2",
                                 "--rate", "0.5"});
  ASSERT_TRUE(camera.wait_for_line("ready", milliseconds(30000))) << camera.output() << "\nlaunch log:\n" << launch_log();
  ASSERT_TRUE(camera.wait_for_line("done", milliseconds(30000))) << camera.output();
  ASSERT_NE(camera.output().find("sent frames=" + std::to_string(frames) + " "), std::string::npos) << camera.output();
  // Let the pipeline finish the last pairs and publish its counters.
  const size_t expect_pairs = frames - frames / kDropRightEvery;
  for (int i = 0; i < 40; ++i) {
    std::this_thread::sleep_for(milliseconds(100));
    std::lock_guard<std::mutex> lk(rx.m);
    if (rx.depth.size() + 3 >= expect_pairs && i >= 15) break;
  }
  ctx.stop();
  std::cerr << "driver to depth: " << std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count()
            << " s\n";

  std::lock_guard<std::mutex> lk(rx.m);
  if (rx.pairs.empty()) std::cerr << "launch log:\n" << launch_log();
  for (const auto& [node, text] : rx.last_status) std::cerr << "diagnostics " << node << ": " << text << "\n";
  std::cerr << rx.summaries << " depth summaries\n";
  // Pairs: one per frame whose right image was sent (the best-effort right camera may lose a few).
  EXPECT_GE(rx.pairs.size(), expect_pairs * 9 / 10) << "of " << expect_pairs;
  EXPECT_LE(rx.pairs.size(), expect_pairs);
  std::map<int64_t, size_t> frame_of;
  for (size_t i = 0; i < frames; ++i) frame_of[ds.frames()[i].t_ns] = i;
  int64_t last = -1;
  double left_mad_max = 0;
  for (const auto& p : rx.pairs) {
    const int64_t tl = msg::to_ns(p.stamp_left()), tr = msg::to_ns(p.stamp_right());
    ASSERT_EQ(msg::to_ns(p.header().stamp()), tl);
    EXPECT_EQ(tr - tl, kRightOffsetNs);
    EXPECT_GT(tl, last);  // increasing stamps
    last = tl;
    ASSERT_TRUE(frame_of.count(tl)) << "pair stamp " << tl << " is no frame of the flight";
    const size_t i = frame_of[tl];
    EXPECT_NE(i % kDropRightEvery, size_t(kDropRightEvery - 1)) << "a pair for a frame whose right image was lost";
    EXPECT_EQ(p.left().encoding(), "mono8");
    EXPECT_EQ(p.left().header().frame_id(), "flexstereo/c1_optical_frame");  // namespaced TF frames
    EXPECT_EQ(p.right_info().header().frame_id(), "flexstereo/c2_optical_frame");
    EXPECT_DOUBLE_EQ(p.left_info().k()[0], ds.rig().cam1.fx);
    // mono16 (value * 257) comes back exactly; the Bayer mosaic of a grey scene debayers to nearly it.
    const cv::Mat left = core::view_image_msg(p.left()), right = core::view_image_msg(p.right());
    EXPECT_EQ(cv::norm(right, ds.load_right(i), cv::NORM_INF), 0.0) << "frame " << i;
    cv::Mat diff;
    cv::absdiff(left, ds.load_left(i), diff);
    left_mad_max = std::max(left_mad_max, cv::mean(diff)[0]);
  }
  EXPECT_LT(left_mad_max, 6.0) << "mean |debayered - rendered| grey levels";

  // The lost right frames are counted as unpaired left frames on /diagnostics.
  ASSERT_TRUE(rx.sync_diag.count("left_unpaired")) << "no stereo_sync diagnostics";
  EXPECT_GE(std::stoul(rx.sync_diag["left_unpaired"]), frames / kDropRightEvery - 1);
  EXPECT_EQ(std::stoul(rx.sync_diag["left_bad_image"]) + std::stoul(rx.sync_diag["right_bad_image"]), 0u);
  EXPECT_GE(std::stoul(rx.sync_diag["pairs"]), rx.pairs.size());
  EXPECT_LE(std::stoul(rx.sync_diag["pairs"]), expect_pairs);

  // Depth from those pairs, against the simulator's depth of the left camera; the reference is the
  // depth library on the same pairs' images with the true T_c1_c2 and the same parameters.
  EXPECT_GE(rx.depth.size(), rx.pairs.size() * 3 / 4) << "depth maps for " << rx.pairs.size() << " pairs";
  const ConfigNode depth_params = ConfigNode::load_file(kSrc + "/bringup/params/depth.yaml");
  depth::StereoDepth reference(ds.rig(), depth::DepthOptions::from_config(depth_params));
  std::map<int64_t, const msg::StereoImagePair*> pair_at;
  for (const auto& p : rx.pairs) pair_at[msg::to_ns(p.header().stamp())] = &p;
  DepthScore ours, ref;
  for (const auto& [t, d] : rx.depth) {
    ASSERT_TRUE(frame_of.count(t)) << "depth at " << t << ", no frame of the flight";
    if (!pair_at.count(t)) continue;  // this listener missed the pair (it is not part of the pipeline)
    const size_t i = frame_of[t];
    const cv::Mat gt = ds.load_depth(i);
    ASSERT_EQ(gt.size(), d.size());
    ours.add(d, gt);
    const auto T_c1_c2 = ds.gt_T_c1_c2_at(t);
    ASSERT_TRUE(T_c1_c2);
    const msg::StereoImagePair& pair = *pair_at.at(t);
    const depth::DepthFrame f =
        reference.process(core::view_image_msg(pair.left()), core::view_image_msg(pair.right()), *T_c1_c2);
    ASSERT_TRUE(f.ok()) << f.message;
    ref.add(f.depth_m, gt);
  }
  std::cerr << rx.pairs.size() << " pairs, " << rx.depth.size() << " depth maps; coverage " << ours.coverage()
            << " (reference " << ref.coverage() << "), median relative error " << ours.median() << " (reference "
            << ref.median() << ")\n";
  // The pipeline rectifies with the filter's estimate, not the truth: its error is larger than the
  // reference's, but stays at the few percent the full mode reaches on the main flight (2.5 %).
  EXPECT_LT(ours.median(), 0.03);
  EXPECT_GT(ours.coverage(), 0.7 * ref.coverage());
}

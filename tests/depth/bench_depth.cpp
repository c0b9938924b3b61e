// Rectify + StereoBM at 720x480, 128 disparities, with the shipped bringup/params/depth.yaml, through
// StereoDepth against the bare OpenCV calls (remap x2 + StereoBM::compute with the same maps and
// parameters) on the same images. The bare calls do not match the left border (match_left_border), so
// the ratio includes what that costs.
// BM_Interleaved times both back to back in every iteration (robust to load on a shared machine) and
// reports ratio = median(ours) / median(bare).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "flexstereo/depth/stereo_depth.hpp"
#include "synthetic_scene.hpp"

namespace fd = flexstereo::depth;
using flexstereo::Pose;
using flexstereo::StereoRig;

namespace {

const fd::DepthOptions& shipped() {
  static const fd::DepthOptions o = [] {
    const flexstereo::ConfigNode c =
        flexstereo::ConfigNode::load_file(std::string(FLEXSTEREO_SOURCE_DIR) + "/bringup/params/depth.yaml");
    return fd::DepthOptions::from_config(c);
  }();
  return o;
}

struct Scene {
  StereoRig rig = StereoRig::paper_default();
  Pose T_c1_c2 = rig.T_c1_c2(rig.T_i1_i2_nominal);
  cv::Mat left, right;
  cv::Mat m1x, m1y, m2x, m2y;  // bare pipeline's maps (same as StereoDepth builds)
  Scene() {
    const cv::Mat tex = fd::test::make_texture(2400, 1800);
    left = fd::test::render_plane(tex, 0.05, 40.0, rig.cam1, Pose());
    right = fd::test::render_plane(tex, 0.05, 40.0, rig.cam2, T_c1_c2);
    const Pose T_c2_c1 = T_c1_c2.inverse();
    cv::Matx33d R, K1, K2;
    cv::eigen2cv(Eigen::Matrix3d(T_c2_c1.q.toRotationMatrix()), R);
    cv::eigen2cv(Eigen::Matrix3d(rig.cam1.K()), K1);
    cv::eigen2cv(Eigen::Matrix3d(rig.cam2.K()), K2);
    const cv::Vec3d t(T_c2_c1.p.x(), T_c2_c1.p.y(), T_c2_c1.p.z());
    cv::Mat R1, R2, P1, P2, Q;
    const cv::Size size(rig.cam1.width, rig.cam1.height);
    cv::stereoRectify(K1, cv::noArray(), K2, cv::noArray(), size, R, t, R1, R2, P1, P2, Q,
                      cv::CALIB_ZERO_DISPARITY, shipped().rectify_alpha, size);
    cv::initUndistortRectifyMap(K1, cv::noArray(), R1, P1, size, CV_16SC2, m1x, m1y);
    cv::initUndistortRectifyMap(K2, cv::noArray(), R2, P2, size, CV_16SC2, m2x, m2y);
  }
};

const Scene& scene() {
  static const Scene s;
  return s;
}

struct Bare {
  cv::Ptr<cv::StereoMatcher> bm = fd::create_matcher(shipped().matcher);
  cv::Mat rl, rr, disp;
  void run(const Scene& s) {
    cv::remap(s.left, rl, s.m1x, s.m1y, cv::INTER_LINEAR);
    cv::remap(s.right, rr, s.m2x, s.m2y, cv::INTER_LINEAR);
    bm->compute(rl, rr, disp);
  }
};

void BM_BareOpenCv(benchmark::State& state) {
  const Scene& s = scene();
  Bare bare;
  for (auto _ : state) {
    bare.run(s);
    benchmark::DoNotOptimize(bare.disp.data);
  }
}

void BM_StereoDepth(benchmark::State& state) {
  const Scene& s = scene();
  fd::StereoDepth stage(s.rig, shipped());
  fd::DepthFrame f;
  for (auto _ : state) {
    stage.process(s.left, s.right, s.T_c1_c2, f);
    benchmark::DoNotOptimize(f.depth_m.data);
  }
  state.counters["valid_fraction"] = f.obstacle.valid_fraction_image;
}

void BM_Interleaved(benchmark::State& state) {
  const Scene& s = scene();
  Bare bare;
  fd::StereoDepth stage(s.rig, shipped());
  fd::DepthFrame f;
  std::vector<double> t_bare, t_ours;
  using clock = std::chrono::steady_clock;
  for (auto _ : state) {
    const auto t0 = clock::now();
    bare.run(s);
    const auto t1 = clock::now();
    stage.process(s.left, s.right, s.T_c1_c2, f);
    const auto t2 = clock::now();
    t_bare.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    t_ours.push_back(std::chrono::duration<double, std::milli>(t2 - t1).count());
  }
  auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  const double mb = median(t_bare), mo = median(t_ours);
  state.counters["bare_ms"] = mb;
  state.counters["ours_ms"] = mo;
  state.counters["ratio"] = mo / mb;
}

}  // namespace

BENCHMARK(BM_BareOpenCv)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_StereoDepth)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Interleaved)->Unit(benchmark::kMillisecond)->MinTime(3.0);
BENCHMARK_MAIN();

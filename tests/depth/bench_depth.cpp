// Rectify + StereoBM at 720x480, 128 disparities, with the shipped bringup/params/depth.yaml (outputs as
// the depth component asks for them: no preview, which it colour-maps itself), through StereoDepth
// against the bare OpenCV calls (remap x2 + StereoBM::compute with the same maps and parameters) on the
// same images. The bare calls do not match the left border (match_left_border), so the ratio includes
// what that costs.
// BM_Interleaved times both back to back in every iteration (robust to load on a shared machine) and
// reports ratio = median(ours) / median(bare); /0 is depth.yaml as shipped, /1 with disparity_search
// full (every disparity at full resolution), /2 with split, /3 the --params file; then the image scale
// (2: 1440x960) and the disparity range (0: depth.yaml's). BM_BareOpenCv/N: bare BM with N disparities.
// BM_InterleavedFlight does the same on rendered pairs of a simulated flight (true pose; one stage per
// pair, so no map rebuilds are timed): `bench_depth --flight DIR [--flight-pairs N]` (flexstereo sim).
// BM_RectifyMap: one camera's rectification tables, exact and interpolated; BM_StartUp: the first pairs.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "flexstereo/dataset/dataset.hpp"
#include "flexstereo/depth/rectify_map.hpp"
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
    fd::DepthOptions d = fd::DepthOptions::from_config(c);
    d.output_preview = false;  // as the depth component runs the stage (it colour-maps at preview_rate_hz)
    return d;
  }();
  return o;
}

// Variant 0: depth.yaml as shipped; 1: disparity_search full; 2: split (depth.yaml's split parameters);
// 3: the depth.yaml given with --params.
// `disparities` > 0 replaces disparity_range (the split point stays where depth.yaml puts it).
std::string g_params;  // --params FILE: variant 3

fd::DepthOptions variant(int64_t v, int64_t disparities = 0) {
  fd::DepthOptions o = shipped();
  if (v == 3) {
    if (g_params.empty()) throw std::runtime_error("variant 3 needs --params FILE");
    const flexstereo::ConfigNode c = flexstereo::ConfigNode::load_file(g_params);
    o = fd::DepthOptions::from_config(c);
    o.output_preview = false;
  }
  if (v == 1) o.search.mode = fd::DisparitySearch::kFull;
  if (v == 2) o.search.mode = fd::DisparitySearch::kSplit;
  if (disparities > 0) o.matcher.num_disparities = int(disparities);
  o.validate();
  return o;
}

double median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// Disparities searched per full-resolution pixel (split: the half-resolution pass counts a quarter;
// adaptive: the median of what the coarse pass chose, which counts 1/coarse_scale² of its range).
double searched(const fd::DepthOptions& o, std::vector<double> chosen) {
  const fd::SearchOptions& s = o.search;
  if (s.mode == fd::DisparitySearch::kFull) return o.matcher.num_disparities;
  if (s.mode == fd::DisparitySearch::kAdaptive) {
    return median(std::move(chosen)) +
           double(fd::coarse_pass_options(o.matcher, s).num_disparities) / (s.coarse_scale * s.coarse_scale);
  }
  return fd::full_pass_options(o.matcher, s).num_disparities + fd::near_pass_options(o.matcher, s).num_disparities / 4.0;
}

std::string g_flight;    // --flight DIR
int g_flight_pairs = 12; // --flight-pairs N, spread over the flight

/// The rig with every image dimension scaled by `s` (same field of view, s² the pixels).
StereoRig scaled_rig(int s) {
  StereoRig rig = StereoRig::paper_default();
  for (flexstereo::PinholeCamera* c : {&rig.cam1, &rig.cam2}) {
    c->width *= s;
    c->height *= s;
    c->fx *= s;
    c->fy *= s;
    c->cx = (c->cx + 0.5) * s - 0.5;
    c->cy = (c->cy + 0.5) * s - 0.5;
  }
  return rig;
}

struct Scene {
  StereoRig rig = StereoRig::paper_default();
  Pose T_c1_c2 = rig.T_c1_c2(rig.T_i1_i2_nominal);
  cv::Mat left, right;
  cv::Mat m1x, m1y, m2x, m2y;  // bare pipeline's maps (same as StereoDepth builds)
  explicit Scene(int scale = 1) : rig(scaled_rig(scale)) {
    const cv::Mat tex = fd::test::make_texture(2400, 1800);
    left = fd::test::render_plane(tex, 0.05, 40.0, rig.cam1, Pose());
    right = fd::test::render_plane(tex, 0.05, 40.0, rig.cam2, T_c1_c2);
    build_maps();
  }
  Scene(const StereoRig& r, const Pose& T, cv::Mat l, cv::Mat rr) : rig(r), T_c1_c2(T), left(l), right(rr) {
    if (rig.cam1.has_distortion() || rig.cam2.has_distortion())
      throw std::runtime_error("bench_depth --flight: the bare pipeline here has no lens model (use a flight without one)");
    build_maps();
  }
  void build_maps() {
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

const Scene& scene(int64_t scale = 1) {
  static const Scene s1(1), s2(2);
  return scale == 2 ? s2 : s1;
}

struct Bare {
  explicit Bare(int64_t disparities = 0) : bm(fd::create_matcher(variant(1, disparities).matcher)) {}
  cv::Ptr<cv::StereoMatcher> bm;
  cv::Mat rl, rr, disp;
  void run(const Scene& s) {
    cv::remap(s.left, rl, s.m1x, s.m1y, cv::INTER_LINEAR);
    cv::remap(s.right, rr, s.m2x, s.m2y, cv::INTER_LINEAR);
    bm->compute(rl, rr, disp);
  }
};

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0, Clock::time_point t1) {
  return std::chrono::duration<double, std::milli>(t1 - t0).count();
}

// Bare remap + StereoBM at 720×480 with `range(0)` disparities: what StereoBM's cost does with the range.
void BM_BareOpenCv(benchmark::State& state) {
  const Scene& s = scene();
  Bare bare(state.range(0));
  for (auto _ : state) {
    bare.run(s);
    benchmark::DoNotOptimize(bare.disp.data);
  }
}

void BM_StereoDepth(benchmark::State& state) {
  const Scene& s = scene(1);
  fd::StereoDepth stage(s.rig, variant(state.range(0)));
  fd::DepthFrame f;
  for (auto _ : state) {
    stage.process(s.left, s.right, s.T_c1_c2, f);
    benchmark::DoNotOptimize(f.depth_m.data);
  }
  state.counters["valid_fraction"] = f.obstacle.valid_fraction_image;
}

// Args: variant, image scale (1: 720×480, 2: 1440×960), disparity_range (0: depth.yaml's).
void BM_Interleaved(benchmark::State& state) {
  const Scene& s = scene(state.range(1));
  Bare bare(state.range(2));
  const fd::DepthOptions o = variant(state.range(0), state.range(2));
  fd::StereoDepth stage(s.rig, o);
  fd::DepthFrame f;
  std::vector<double> t_bare, t_ours, chosen;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    bare.run(s);
    const auto t1 = Clock::now();
    stage.process(s.left, s.right, s.T_c1_c2, f);
    const auto t2 = Clock::now();
    t_bare.push_back(ms_since(t0, t1));
    t_ours.push_back(ms_since(t1, t2));
    chosen.push_back(f.search.searched_disparities);
  }
  const double mb = median(t_bare), mo = median(t_ours);
  state.counters["bare_ms"] = mb;
  state.counters["ours_ms"] = mo;
  state.counters["ratio"] = mo / mb;
  state.counters["searched"] = searched(o, chosen);
}

// Rendered pairs of a flight, cycled; ratio = median over iterations of (ours / bare) on the same pair.
void BM_InterleavedFlight(benchmark::State& state) {
  if (g_flight.empty()) {
    state.SkipWithError("no --flight DIR given");
    return;
  }
  static std::vector<std::unique_ptr<Scene>> pairs = [] {
    std::vector<std::unique_ptr<Scene>> v;
    const auto ds = flexstereo::dataset::Dataset::open(g_flight);
    const size_t n = ds.frames().size(), k = size_t(std::max(1, g_flight_pairs));
    for (size_t j = 0; j < k && n > 0; ++j) {
      const size_t i = std::min(n - 1, (j * n) / k + n / (2 * k));
      const auto T = ds.gt_T_c1_c2_at(ds.frames()[i].t_ns);
      if (T) v.push_back(std::make_unique<Scene>(ds.rig(), *T, ds.load_left(i), ds.load_right(i)));
    }
    return v;
  }();
  if (pairs.empty()) {
    state.SkipWithError("no pair with a true pose in the flight");
    return;
  }
  Bare bare;
  std::vector<std::unique_ptr<fd::StereoDepth>> stages;
  const fd::DepthOptions o = variant(state.range(0));
  for (const auto& p : pairs) stages.push_back(std::make_unique<fd::StereoDepth>(p->rig, o));
  fd::DepthFrame f;
  for (size_t i = 0; i < pairs.size(); ++i) stages[i]->process(pairs[i]->left, pairs[i]->right, pairs[i]->T_c1_c2, f);
  std::vector<double> t_bare, t_ours, ratio, chosen;
  size_t i = 0;
  for (auto _ : state) {
    const Scene& s = *pairs[i];
    const auto t0 = Clock::now();
    bare.run(s);
    const auto t1 = Clock::now();
    stages[i]->process(s.left, s.right, s.T_c1_c2, f);
    const auto t2 = Clock::now();
    t_bare.push_back(ms_since(t0, t1));
    t_ours.push_back(ms_since(t1, t2));
    ratio.push_back(t_ours.back() / t_bare.back());
    chosen.push_back(f.search.searched_disparities);
    i = (i + 1) % pairs.size();
  }
  state.counters["bare_ms"] = median(t_bare);
  state.counters["ours_ms"] = median(t_ours);
  state.counters["ratio"] = median(ratio);
  state.counters["searched"] = searched(o, chosen);
}

// Start-up: constructing the stage (per-pixel rays of the lens), its first pair (maps, matcher buffers)
// and the next pairs, each with a pose moved as a flexing wing moves it (maps rebuilt every pair).
void BM_StartUp(benchmark::State& state) {
  const Scene& s = scene(1);
  const fd::DepthOptions o = variant(state.range(0));
  std::vector<double> t_construct, t_first, t_next;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    fd::StereoDepth stage(s.rig, o);
    const auto t1 = Clock::now();
    fd::DepthFrame f;
    stage.process(s.left, s.right, s.T_c1_c2, f);
    const auto t2 = Clock::now();
    t_construct.push_back(ms_since(t0, t1));
    t_first.push_back(ms_since(t1, t2));
    for (int k = 1; k <= 4; ++k) {
      Pose T = s.T_c1_c2;
      T.q = T.q * flexstereo::Quat(Eigen::AngleAxisd(2e-3 * k, Eigen::Vector3d::UnitZ()));  // 1 px of roll per pair
      const auto t3 = Clock::now();
      stage.process(s.left, s.right, T, f);
      t_next.push_back(ms_since(t3, Clock::now()));
    }
    benchmark::DoNotOptimize(f.depth_m.data);
  }
  state.counters["construct_ms"] = median(t_construct);
  state.counters["first_ms"] = median(t_first);
  state.counters["next_ms"] = median(t_next);
  state.counters["first_to_next"] = median(t_first) / median(t_next);
}

// The rectification tables of one camera as a rebuild makes them (the wing's toed-in camera, rows binned in
// pairs): /0 exact at every pixel (cv::initUndistortRectifyMap), /1 interpolated within depth.yaml's tolerance.
// Single-threaded, so that the time is the CPU a rebuild costs (OpenCV spreads the exact map over the cores).
void BM_RectifyMap(benchmark::State& state) {
  const int threads = cv::getNumThreads();
  cv::setNumThreads(0);
  const double tolerance = state.range(0) ? shipped().rectify_map_tolerance_px : 0.0;
  const cv::Matx33d K(500, 0, 360, 0, 500, 240, 0, 0, 1);
  cv::Matx33d R;
  cv::Rodrigues(cv::Vec3d(0.02, -0.25, 0.05), R);
  const cv::Matx34d P(534, 0, 300, 0, 0, 267, 124.75, 0, 0, 0, 1, 0);
  cv::Mat m1, m2;
  fd::RectifyMapStats st;
  for (auto _ : state) {
    st = fd::rectify_map(K, cv::Mat(), false, R, P, cv::Size(720, 240), cv::Size(720, 480), tolerance, m1, m2);
    benchmark::DoNotOptimize(m1.data);
  }
  state.counters["node_step_px"] = st.node_step_px;
  state.counters["max_error_px"] = st.max_error_px;
  cv::setNumThreads(threads);
}

}  // namespace

BENCHMARK(BM_RectifyMap)->Unit(benchmark::kMillisecond)->Arg(0)->Arg(1);
BENCHMARK(BM_StartUp)->Unit(benchmark::kMillisecond)->Arg(0);
BENCHMARK(BM_BareOpenCv)->Unit(benchmark::kMillisecond)->Arg(16)->Arg(32)->Arg(48)->Arg(64)->Arg(96)->Arg(128);
BENCHMARK(BM_StereoDepth)->Unit(benchmark::kMillisecond)->Arg(0)->Arg(1)->Arg(2);
BENCHMARK(BM_Interleaved)
    ->Unit(benchmark::kMillisecond)
    ->MinTime(3.0)
    ->Args({0, 1, 0})
    ->Args({1, 1, 0})
    ->Args({2, 1, 0})
    ->Args({0, 2, 0})     // 1440×960, the same 128 disparities (depth range doubled: nearest point twice as far)
    ->Args({1, 2, 0})
    ->Args({2, 2, 0})
    ->Args({0, 2, 256})   // 1440×960 with the 720×480 depth range
    ->Args({1, 2, 256})
    ->Args({2, 2, 256})
    ->Args({3, 1, 0});  // --params FILE
BENCHMARK(BM_InterleavedFlight)->Unit(benchmark::kMillisecond)->MinTime(3.0)->Arg(0)->Arg(1)->Arg(2)->Arg(3);

int main(int argc, char** argv) {
  // Our own flags first (Google Benchmark rejects unknown ones).
  std::vector<char*> rest;
  for (int i = 0; i < argc; ++i) {
    const bool has_value = i + 1 < argc;
    if (std::strcmp(argv[i], "--flight") == 0 && has_value) {
      g_flight = argv[++i];
    } else if (std::strcmp(argv[i], "--params") == 0 && has_value) {
      g_params = argv[++i];
    } else if (std::strcmp(argv[i], "--flight-pairs") == 0 && has_value) {
      g_flight_pairs = std::atoi(argv[++i]);
    } else if (std::strcmp(argv[i], "--help") == 0) {
      std::printf("bench_depth [--flight DIR [--flight-pairs N]] [--params depth.yaml] [Google Benchmark flags]\n"
                  "  BM_Interleaved/{0 shipped, 1 full, 2 split}/{scale 1|2}/{disparities, 0: depth.yaml}: StereoDepth vs bare\n"
                  "    OpenCV BM (same disparities), same pair\n"
                  "  BM_InterleavedFlight/{0 shipped, 1 full, 2 split, 3 --params}: the same on N rendered pairs of a flight\n"
                  "  BM_StartUp/0: constructing the stage, its first pair, and the next pairs (maps rebuilt each)\n\n");
      rest.push_back(argv[i]);
    } else {
      rest.push_back(argv[i]);
    }
  }
  int n = int(rest.size());
  benchmark::Initialize(&n, rest.data());
  if (benchmark::ReportUnrecognizedArguments(n, rest.data())) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

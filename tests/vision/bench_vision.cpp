// The vision stage's accuracy and speed, single-threaded (cv::setNumThreads(0)):
// 1. report (unless --no-report): simulated flights (held-out seeds) and the real calibrated rigs of
//    ../shared/data, flexstereo beside a textbook OpenCV pipeline on the same pairs (docs/vision.md);
// 2. Google Benchmark micro benchmarks per stage on a rendered synthetic 720x480 pair (--benchmark_*).
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstring>
#include <iostream>
#include <sstream>

#include <opencv2/core.hpp>

#include "real_lidar.hpp"
#include "synthetic_scene.hpp"
#include "test_helpers.hpp"
#include "vision_eval.hpp"

namespace flexstereo::vision::test {
namespace {

std::string g_params = std::string(FLEXSTEREO_SOURCE_DIR) + "/bringup/params/vision.yaml";
// The depth mode the disparity-vs-Velodyne check matches with (docs/real-data.md: the best mode).
const std::string kDepthParams = std::string(FLEXSTEREO_SOURCE_DIR) + "/bringup/params/depth_real.yaml";

VisionOptions bench_options() {
  VisionOptions o = VisionOptions::load(g_params);
  o.seed = 42;
  return o;
}

struct Fixture {
  StereoRig rig = paper_rig();
  BaselinePrior prior = paper_prior(rig);
  VisionOptions options = bench_options();
  RenderedPair pair;
  FeatureSet fs1, fs2;
  std::vector<cv::DMatch> matches;
  Bearings f1, f2;
  RansacResult ransac;

  Fixture() {
    cv::setNumThreads(0);  // single-threaded, as the floor is stated
    std::mt19937 rng(1);
    const Pose T = pose_perturb(prior.T_mu, (Vec6() << 0.5 * prior.sigma(0), 0, 0, 0, 0, 0.5 * prior.sigma(5)).finished());
    pair = render_pair(make_scene(rig.cam1, 77), rig, T, 1.5, rng);
    const FeatureExtractor ex(options);
    fs1 = ex.detect(pair.left);
    fs2 = ex.detect(pair.right);
    matches = FeatureMatcher(options, ex.binary()).match(fs1, fs2);
    for (const cv::DMatch& m : matches) {
      const auto& a = fs1.keypoints[m.queryIdx].pt;
      const auto& b = fs2.keypoints[m.trainIdx].pt;
      f1.push_back(rig.cam1.bearing({a.x, a.y}));
      f2.push_back(rig.cam2.bearing({b.x, b.y}));
    }
    ransac = ransac_relative_pose(f1, f2, options);
  }
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

void BM_Detect(benchmark::State& st) {  // both images
  Fixture& f = fixture();
  const FeatureExtractor ex(f.options);
  for (auto _ : st) {
    benchmark::DoNotOptimize(ex.detect(f.pair.left));
    benchmark::DoNotOptimize(ex.detect(f.pair.right));
  }
  st.counters["features"] = static_cast<double>(f.fs1.keypoints.size());
}

void BM_MatchBruteForce(benchmark::State& st) {  // ratio test + cross-check over all pairs
  Fixture& f = fixture();
  const FeatureMatcher m(f.options, true);
  for (auto _ : st) benchmark::DoNotOptimize(m.match(f.fs1, f.fs2));
  st.counters["matches"] = static_cast<double>(f.matches.size());
}

void BM_Ransac(benchmark::State& st) {
  Fixture& f = fixture();
  VisionOptions o = f.options;
  o.solver = st.range(0) ? SolverType::kOpenCv : SolverType::kOpenGv;
  for (auto _ : st) benchmark::DoNotOptimize(ransac_relative_pose(f.f1, f.f2, o));
  st.SetLabel(to_string(o.solver));
  st.counters["inliers"] = static_cast<double>(f.ransac.inliers.size());
}

void BM_Refine(benchmark::State& st) {  // Gauss-Newton + covariance
  Fixture& f = fixture();
  for (auto _ : st) benchmark::DoNotOptimize(refine_relative_pose(f.f1, f.f2, f.ransac.inliers, f.ransac.pose, f.options));
}

void BM_Full(benchmark::State& st) {  // VisionRelativePose::process: all stages, fusion and gate
  Fixture& f = fixture();
  VisionOptions o = f.options;
  o.solver = st.range(0) ? SolverType::kOpenCv : SolverType::kOpenGv;
  VisionRelativePose stage(o, f.rig, f.prior);
  StageTimings sum;
  int n = 0;
  for (auto _ : st) {
    const VisionResult r = stage.process(f.pair.left, f.pair.right);
    sum.detect_ms += r.timings.detect_ms;
    sum.match_ms += r.timings.match_ms;
    sum.subpixel_ms += r.timings.subpixel_ms;
    sum.ransac_ms += r.timings.ransac_ms;
    sum.refine_ms += r.timings.refine_ms;
    ++n;
  }
  st.SetLabel(to_string(o.solver));
  st.counters["detect_ms"] = sum.detect_ms / n;
  st.counters["match_ms"] = sum.match_ms / n;
  st.counters["subpixel_ms"] = sum.subpixel_ms / n;
  st.counters["ransac_ms"] = sum.ransac_ms / n;
  st.counters["refine_ms"] = sum.refine_ms / n;
}

BENCHMARK(BM_Detect)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MatchBruteForce)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Ransac)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Refine)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Full)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

struct ReportArgs {
  std::vector<uint64_t> seeds{1, 11};
  bool lidar = true;  // KITTI: disparity vs Velodyne for the calibration's and the estimate's rectification
  int sim_pairs = 100, sim_stride = 1, real_pairs = 0;
  bool reference = true, sim = true;
  int reference_stride = 1;
};

void report(const ReportArgs& a) {
  const VisionOptions o = bench_options();
  std::vector<Summary> rows;
  const std::vector<uint64_t> seeds = a.sim ? a.seeds : std::vector<uint64_t>{};
  const BaselinePrior prior = seeds.empty() ? BaselinePrior() : sim_prior(7);
  for (uint64_t seed : seeds) {
    SimEvalOptions e;
    e.seed = seed;
    e.pairs = a.sim_pairs;
    e.stride = a.sim_stride;
    e.reference = a.reference;
    rows.push_back(summarize("sim seed " + std::to_string(seed), eval_sim(o, prior, e)));
    std::fprintf(stderr, "%s", format_table({rows.back()}).c_str());
  }
  const std::string shared = shared_data_dir();
  if (shared.empty()) {
    std::fprintf(stderr, "bench_vision: %s/data absent, real pairs skipped\n", FLEXSTEREO_SHARED_DIR);
  } else {
    for (const char* name : {"kitti_2011_09_26_raw", "boofcv_bumblebee2"}) {
      const std::string dir = shared + "/" + name;
      const RealSequence seq = load_real_sequence(dir, a.real_pairs);
      RealEvalOptions e;
      e.reference = a.reference;
      e.reference_stride = a.reference_stride;
      const std::vector<PairOutcome> outcomes = eval_real(o, seq, e);
      rows.push_back(summarize(seq.name, outcomes));
      std::fprintf(stderr, "%s", format_table({rows.back()}).c_str());
      if (a.lidar && std::string(name).rfind("kitti", 0) == 0) {
        // The same stage on the pairs the calibration rectified (pinhole, no lens left in the loop), then
        // which of the two poses puts the disparity on the lidar's.
        const RealSequence rectified = rectified_by_calibration(seq, dir);
        rows.push_back(summarize(seq.name + " rectified", eval_real(o, rectified, e)));
        std::fprintf(stderr, "%s", format_table({rows.back()}).c_str());
        // The rectified rows themselves, without a pose solver: a tilt the calibration got wrong shows
        // as a uniform row offset. The raw pairs scored again against the calibration without it.
        const RowOffset rows_off = rectified_row_offset(rectified);
        std::printf("\n%s rectified by the calibration: %d corners tracked, right row - left row median %+.3f px "
                    "(pair medians p10 %+.3f, p90 %+.3f px), a tilt of %+.4f deg about the baseline\n",
                    seq.name.c_str(), rows_off.matches, rows_off.median_px, rows_off.pair_median_p10_px,
                    rows_off.pair_median_p90_px, rows_off.tilt_rad * 180.0 / M_PI);
        if (std::isfinite(rows_off.tilt_rad)) {
          RealSequence corrected = seq;
          corrected.T_c1_c2 = tilt_corrected_calibration(seq, dir, rows_off.tilt_rad);
          RealEvalOptions e_plain = e;
          e_plain.reference = false;
          rows.push_back(summarize(seq.name + " vs calibration + rows' tilt", eval_real(o, corrected, e_plain)));
          std::fprintf(stderr, "%s", format_table({rows.back()}).c_str());
        }
        report_lidar_disparity(dir, median_estimate(outcomes, seq.T_c1_c2), kDepthParams);
      }
    }
  }
  std::cout << "\nvision accuracy and speed (" << g_params << ", single-threaded)\n" << format_table(rows) << std::endl;
}

}  // namespace
}  // namespace flexstereo::vision::test

int main(int argc, char** argv) {
  using namespace flexstereo::vision::test;
  ReportArgs a;
  bool run_report = true, run_micro = true;
  std::vector<char*> rest{argv[0]};
  for (int i = 1; i < argc; ++i) {
    const std::string s = argv[i];
    auto value = [&](const char* key) { return s.rfind(key, 0) == 0 ? s.substr(std::strlen(key)) : std::string(); };
    if (s == "--help" || s == "-h") {
      std::printf(
          "bench_vision [--no-report] [--no-micro] [--no-reference] [--no-sim] [--no-lidar] [--sim-seeds=1,11] [--sim-pairs=100] [--sim-stride=1] [--reference-stride=1]\n"
          "             [--real-pairs=N (0 = all)] [--params=vision.yaml] [--benchmark_* ...]\n"
          "Accuracy (rotation error vs truth, contributing fraction, NEES) and ms per pair of the vision stage\n"
          "on simulated flights and the real rigs of ../shared/data, beside bare OpenCV (SIFT, ratio 0.8,\n"
          "findEssentialMat RANSAC 1 px, recoverPose); on KITTI also on the pairs rectified by the calibration and,\n"
          "against the Velodyne scans, the disparity offset with the calibration's and with the median estimate's\n"
          "rectification (--no-lidar: without both); then per-stage Google Benchmark timings.\n"
          "--no-sim: real rigs only.\n");
      return 0;
    } else if (s == "--no-report") {
      run_report = false;
    } else if (s == "--no-micro") {
      run_micro = false;
    } else if (s == "--no-sim") {
      a.sim = false;
    } else if (s == "--no-lidar") {
      a.lidar = false;
    } else if (s == "--no-reference") {
      a.reference = false;
    } else if (!value("--sim-seeds=").empty()) {
      a.seeds.clear();
      std::stringstream ss(value("--sim-seeds="));
      for (std::string t; std::getline(ss, t, ',');) a.seeds.push_back(std::stoull(t));
    } else if (!value("--sim-pairs=").empty()) {
      a.sim_pairs = std::stoi(value("--sim-pairs="));
    } else if (!value("--reference-stride=").empty()) {
      a.reference_stride = std::stoi(value("--reference-stride="));
    } else if (!value("--sim-stride=").empty()) {
      a.sim_stride = std::stoi(value("--sim-stride="));
    } else if (!value("--real-pairs=").empty()) {
      a.real_pairs = std::stoi(value("--real-pairs="));
    } else if (!value("--params=").empty()) {
      g_params = value("--params=");
    } else {
      rest.push_back(argv[i]);
    }
  }
  cv::setNumThreads(0);
  if (run_report) report(a);
  if (!run_micro) return 0;
  int n = static_cast<int>(rest.size());
  benchmark::Initialize(&n, rest.data());
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

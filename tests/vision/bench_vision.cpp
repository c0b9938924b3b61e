// Vision relative pose on a 720x480 pair, single-threaded, per stage (issue floor: full pipeline <= 30 ms).
// Input: a rendered synthetic pair with the paper's rig (tests/vision/synthetic_scene.hpp).
#include <benchmark/benchmark.h>

#include <opencv2/core.hpp>

#include "synthetic_scene.hpp"
#include "test_helpers.hpp"

namespace flexstereo::vision::test {
namespace {

struct Fixture {
  StereoRig rig = paper_rig();
  BaselinePrior prior = paper_prior(rig);
  VisionOptions options = seeded_options();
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

void BM_Match(benchmark::State& st) {  // ratio test + cross-check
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
  const VisionRelativePose stage(o, f.rig, f.prior);
  StageTimings sum;
  int n = 0;
  for (auto _ : st) {
    const VisionResult r = stage.process(f.pair.left, f.pair.right);
    sum.detect_ms += r.timings.detect_ms;
    sum.match_ms += r.timings.match_ms;
    sum.ransac_ms += r.timings.ransac_ms;
    sum.refine_ms += r.timings.refine_ms;
    ++n;
  }
  st.SetLabel(to_string(o.solver));
  st.counters["detect_ms"] = sum.detect_ms / n;
  st.counters["match_ms"] = sum.match_ms / n;
  st.counters["ransac_ms"] = sum.ransac_ms / n;
  st.counters["refine_ms"] = sum.refine_ms / n;
}

BENCHMARK(BM_Detect)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Match)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Ransac)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Refine)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Full)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace flexstereo::vision::test

BENCHMARK_MAIN();

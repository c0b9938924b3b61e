// `depth_search_study --dataset DIR [--dataset DIR ...] --params A.yaml [--params B.yaml ...]`: the depth
// stage with the TRUE pose of each frame, once per depth.yaml variant, scored against the rendered depth
// per band of rendered depth (< 50 m, 50-150 m, > 150 m; docs/evaluation.md "coverage"): coverage of the
// pixels that can have depth, RMS depth error of the covered pixels, the share of the near band's
// covered pixels placed more than 25 % too far (the error that hides an obstacle), the time of
// StereoDepth::process per pair (median), what the split search took from its half-resolution pass, the
// disparities the adaptive search chose, and the pixels dropped at a view's or the range's edge. For choosing the
// disparity search on tuning flights (docs/depth.md, "Disparity search"); the held-out figures come
// from `flexstereo eval`.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "flexstereo/common/config.hpp"
#include "flexstereo/dataset/dataset.hpp"
#include "flexstereo/depth/stereo_depth.hpp"
#include "flexstereo/eval/metrics.hpp"

namespace fd = flexstereo::depth;
namespace fe = flexstereo::eval;

namespace {

constexpr int kBands = 3;

struct Tally {
  double can[kBands] = {}, covered[kBands] = {}, sq[kBands] = {}, abs_err[kBands] = {}, too_far_near = 0;
  // Signed depth error, and the disparity error f·b·(1/z_est - 1/z_true), absolute and signed, per band.
  double signed_err[kBands] = {}, disp_err[kBands] = {}, disp_signed[kBands] = {};
  double scene_depth = 0;                               // sum of the rendered depth over the pixels that can have depth
  double rel = 0;                                       // sum of |dz| / z over covered pixels
  double common = 0, common_sq = 0, common_sq_ref = 0;  // pixels the first variant covers too
  std::vector<double> ms, searched;
  double frames = 0, near_from_half = 0, filled_from_half = 0, view_edge = 0, range_edge = 0;
  double every_row = 0;                  // pairs matched on every row (near_ground, or row_binning 1)
  std::vector<double> coarse_gradient;  // adaptive: the coarse pass's disparity change per image row
};

double median_of(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("Depth stage with the true pose, per depth.yaml variant, scored per band of rendered depth");
  std::vector<std::string> datasets, params;
  int step = 10;
  double near_m = 50.0, far_m = 150.0, occlusion = 0.01, too_far = 1.25;
  app.add_option("--dataset", datasets, "simulated dataset folder(s) (flexstereo sim)")->required();
  app.add_option("--params", params, "depth.yaml variant(s), one column each")->required();
  app.add_option("--frames-step", step, "every Nth frame")->capture_default_str();
  app.add_option("--near-m", near_m, "upper edge of the near band [m]")->capture_default_str();
  app.add_option("--far-m", far_m, "upper edge of the middle band [m]")->capture_default_str();
  app.add_option("--occlusion-tolerance", occlusion, "as eval.yaml coverage.occlusion_tolerance")->capture_default_str();
  app.add_option("--too-far", too_far, "near-band pixel counted 'too far' above this z_est / z_true")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    std::vector<fd::DepthOptions> opts;
    for (const std::string& p : params) {
      const flexstereo::ConfigNode c = flexstereo::ConfigNode::load_file(p);
      fd::DepthOptions o = fd::DepthOptions::from_config(c);
      c.check_all_used();
      o.output_disparity = o.output_point_cloud = o.output_preview = o.output_obstacle = false;
      opts.push_back(o);
    }
    std::vector<Tally> tally(opts.size());
    for (const std::string& dir : datasets) {
      const auto ds = flexstereo::dataset::Dataset::open(dir);
      const fe::StereoVisibility visibility(ds.rig().cam1, ds.rig().cam2);
      std::vector<fd::StereoDepth> stages;
      for (const auto& o : opts) stages.emplace_back(ds.rig(), o);
      for (size_t i = 0; i < ds.frames().size(); i += size_t(std::max(1, step))) {
        const int64_t t = ds.frames()[i].t_ns;
        const auto T = ds.gt_T_c1_c2_at(t);
        const cv::Mat rendered = ds.load_depth(i);
        if (!T || rendered.empty()) continue;
        const cv::Mat left = ds.load_left(i), right = ds.load_right(i);
        const cv::Mat visible = visibility.mask(rendered, *T, occlusion);
        cv::Mat first;
        for (size_t k = 0; k < stages.size(); ++k) {
          fd::DepthFrame f;
          const auto t0 = std::chrono::steady_clock::now();
          stages[k].process(left, right, *T, f);
          const auto t1 = std::chrono::steady_clock::now();
          if (!f.ok()) throw std::runtime_error("depth failed: " + f.message);
          Tally& y = tally[k];
          y.ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
          y.near_from_half += double(f.search.near_from_half);
          y.filled_from_half += double(f.search.filled_from_half);
          y.view_edge += double(f.search.view_edge_rejected);
          y.range_edge += double(f.search.range_edge_rejected);
          y.searched.push_back(f.search.searched_disparities);
          y.every_row += f.search.row_binning == 1;
          if (std::isfinite(f.search.coarse_row_gradient_px)) y.coarse_gradient.push_back(f.search.coarse_row_gradient_px);
          y.frames += 1;
          if (k == 0) first = f.depth_m.clone();
          const double fb = double(f.disparity_info.f) * double(f.disparity_info.t);  // z·d (rectified)
          for (int v = 0; v < rendered.rows; ++v) {
            const float* zr = rendered.ptr<float>(v);
            const float* ze = f.depth_m.ptr<float>(v);
            const uint8_t* ok = visible.ptr<uint8_t>(v);
            for (int u = 0; u < rendered.cols; ++u) {
              if (!ok[u] || !std::isfinite(zr[u])) continue;
              const int b = zr[u] < near_m ? 0 : zr[u] < far_m ? 1 : 2;
              y.can[b] += 1;
              y.scene_depth += double(zr[u]);
              if (!std::isfinite(ze[u])) continue;
              y.covered[b] += 1;
              const double e2 = double(ze[u] - zr[u]) * double(ze[u] - zr[u]);
              y.sq[b] += e2;
              y.abs_err[b] += std::abs(double(ze[u] - zr[u]));
              y.signed_err[b] += double(ze[u] - zr[u]);
              y.disp_err[b] += fb * std::abs(1.0 / double(ze[u]) - 1.0 / double(zr[u]));
              y.disp_signed[b] += fb * (1.0 / double(ze[u]) - 1.0 / double(zr[u]));
              y.rel += std::abs(double(ze[u] - zr[u])) / double(zr[u]);
              const float z0 = first.ptr<float>(v)[u];
              if (std::isfinite(z0)) {
                y.common += 1;
                y.common_sq += e2;
                y.common_sq_ref += double(z0 - zr[u]) * double(z0 - zr[u]);
              }
              if (b == 0 && ze[u] > too_far * zr[u]) y.too_far_near += 1;
            }
          }
        }
      }
    }
    std::printf("| variant | coverage all | < %.0f m | %.0f-%.0f m | > %.0f m | dz mean all [m] (of z) | < %.0f | %.0f-%.0f | > %.0f "
                "| dz rms all [m] | < %.0f | %.0f-%.0f | > %.0f | near too far | dz rms on pixels the first covers too (first's) "
                "| ms/pair (median) | near px from half res | px filled from half res | disparities searched (median, min-max) "
                "| px at a view edge | px at the range edge | pairs on every row | coarse row gradient [px/row] (median) |\n",
                near_m, near_m, far_m, far_m, near_m, near_m, far_m, far_m, near_m, near_m, far_m, far_m);
    std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (size_t k = 0; k < opts.size(); ++k) {
      const Tally& y = tally[k];
      double can = 0, cov = 0, sq = 0, ab = 0;
      for (int b = 0; b < kBands; ++b) can += y.can[b], cov += y.covered[b], sq += y.sq[b], ab += y.abs_err[b];
      std::printf("| %s | %.1f %% | %.1f %% | %.1f %% | %.1f %% | %.2f (%.1f %%) | %.2f | %.2f | %.1f | %.2f | %.2f | %.2f | %.1f "
                  "| %.2f %% | %.2f (%.2f) | %.1f | %.0f | %.0f | %.0f (%.0f-%.0f) | %.0f | %.0f | %.0f of %.0f | %.4f |\n",
                  params[k].c_str(), 100 * cov / can, 100 * y.covered[0] / y.can[0], 100 * y.covered[1] / y.can[1],
                  100 * y.covered[2] / y.can[2], ab / cov, 100 * y.rel / cov, y.abs_err[0] / y.covered[0],
                  y.abs_err[1] / y.covered[1], y.abs_err[2] / y.covered[2], std::sqrt(sq / cov),
                  std::sqrt(y.sq[0] / y.covered[0]), std::sqrt(y.sq[1] / y.covered[1]), std::sqrt(y.sq[2] / y.covered[2]),
                  100 * y.too_far_near / std::max(1.0, y.covered[0]), std::sqrt(y.common_sq / y.common),
                  std::sqrt(y.common_sq_ref / y.common), median_of(y.ms), y.near_from_half / std::max(1.0, y.frames),
                  y.filled_from_half / std::max(1.0, y.frames), median_of(y.searched),
                  *std::min_element(y.searched.begin(), y.searched.end()),
                  *std::max_element(y.searched.begin(), y.searched.end()), y.view_edge / std::max(1.0, y.frames),
                  y.range_edge / std::max(1.0, y.frames), y.every_row, y.frames, median_of(y.coarse_gradient));
    }
    for (size_t k = 0; k < opts.size(); ++k) {
      const Tally& y = tally[k];
      double cov = 0, ab = 0, can = 0;
      for (int b = 0; b < kBands; ++b) cov += y.covered[b], ab += y.abs_err[b], can += y.can[b];
      std::printf("%s: mean |dz| %.2f %% of the scene depth (%.1f m); per band: signed dz mean %.2f / %.2f / %.2f m, "
                  "mean |dd| %.3f / %.3f / %.3f px, mean dd %.3f / %.3f / %.3f px\n",
                  params[k].c_str(),
                  100 * (ab / cov) / (y.scene_depth / can), y.scene_depth / can,
                  y.signed_err[0] / y.covered[0], y.signed_err[1] / y.covered[1], y.signed_err[2] / y.covered[2],
                  y.disp_err[0] / y.covered[0], y.disp_err[1] / y.covered[1], y.disp_err[2] / y.covered[2],
                  y.disp_signed[0] / y.covered[0], y.disp_signed[1] / y.covered[1], y.disp_signed[2] / y.covered[2]);
    }
    std::printf("(%zu variant(s); pixels of each band: %.0f / %.0f / %.0f)\n", opts.size(), tally[0].can[0],
                tally[0].can[1], tally[0].can[2]);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}

#include "flexstereo/sim/run.hpp"

#include <atomic>
#include <chrono>
#include <cmath>
#include <thread>

#include "flexstereo/dataset/dataset.hpp"

namespace flexstereo::sim {

RunSummary run_to_dataset(const SimOptions& o, const std::string& dir, int threads,
                          const std::function<void(int, int)>& progress) {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  RunSummary sum;
  FlightSimulator sim(o);
  dataset::DatasetWriter w(dir, sim.rig());
  w.write_sim_config(o.to_yaml());

  // Physics first (fast, sequential), rendering afterwards in parallel.
  std::vector<Truth> frames;
  std::vector<Pose> rel;
  SimEvent ev;
  while (sim.next(ev)) {
    if (ev.has_imu) {
      w.add_imu(ev.imu1);
      w.add_imu(ev.imu2);
      rel.push_back(ev.truth.T_i1_i2);
      ++sum.num_imu_samples;
    }
    if (ev.has_imu || ev.has_frame) w.add_ground_truth(ev.t_ns, ev.truth.T_w_i1, ev.truth.T_w_i2);
    if (ev.has_frame) frames.push_back(ev.truth);
  }
  sum.table_gt = baseline_stats(rel);
  sum.num_frames = static_cast<int>(frames.size());

  const auto t1 = Clock::now();
  std::vector<double> depth_sum(frames.size(), 0.0);
  std::vector<int64_t> depth_n(frames.size(), 0), pixels(frames.size(), 0);
  std::atomic<size_t> next{0};
  std::atomic<int> done{0};
  std::exception_ptr failure;
  std::mutex fail_mu;
  auto worker = [&] {
    try {
      for (size_t i = next++; i < frames.size(); i = next++) {
        const StereoFrame f = sim.render(frames[i], false);
        w.add_frame(f.t_ns, f.left, f.right, f.depth);
        if (!f.depth.empty()) {
          for (int y = 0; y < f.depth.rows; ++y) {
            const float* d = f.depth.ptr<float>(y);
            for (int x = 0; x < f.depth.cols; ++x) {
              if (std::isfinite(d[x])) {
                depth_sum[i] += d[x];
                ++depth_n[i];
              }
            }
          }
          pixels[i] = int64_t(f.depth.total());
        }
        const int k = ++done;
        if (progress) progress(k, static_cast<int>(frames.size()));
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(fail_mu);
      if (!failure) failure = std::current_exception();
      next = frames.size();
    }
  };
  if (!frames.empty()) sim.scene();  // build once before the workers start
  std::vector<std::thread> pool;
  for (int t = 0; t < std::max(1, threads); ++t) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
  w.close();

  double ds = 0;
  int64_t dn = 0, np = 0;
  for (size_t i = 0; i < frames.size(); ++i) {
    ds += depth_sum[i];
    dn += depth_n[i];
    np += pixels[i];
  }
  sum.mean_scene_depth_m = dn > 0 ? ds / double(dn) : 0.0;
  sum.sky_fraction = np > 0 ? 1.0 - double(dn) / double(np) : 0.0;
  const auto t2 = Clock::now();
  sum.render_seconds = std::chrono::duration<double>(t2 - t1).count();
  sum.total_seconds = std::chrono::duration<double>(t2 - t0).count();
  return sum;
}

}  // namespace flexstereo::sim

// live_sim: runs the flight simulator and publishes what the dataset player would, without writing a
// dataset. Rendering a pair costs more than a 20 Hz frame period on a small machine, so `rate` (<= 1)
// slows the simulated clock down; every sample keeps its simulated stamp.
#include <atomic>
#include <condition_variable>
#include <thread>

#include "flexstereo/sim/options.hpp"
#include "flexstereo/sim/components.hpp"
#include "flexstereo/sim/simulator.hpp"
#include "sensor_publishers.hpp"

namespace flexstereo::sim {
namespace {

class LiveSim : public core::Component {
 public:
  explicit LiveSim(core::Context& ctx) : Component(ctx) {
    const ConfigNode& p = ctx.params();
    const std::string config = p.get<std::string>("config", "");
    SimOptions o = config.empty() ? SimOptions() : SimOptions::load(p.resolve_path(config));
    if (p.has("duration_s")) o.duration_s = p.get_in_range("duration_s", o.duration_s, 0.1, 36000.0);
    if (p.has("seed")) o.seed = p.get<uint64_t>("seed", o.seed);
    rate_ = p.get_in_range("rate", 1.0, 0.001, 1000.0);
    min_subscribers_ = p.get_int_in_range("min_subscribers", 0, 0, 64);
    shutdown_when_done_ = p.get<bool>("shutdown_when_done", true);
    sim_ = std::make_unique<FlightSimulator>(o);
    pubs_ = std::make_unique<SensorPublishers>(ctx, sim_->rig(), true);
    ctx.log().info("live simulation of {:.1f} s at rate {}", o.duration_s, rate_);
    thread_ = std::thread([this] { run(); });
  }
  ~LiveSim() override {
    stop_ = true;
    cv_.notify_all();
    if (thread_.joinable()) thread_.join();
  }

 private:
  bool sleep_until(std::chrono::steady_clock::time_point t) {
    std::unique_lock<std::mutex> lock(m_);
    return !cv_.wait_until(lock, t, [this] { return stop_.load(); });
  }

  void run() {
    try {
      const auto wait_end = std::chrono::steady_clock::now() + std::chrono::seconds(20);
      while (static_cast<int>(pubs_->pair_subscribers()) < min_subscribers_ &&
             std::chrono::steady_clock::now() < wait_end) {
        if (!sleep_until(std::chrono::steady_clock::now() + std::chrono::milliseconds(50))) return;
      }
      SimEvent ev;
      const auto wall0 = std::chrono::steady_clock::now();
      int64_t gt_next = 0;
      while (!stop_ && sim_->next(ev)) {
        StereoFrame frame;
        if (ev.has_frame) frame = sim_->render(ev.truth);  // before waiting: leaves on time when it can
        const auto due = wall0 + std::chrono::nanoseconds(static_cast<int64_t>(ev.t_ns / rate_));
        if (!sleep_until(due)) return;
        if (ev.has_imu) {
          pubs_->imu(ev.imu1);
          pubs_->imu(ev.imu2);
        }
        if (ev.t_ns >= gt_next) {
          pubs_->ground_truth(ev.t_ns, ev.truth.T_i1_i2);
          gt_next = ev.t_ns + 20000000;  // 50 Hz
        }
        if (ev.has_frame) pubs_->pair(ev.t_ns, frame.left, frame.right);
      }
      if (!stop_ && shutdown_when_done_) core::request_shutdown(0);
    } catch (const std::exception& e) {
      ctx_.log().error("simulation failed: {}", e.what());
      core::request_shutdown(1);
    }
  }

  std::unique_ptr<FlightSimulator> sim_;
  std::unique_ptr<SensorPublishers> pubs_;
  double rate_ = 1.0;
  int min_subscribers_ = 0;
  bool shutdown_when_done_ = true;
  std::mutex m_;
  std::condition_variable cv_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace

void register_live_sim_component() {
  core::register_component<LiveSim>("live_sim", "runs the flight simulator live (same topics as dataset_player)");
}

}  // namespace flexstereo::sim

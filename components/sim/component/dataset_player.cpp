// dataset_player: replays a dataset (flexstereo or real EuRoC) over DDS in real time, at a rate factor,
// paced by the slowest image-pair consumer, or in lockstep with the components of its process (each
// sample published once everything the last one caused is done: a deterministic run, as fast as the
// components take it; core/lockstep.hpp), with the topics of SensorPublishers.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <thread>

#include "flexstereo/core/lockstep.hpp"
#include "flexstereo/dataset/dataset.hpp"
#include "flexstereo/sim/components.hpp"
#include "sensor_publishers.hpp"

namespace flexstereo::sim {
namespace {

struct PlayerOptions {
  std::string dataset;
  double rate = 1.0;             // playback speed factor; 0 = as fast as the pair readers acknowledge
  int min_subscribers = 0;       // wait for this many stereo-pair readers before playing
  double wait_timeout_s = 20.0;  // ... for at most this long (then play anyway, with a warning)
  double start_delay_s = 0.5;    // after matching: lets the remaining endpoints of the graph match
  double ground_truth_rate_hz = 50.0;
  bool ground_truth = true;
  bool shutdown_when_done = true;  // request process shutdown once everything was published
  double drain_s = 1.0;            // time given to reliable readers after the last sample
  // Lockstep: every component reading these topics runs in this process (`launch --single-process`);
  // `rate` is then unused. A step still busy after `lockstep_timeout_s` fails the run: a result that
  // stopped being a function of its input is not reported as one.
  bool lockstep = false;
  double lockstep_timeout_s = 60.0;
};

class DatasetPlayer : public core::Component {
 public:
  explicit DatasetPlayer(core::Context& ctx) : Component(ctx) {
    const ConfigNode& p = ctx.params();
    o_.dataset = p.resolve_path(p.require<std::string>("dataset"));
    o_.rate = p.get_in_range("rate", o_.rate, 0.0, 1000.0);
    o_.min_subscribers = p.get_int_in_range("min_subscribers", o_.min_subscribers, 0, 64);
    o_.wait_timeout_s = p.get_in_range("wait_timeout_s", o_.wait_timeout_s, 0.0, 3600.0);
    o_.start_delay_s = p.get_in_range("start_delay_s", o_.start_delay_s, 0.0, 60.0);
    o_.ground_truth_rate_hz = p.get_in_range("ground_truth_rate_hz", o_.ground_truth_rate_hz, 0.1, 10000.0);
    o_.ground_truth = p.get<bool>("ground_truth", o_.ground_truth);
    o_.shutdown_when_done = p.get<bool>("shutdown_when_done", o_.shutdown_when_done);
    o_.drain_s = p.get_in_range("drain_s", o_.drain_s, 0.0, 60.0);
    o_.lockstep = p.get<bool>("lockstep", o_.lockstep);
    o_.lockstep_timeout_s = p.get_in_range("lockstep_timeout_s", o_.lockstep_timeout_s, 0.001, 3600.0);
    data_ = std::make_unique<dataset::Dataset>(dataset::Dataset::open(o_.dataset));
    for (const auto& what : data_->unavailable()) ctx.log().warn("dataset has no {}: not published", what);
    pubs_ = std::make_unique<SensorPublishers>(ctx, data_->rig(), o_.ground_truth && !data_->gt_T_i1_i2().empty());
    ctx.log().info("playing {} ({} frames, {} + {} IMU samples) {}", o_.dataset, data_->frames().size(),
                   data_->imu1().size(), data_->imu2().size(),
                   o_.lockstep ? std::string("in lockstep") : fmt::format("at rate {}", o_.rate));
    thread_ = std::thread([this] { play(); });
  }

  ~DatasetPlayer() override {
    {
      std::lock_guard<std::mutex> lock(m_);
      stop_ = true;
    }
    cv_.notify_all();
    if (thread_.joinable()) thread_.join();
  }

 private:
  enum Kind : uint8_t { kImu1, kImu2, kFrame, kTruth };
  struct Event {
    int64_t t_ns;
    Kind kind;
    size_t index;
  };

  std::vector<Event> schedule() const {
    std::vector<Event> ev;
    for (size_t i = 0; i < data_->imu1().size(); ++i) ev.push_back({data_->imu1()[i].t_ns, kImu1, i});
    for (size_t i = 0; i < data_->imu2().size(); ++i) ev.push_back({data_->imu2()[i].t_ns, kImu2, i});
    for (size_t i = 0; i < data_->frames().size(); ++i) ev.push_back({data_->frames()[i].t_ns, kFrame, i});
    if (o_.ground_truth) {
      const auto& gt = data_->gt_T_i1_i2();
      const int64_t every = static_cast<int64_t>(1e9 / o_.ground_truth_rate_hz);
      int64_t next = INT64_MIN;
      for (size_t i = 0; i < gt.size(); ++i) {
        if (gt[i].t_ns < next) continue;
        ev.push_back({gt[i].t_ns, kTruth, i});
        next = gt[i].t_ns + every;
      }
    }
    std::stable_sort(ev.begin(), ev.end(), [](const Event& a, const Event& b) { return a.t_ns < b.t_ns; });
    return ev;
  }

  // Sleeps until `until` unless stopped; false when stopped.
  bool sleep_until(std::chrono::steady_clock::time_point until) {
    std::unique_lock<std::mutex> lock(m_);
    return !cv_.wait_until(lock, until, [this] { return stop_; });
  }

  void play() {
    try {
      wait_for_pipeline();
      const auto events = schedule();
      if (events.empty()) throw std::runtime_error("dataset holds nothing to play");
      if (o_.lockstep) start_lockstep();
      const int64_t t0 = events.front().t_ns;
      const auto wall0 = std::chrono::steady_clock::now();
      size_t frames = 0;
      for (const Event& e : events) {
        cv::Mat left, right;
        if (e.kind == kFrame) {  // load before waiting, so the pair leaves on time
          left = data_->load_left(e.index);
          right = data_->load_right(e.index);
        }
        if (o_.lockstep) {
          if (stopped()) return;
        } else if (o_.rate > 0.0) {
          const auto due = wall0 + std::chrono::nanoseconds(static_cast<int64_t>((e.t_ns - t0) / o_.rate));
          if (!sleep_until(due)) return;
        } else if (stopped()) {
          return;
        }
        switch (e.kind) {
          case kImu1:
            pubs_->imu(data_->imu1()[e.index]);
            break;
          case kImu2:
            pubs_->imu(data_->imu2()[e.index]);
            break;
          case kTruth:
            pubs_->ground_truth(e.t_ns, data_->gt_T_i1_i2()[e.index].T);
            break;
          case kFrame:
            pubs_->pair(e.t_ns, left, right);
            if (o_.rate == 0.0 && !o_.lockstep) pubs_->wait_pair_acknowledged(std::chrono::seconds(5));
            if (++frames % 100 == 0) ctx_.log().info("played {}/{} frames", frames, data_->frames().size());
            break;
        }
        if (o_.lockstep) step_done(e.t_ns);
      }
      ctx_.log().info("done: {} frames played", frames);
      if (!o_.lockstep) sleep_until(std::chrono::steady_clock::now() +
                  std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(o_.drain_s)));
      if (o_.shutdown_when_done) core::request_shutdown(0);
    } catch (const std::exception& e) {
      ctx_.log().error("playback failed: {}", e.what());
      core::request_shutdown(1);
    }
  }

  void wait_for_pipeline() {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::nanoseconds>(
                                                                 std::chrono::duration<double>(o_.wait_timeout_s));
    while (static_cast<int>(pubs_->pair_subscribers()) < o_.min_subscribers) {
      if (std::chrono::steady_clock::now() > deadline) {
        ctx_.log().warn("only {} of {} stereo-pair readers matched after {} s; playing anyway",
                        pubs_->pair_subscribers(), o_.min_subscribers, o_.wait_timeout_s);
        break;
      }
      if (!sleep_until(std::chrono::steady_clock::now() + std::chrono::milliseconds(50))) return;
    }
    sleep_until(std::chrono::steady_clock::now() +
                std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(o_.start_delay_s)));
  }

  void start_lockstep() {
    const std::string problem = core::lockstep::lockstep_problem();
    if (!problem.empty()) throw std::runtime_error("lockstep impossible: " + problem);
    if (const size_t elsewhere = pubs_->pair_subscribers_elsewhere(); elsewhere > 0)
      throw std::runtime_error("lockstep: " + std::to_string(elsewhere) +
                               " stereo-pair reader(s) in another process; run every component in one "
                               "(flexstereo launch FILE --single-process)");
    step_done(0);  // the latched prior and everything else of the start-up, processed
  }

  // After one sample: waits until everything it caused in this process is done.
  void step_done(int64_t t_ns) {
    std::string busy;
    const auto timeout = std::chrono::duration_cast<std::chrono::nanoseconds>(
        std::chrono::duration<double>(o_.lockstep_timeout_s));
    if (!core::lockstep::wait_quiescent(timeout, &busy))
      throw std::runtime_error("lockstep: the sample at t = " + std::to_string(t_ns * 1e-9) + " s still busy after " +
                               std::to_string(o_.lockstep_timeout_s) + " s (" + busy + ")");
  }

  bool stopped() {
    std::lock_guard<std::mutex> lock(m_);
    return stop_;
  }

  PlayerOptions o_;
  std::unique_ptr<dataset::Dataset> data_;
  std::unique_ptr<SensorPublishers> pubs_;
  std::mutex m_;
  std::condition_variable cv_;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace

void register_player_component() {
  core::register_component<DatasetPlayer>(
      "dataset_player", "replays a dataset (flexstereo or EuRoC) as IMU, stereo-pair and ground-truth topics");
}

}  // namespace flexstereo::sim

// mcap_player: replays an MCAP recording onto DDS. Each recorded channel is advertised with its ROS type
// (core/raw_topic.hpp) and a QoS role chosen from its offered_qos_profiles; messages leave in log-time
// order at the recorded spacing × 1/rate (rate 0: as fast as reliable readers acknowledge). Like
// `ros2 bag play --clock`, it publishes /clock with the log time of what it replays (publish_clock,
// clock_rate_hz), unless the recording has a /clock channel of its own, which is then replayed as is.
// Parameters: docs/record.md ("Component mcap_player").
#include <unistd.h>

#include <condition_variable>
#include <iostream>
#include <mutex>
#include <thread>

#include "flexstereo/core/component.hpp"
#include "flexstereo/record/components.hpp"
#include "flexstereo/core/messages.hpp"
#include "flexstereo/core/raw_topic.hpp"
#include "flexstereo/record/player.hpp"

namespace flexstereo::record {
namespace {

struct PlayerOptions {
  std::string file;
  PlaybackOptions playback;
  bool start_paused = false;     // wait for Enter on the terminal (stdin); Enter toggles pause later
  int min_subscribers = 0;       // wait until some replayed topic has this many matched readers
  double wait_timeout_s = 20.0;  // ... for at most this long (then play anyway, with a warning)
  double start_delay_s = 0.5;    // after matching: lets the remaining endpoints of the graph match
  double ack_timeout_s = 5.0;    // rate 0: longest wait for a reliable reader's acknowledgment
  bool shutdown_when_done = true;
  double drain_s = 1.0;          // time given to reliable readers after the last message
  bool publish_clock = true;
  double clock_rate_hz = 100.0;
};

/// The role whose profile offers what the recording says the original writer offered.
std::string role_for(const PlaybackChannel& c) {
  const OfferedQos q = c.qos.value_or(OfferedQos{true, false, 10});  // missing: reliable volatile matches all readers
  // As a writer the player offers what the original writer offered; the reader roles' writer twins
  // (same profile names) are exactly those offers.
  return core::ReaderRoles{}.for_offered(q.reliable, q.transient_local, core::default_large_types().count(c.ros_type));
}

/// Pause state shared with the stdin thread (which may outlive the component: it blocks in a read).
struct PauseState {
  std::mutex m;
  std::condition_variable cv;
  bool paused = false, stop = false;
};

class McapPlayer : public core::Component {
 public:
  explicit McapPlayer(core::Context& ctx) : Component(ctx), pause_(std::make_shared<PauseState>()) {
    const ConfigNode& p = ctx.params();
    o_.file = p.resolve_path(p.require<std::string>("file"));
    auto& pb = o_.playback;
    pb.rate = p.get_in_range("rate", pb.rate, 0.0, 1000.0);
    pb.loop = p.get<bool>("loop", pb.loop);
    pb.start_s = p.get_in_range("start_s", pb.start_s, 0.0, 1e9);
    pb.end_s = p.get_in_range("end_s", pb.end_s, pb.start_s, std::numeric_limits<double>::infinity());
    for (const auto& t : p.get<std::vector<std::string>>("topics", {})) pb.topics.insert(t);
    o_.start_paused = p.get<bool>("start_paused", o_.start_paused);
    o_.min_subscribers = p.get_int_in_range("min_subscribers", o_.min_subscribers, 0, 64);
    o_.wait_timeout_s = p.get_in_range("wait_timeout_s", o_.wait_timeout_s, 0.0, 3600.0);
    o_.start_delay_s = p.get_in_range("start_delay_s", o_.start_delay_s, 0.0, 60.0);
    o_.ack_timeout_s = p.get_in_range("ack_timeout_s", o_.ack_timeout_s, 0.0, 60.0);
    o_.shutdown_when_done = p.get<bool>("shutdown_when_done", o_.shutdown_when_done);
    o_.drain_s = p.get_in_range("drain_s", o_.drain_s, 0.0, 60.0);
    o_.publish_clock = p.get<bool>("publish_clock", o_.publish_clock);
    o_.clock_rate_hz = p.get_in_range("clock_rate_hz", o_.clock_rate_hz, 0.1, 10000.0);
    const ConfigNode roles = p.child("roles");

    try {
      playback_ = std::make_unique<Playback>(o_.file, pb);
    } catch (const std::invalid_argument& e) {
      throw p.error("topics", e.what());
    }
    for (const std::string& w : playback_->reader().warnings()) ctx.log().warn("{}", w);  // cut short, no summary
    for (const auto& c : playback_->channels()) {
      if (!c.selected) continue;
      if (!core::has_raw_type_support(c.ros_type)) {
        ctx.log().warn("skipping {}: type '{}' has no type support in this build", c.channel->topic, c.ros_type);
        continue;
      }
      if (!c.qos) ctx.log().warn("{} has no readable offered_qos_profiles: offering reliable, volatile", c.channel->topic);
      const std::string role = roles.has(c.channel->topic) ? roles.require<std::string>(c.channel->topic) : role_for(c);
      pubs_[c.channel->id] = core::create_raw_publisher(ctx, c.ros_type, c.channel->topic, role);
      ctx.log().info("replaying {} as {} [{}] ({})", c.channel->topic, pubs_[c.channel->id]->base().ros_topic(),
                     pubs_[c.channel->id]->base().role(), c.ros_type);
    }
    if (pubs_.empty()) throw p.error("file", o_.file + " holds no channel this build can replay");
    bool recorded_clock = false;
    for (const auto& [id, pub] : pubs_) recorded_clock = recorded_clock || pub->base().ros_topic() == "/clock";
    if (o_.publish_clock && !recorded_clock) clock_ = ctx.create_publisher<msg::Clock>("/clock", "clock");
    if (o_.start_paused) start_keyboard();
    thread_ = std::thread([this] { play(); });
  }

  ~McapPlayer() override {
    {
      std::lock_guard<std::mutex> lock(pause_->m);
      pause_->stop = true;
    }
    pause_->cv.notify_all();
    if (thread_.joinable()) thread_.join();
  }

 private:
  void start_keyboard() {
    if (!::isatty(STDIN_FILENO)) {
      ctx_.log().warn("start_paused needs a terminal on stdin to resume from: playing now");
      return;
    }
    pause_->paused = true;
    ctx_.log().info("paused: press Enter to play (Enter again pauses/resumes)");
    std::thread([s = pause_] {  // detached: blocks in getline; holds only the shared state
      std::string line;
      while (std::getline(std::cin, line)) {
        std::lock_guard<std::mutex> lock(s->m);
        if (s->stop) return;
        s->paused = !s->paused;
        s->cv.notify_all();
      }
    }).detach();
  }

  // Waits until `until` (and while paused); false when stopped. Time spent paused shifts the schedule.
  bool wait_until(std::chrono::steady_clock::time_point until) {
    std::unique_lock<std::mutex> lock(pause_->m);
    for (;;) {
      if (pause_->stop) return false;
      if (pause_->paused) {
        const auto t0 = std::chrono::steady_clock::now();
        pause_->cv.wait(lock, [this] { return pause_->stop || !pause_->paused; });
        const auto paused_for = std::chrono::steady_clock::now() - t0;
        wall0_ += paused_for;
        until += paused_for;
        continue;
      }
      if (pause_->cv.wait_until(lock, until, [this] { return pause_->stop || pause_->paused; })) continue;
      return true;
    }
  }

  std::chrono::steady_clock::duration seconds(double s) const {
    return std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(s));
  }

  void wait_for_readers() {
    const auto deadline = std::chrono::steady_clock::now() + seconds(o_.wait_timeout_s);
    auto most = [this] {
      size_t n = 0;
      for (const auto& kv : pubs_) n = std::max(n, kv.second->base().matched());
      return n;
    };
    while (static_cast<int>(most()) < o_.min_subscribers) {
      if (std::chrono::steady_clock::now() > deadline) {
        ctx_.log().warn("only {} of {} readers matched after {} s; playing anyway", most(), o_.min_subscribers,
                        o_.wait_timeout_s);
        break;
      }
      if (!wait_until(std::chrono::steady_clock::now() + std::chrono::milliseconds(20))) return;
    }
    if (o_.min_subscribers > 0) wait_until(std::chrono::steady_clock::now() + seconds(o_.start_delay_s));
  }

  void play() {
    uint64_t sent = 0, invalid = 0;
    int code = 0;
    try {
      wait_for_readers();
      wall0_ = std::chrono::steady_clock::now();
      PlaybackItem item;
      while (playback_->next(item)) {
        const auto it = pubs_.find(item.channel->id);
        if (it == pubs_.end()) continue;  // skipped channel (unsupported type)
        if (!wait_until(wall0_ + std::chrono::nanoseconds(item.due_ns))) return;
        tick_clock(item.message.log_time);
        core::RawPublisher& pub = *it->second;
        try {
          pub.publish(item.message.data.data(), item.message.data.size());
          ++sent;
        } catch (const std::invalid_argument& e) {
          if (invalid++ == 0)
            ctx_.log().error("{}: message {} on {} (log time {} ns) skipped: {}", o_.file, item.message.sequence,
                             item.channel->topic, item.message.log_time, e.what());
        }
        if (o_.playback.rate == 0.0)  // returns at once for best-effort writers
          pub.base().wait_for_acknowledgments(std::chrono::duration_cast<std::chrono::milliseconds>(seconds(o_.ack_timeout_s)));
      }
      ctx_.log().info("done: {} messages replayed from {}{}", sent, o_.file,
                      invalid ? " (" + std::to_string(invalid) + " invalid payloads skipped)" : "");
    } catch (const std::exception& e) {
      ctx_.log().error("replay stopped after {} messages: {}", sent, e.what());
      code = 1;
    }
    wait_until(std::chrono::steady_clock::now() + seconds(o_.drain_s));
    if (o_.shutdown_when_done || code != 0) core::request_shutdown(code);
  }

  void tick_clock(uint64_t log_time_ns) {
    const auto period = static_cast<uint64_t>(1e9 / o_.clock_rate_hz);
    if (!clock_ || (clock_sent_ && log_time_ns < last_clock_ns_ + period && log_time_ns >= last_clock_ns_)) return;
    clock_sent_ = true;  // a loop's restart (time going back) is published at once
    last_clock_ns_ = log_time_ns;
    msg::Clock c;
    c.clock(msg::to_time(static_cast<int64_t>(log_time_ns)));
    clock_->publish(c);
  }

  PlayerOptions o_;
  std::unique_ptr<core::Publisher<msg::Clock>> clock_;
  bool clock_sent_ = false;
  uint64_t last_clock_ns_ = 0;
  std::unique_ptr<Playback> playback_;
  std::map<uint16_t, std::unique_ptr<core::RawPublisher>> pubs_;
  std::shared_ptr<PauseState> pause_;
  std::chrono::steady_clock::time_point wall0_;
  std::thread thread_;
};

}  // namespace

void register_player_component() {
  core::register_component<McapPlayer>("mcap_player", "replays an MCAP recording onto DDS (ROS types, recorded QoS)");
}

}  // namespace flexstereo::record
